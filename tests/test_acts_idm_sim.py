"""The ACTS inverse dynamic model's thrusts, applied in MuJoCo, give the commanded Xddot."""

import numpy as np
import pytest

from multilift.configs.schema import load_system_config
from multilift.envs.core.env_episode import trim_quaternion
from multilift.envs.models.acts import ACTSModel
from multilift.envs.sim.simulation import CableSimulation

pytestmark = pytest.mark.integration

#: Averaging window (s). The cable is a soft constraint with a 5 ms time constant, so the
#: tensions need a few milliseconds to take their new values; over 50 ms (10 time
#: constants) the transient is averaged out, while the velocity terms the IDM omits at
#: Xdot = 0 stay O(T) small (measured: 0.3 % at 50 ms, 33 % at 10 ms, 1.1 % at 100 ms).
WINDOW_S = 0.05


@pytest.mark.parametrize("fidelity", ["ideal_thrust", "rigid_body"])
def test_idm_thrusts_produce_commanded_acceleration(fidelity):
    cfg = load_system_config("acts")
    model = ACTSModel.from_config(cfg)
    X0 = np.concatenate([[0.0, 0.0, 1.0], np.radians([10, 40, 130, 45, 250, 35])])
    quad_pos = model.quad_positions(X0)
    Xdd = np.array([0.5, -0.3, 0.4, 0.3, -0.4, 0.2, 0.3, -0.3, 0.5])
    thrust = model.inverse_dynamics(X0, np.zeros(9), Xdd)
    sim = CableSimulation(cfg, quad_pos, X0[:3], np.array([1.0, 0, 0, 0]), fidelity=fidelity,
                          control_rate_hz=600)
    quats = np.stack([trim_quaternion(f) for f in thrust])
    sim.reset(quad_pos, X0[:3], np.array([1.0, 0, 0, 0]), quad_quats=quats)
    for _ in range(int(round(WINDOW_S * 600))):
        sim.step(thrust)
    st = sim.physical_state()
    _, Xd = model.state_from_positions(st["quad_pos"], st["quad_vel"], st["load_pos"],
                                       st["load_vel"])
    measured = Xd / WINDOW_S
    assert np.linalg.norm(measured - Xdd) < 0.02 * np.linalg.norm(Xdd)
