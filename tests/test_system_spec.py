"""The system specs: one entry per system, the other tables views of it, refusals."""

import gymnasium as gym
import pytest

import multilift  # noqa: F401  (registers the ids)
from multilift.controllers.registry import CONTROLLERS
from multilift.envs.core.system_spec import (
    COORDINATE_FORMS,
    SYSTEM_SPECS,
    get_spec,
    load_entry_point,
    spec_of_id,
    spec_of_multiagent_name,
)
from multilift.envs.multiagent import SYSTEMS
from multilift.envs.registration import ENV_IDS
from multilift.evaluation.episodes import DIAGNOSTICS
from multilift.evaluation.policies import SYSTEM_IDS


def test_every_table_of_systems_is_a_view_of_the_specs():
    assert set(ENV_IDS) == {s.gym_id for s in SYSTEM_SPECS.values()}
    assert set(SYSTEM_IDS) == set(SYSTEM_SPECS) == set(DIAGNOSTICS)
    assert set(SYSTEMS) == {s.multiagent_name for s in SYSTEM_SPECS.values()}
    for key, spec in SYSTEM_SPECS.items():
        assert get_spec(key) is spec_of_id(spec.gym_id) is spec_of_multiagent_name(
            spec.multiagent_name) is spec
        assert gym.spec(spec.gym_id).entry_point == spec.entry_point
        assert spec.env_class().system == key
    assert {c.system for c in CONTROLLERS.values()} <= set(SYSTEM_SPECS)


def test_diagnostics_and_coordinates_follow_the_capabilities():
    for spec in SYSTEM_SPECS.values():
        caps = spec.capabilities
        assert DIAGNOSTICS[spec.key].get("compute_capacity_margin", False) == caps.capacity_margin
        assert DIAGNOSTICS[spec.key].get("compute_hinf", False) == caps.hinf_terms
        if spec.coordinates is not None:
            assert COORDINATE_FORMS[spec.coordinate_code()] == spec.coordinates
    with pytest.raises(ValueError, match="coordinates=None has no compiled closed form"):
        get_spec("formation").coordinate_code()


@pytest.mark.parametrize("key", ["nope", "ACTS"])
def test_unknown_names_list_the_known(key):
    with pytest.raises(ValueError, match="known: acts, flycrane"):
        get_spec(key)


def test_refusals_name_the_option_and_who_allows_it():
    with pytest.raises(ValueError, match=r"fidelity='analytic': the fpr system has no analytic "
                                         r"backend \(rigid legs.*allowed for acts, flycrane, "
                                         r"cableteam"):
        gym.make("multilift/FPR-v1", fidelity="analytic")
    with pytest.raises(ValueError, match=r"compute_capacity_margin=True: the fpr system has no "
                                         r"capacity margin .*allowed for acts, flycrane, "
                                         r"cableteam"):
        gym.make("multilift/FPR-v1", compute_capacity_margin=True)
    with pytest.raises(ValueError, match=r"compute_hinf=True: the acts system .*allowed for "
                                         r"flycrane$"):
        get_spec("acts").require("hinf_terms")
    get_spec("flycrane").require("hinf_terms")  # allowed: no error


@pytest.mark.parametrize("key", list(SYSTEM_SPECS))
def test_the_config_argument_resolves_to_the_schema(key):
    spec = get_spec(key)
    env = gym.make(spec.gym_id)
    u = env.unwrapped
    resolved = u.copy_config() if hasattr(u, "copy_config") else u.config
    assert isinstance(resolved, load_entry_point(spec.config_schema))
    env.close()


def test_a_superseded_id_is_refused_by_gymnasium_and_named_by_the_spec():
    from gymnasium.error import DeprecatedEnv

    from multilift.envs.core.system_spec import current_id

    with pytest.raises(DeprecatedEnv, match="ACTS-v1"):
        gym.make("multilift/ACTS-v0")
    assert current_id("multilift/ACTS-v0") == "multilift/ACTS-v1"
    assert current_id("multilift/BearingFormation-v0") == "multilift/BearingFormation-v0"
    with pytest.raises(ValueError, match="known: multilift/ACTS-v1"):
        current_id("multilift/ACTS-v7")
    superseded = [old for spec in SYSTEM_SPECS.values() for old in spec.superseded]
    assert len(set(superseded)) == len(superseded)
    assert not set(superseded) & {spec.gym_id for spec in SYSTEM_SPECS.values()}


def test_a_run_recorded_on_a_superseded_id_flies_on_its_successor_with_a_warning(tmp_path):
    import json
    import shutil
    from pathlib import Path

    from multilift.evaluation.policies import load_policy_run

    # A committed run, its record rewritten to the id it would have had before v1.
    committed = Path(__file__).resolve().parents[1] / "training" / "policies" / "acts-hover-ppo"
    folder = tmp_path / "acts-hover-ppo"
    folder.mkdir()
    shutil.copy(committed / "model.zip", folder / "model.zip")
    record = json.loads((committed / "run.json").read_text())
    record["env_id"] = "multilift/ACTS-v0"
    (folder / "run.json").write_text(json.dumps(record))
    with pytest.warns(UserWarning, match="multilift/ACTS-v0 is superseded by multilift/ACTS-v1"):
        run = load_policy_run(folder)
    assert run.env_id == "multilift/ACTS-v1" and run.record["env_id"] == "multilift/ACTS-v0"
    env = run.make_env()  # the layout check passes: v1 kept v0's entries
    obs, _ = env.reset(seed=100)
    action = run.policy.predict(obs, deterministic=True)[0]
    assert env.action_space.contains(action)
    env.close()
