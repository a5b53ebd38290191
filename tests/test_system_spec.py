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
        gym.make("multilift/FPR-v0", fidelity="analytic")
    with pytest.raises(ValueError, match=r"compute_capacity_margin=True: the fpr system has no "
                                         r"capacity margin .*allowed for acts, flycrane, "
                                         r"cableteam"):
        gym.make("multilift/FPR-v0", compute_capacity_margin=True)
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
