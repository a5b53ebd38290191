"""The formation's planning layer (places assigned from the start) and the morphing shape."""

import numpy as np
import pytest

from multilift.configs.formation_schema import load_formation_config
from multilift.envs.models import bearing as bm
from multilift.envs.models.formation import FormationModel
from multilift.envs.models.formation_assignment import assign_places, candidate_assignments
from multilift.envs.models.formation_morph import FormationMorph
from multilift.envs.systems.formation import BearingFormationEnv


def _ring_model():
    return FormationModel.from_config(load_formation_config(scenario="formation/fov-turn"))


def _rz(theta):
    c, s = np.cos(theta), np.sin(theta)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


@pytest.mark.unit
@pytest.mark.parametrize("perm", [[0, 1, 2, 3, 4], [2, 1, 0, 4, 3], [3, 4, 0, 1, 2]])
def test_a_start_that_is_the_shape_relabelled_moved_turned_and_scaled_gets_its_places(perm):
    """Agent i starts at place perm[i] of the ring, the ring turned 100 deg, scaled 1.3 and
    moved: the assignment finds perm, and the relabelled goal's bearings are the start's."""
    model = _ring_model()
    perm = np.array(perm)
    centre = model.desired_positions.mean(axis=0)
    start = (model.desired_positions[perm] - centre) @ _rz(np.deg2rad(100.0)).T * 1.3 \
        + np.array([0.5, -1.0, 0.2]) + centre
    assigned, found = assign_places(model, start, face_neighbours=True)
    np.testing.assert_array_equal(found, perm)
    np.testing.assert_allclose(assigned.desired_positions, model.desired_positions[perm])
    yaws = bm.facing_yaws(start, model.edges)
    np.testing.assert_allclose(bm.bearings(start, yaws, model.edges),
                               assigned.desired_bearings, atol=1e-9)
    assert assigned.desired_problem() is None
    assert (assigned is model) == (perm == np.arange(5)).all()


@pytest.mark.unit
def test_candidates_are_permutations_cheapest_first():
    rng = np.random.default_rng(0)
    start, shape = rng.uniform(-2, 2, (6, 3)), rng.uniform(-2, 2, (6, 3))
    found = candidate_assignments(start, shape, n_turns=12)
    assert 1 <= len(found) <= 12
    for perm in found:
        assert sorted(perm.tolist()) == list(range(6))
    with pytest.raises(ValueError, match="n_turns"):
        candidate_assignments(start, shape, n_turns=0)
    with pytest.raises(ValueError, match=r"\(n agents, 3\)"):
        assign_places(_ring_model(), start[:, :2], face_neighbours=True)


@pytest.mark.integration
def test_the_env_scores_and_broadcasts_the_assigned_bearings_and_fixed_keeps_the_labels():
    free = BearingFormationEnv(scenario="formation/fov-turn")
    fixed = BearingFormationEnv(scenario="formation/fov-turn-fixed")
    free.reset(seed=0)
    fixed.reset(seed=0)
    np.testing.assert_array_equal(free.physical_state()["quad_pos"],
                                  fixed.physical_state()["quad_pos"])  # the same start
    assert fixed.formation is fixed.labelled_formation
    goal = free.formation.desired_bearings
    assert np.abs(goal - free.labelled_formation.desired_bearings).max() > 0.1
    np.testing.assert_array_equal(free.reference().bearings, goal)
    assert free.bearing_error() == pytest.approx(bm.rms_bearing_error(
        free.physical_state()["bearings"], goal))
    assert free.bearing_error() < fixed.bearing_error()


@pytest.mark.unit
def test_morph_and_assignment_are_checked_by_name():
    with pytest.raises(ValueError, match="task.morph"):
        load_formation_config(scenario="formation/singularity",
                              config={"desired": {"assignment": "free"}})
    with pytest.raises(ValueError, match="assignment"):
        load_formation_config(scenario="formation/fov-turn",
                              config={"desired": {"assignment": "any"}})
    flat = [[0.0, -1.5, 2.5], [-1.5, 0.0, 2.5], [1.5, 0.0, 2.5], [0.0, 1.2, 2.5]]
    with pytest.raises(ValueError, match="task.morph.positions is not a goal"):
        BearingFormationEnv(scenario="formation/singularity",
                            config={"task": {"morph": {"positions": flat}}})


@pytest.mark.unit
def test_the_singularity_scenario_passes_through_a_shape_the_rank_test_refuses():
    cfg = load_formation_config(scenario="formation/singularity")
    morph = FormationMorph(FormationModel.from_config(cfg), cfg.task.morph, False)
    middle = cfg.task.morph.start_time_s + cfg.task.morph.duration_s / 2
    ends = [morph.at(t) for t in (0.0, middle + cfg.task.morph.duration_s)]
    for model in ends:
        assert bm.kernel_dimension(model.desired_positions, model.desired_yaws,
                                   model.edges) == bm.TRIVIAL_KERNEL_DIM
    singular = morph.at(middle)
    assert bm.kernel_dimension(singular.desired_positions, singular.desired_yaws,
                               singular.edges) == bm.TRIVIAL_KERNEL_DIM + 1
    sv = [bm.rigidity_singular_value(m.desired_positions, m.desired_yaws, m.edges)
          for m in (*ends, singular)]
    assert min(sv[:2]) > 0.01 and sv[2] < 1e-9
