"""``multilift/ACTS-v1``: three quadrotors tow a point-mass load on three cables."""

from __future__ import annotations

from collections.abc import Mapping
from functools import cached_property
from typing import Any

import numpy as np
from numpy.typing import NDArray

from multilift.configs.schema import ACTSHome, SystemConfig
from multilift.envs.core.base_env import TeamEnv
from multilift.envs.core.observation_layout import CoordinateBlock
from multilift.envs.core.vector_env import CableTeamVectorEnv
from multilift.envs.models.acts import ACTSModel

FloatArray = NDArray[np.float64]


class ACTSEnv(TeamEnv):
    """Aerial cable-towed system (Erskine, Chriette and Caro, 2018).

    ## Description
    Three quadrotors (1.05 kg, f_bar = 18 N) hold a point-mass load (0.65 kg by default)
    on three 1 m cables from their centres of mass. The task is to make the load and the
    cable configuration follow a reference X_d(t) = [x_p, phi_1, theta_1, ..., theta_3]
    (hover, trigonometric, quintic or waypoints, from the scenario). Cables are MuJoCo
    tendons that pull and never push; each quadrotor has rotors and an onboard SO(3)
    attitude loop at the 600 Hz physics rate (``fidelity="rigid_body"``), or the thrust
    vector is applied at its centre (``fidelity="ideal_thrust"``). ``fidelity="analytic"``
    steps the paper's taut-cable dynamic model without MuJoCo (:mod:`multilift.envs.analytic`:
    point-mass quadrotors, tensions solved from the cable constraints; with
    ``attitude_lag=True`` each turns under its rotors as ``rigid_body``'s do), for batches of
    thousands of copies; same spaces as ``rigid_body``.

    ## Action Space
    ``Box(-1, 1, (3 n,))`` (``(4 n,)`` at ``rotor``), per quadrotor, mapped by
    :class:`~multilift.envs.core.action_map.ActionMap` to the chosen ``action_level``:
    ``thrust_vector`` (default, N), ``acceleration`` (m/s^2), ``velocity`` (m/s),
    ``rotor`` (four rotor thrusts, N). A zero action is the trim: the static thrust share
    of each quadrotor at the home configuration (``thrust_vector``; ``rotor``: a quarter
    of its norm per rotor), zero acceleration or velocity; each axis maps [-1, 0] onto
    [limit, trim] and [0, 1] onto [trim, limit], times ``action_scale``.

    ## Observation Space
    ``Box(low, high, (57,), float32)`` for rigid bodies (48 for ideal thrust; +3 with
    ``integral_time_constant_s``), from the measured state (scenario's mocap rate,
    latency and noise), scaled to order one:
    e_X = X_d - X (9: load position x10 per m, bounded by twice the termination distance;
    cable angles rad, wrapped, bounded by pi), e_Xdot (9, m/s and rad/s), Xddot_d (9),
    quadrotor positions relative to the load (9, divided by the cable length, bounded by
    1.5), quadrotor velocities (9, m/s), load velocity (3, m/s), for rigid bodies each
    quadrotor's thrust axis (9, unit vectors), and optionally the low-passed load
    position error (3, x10 per m: a leaky integral, time constant
    ``integral_time_constant_s``), and with ``observe_capacity_margin=True`` (needs
    ``compute_capacity_margin=True``) the capacity margin gamma and the 3 true cable
    tensions, each over the quadrotor's maximum thrust (gamma bounded by n = 3).
    Each entry is named (``load_position_error``, ``cable_angle_error``, ...,
    ``quad_position``, ``thrust_axis``, ``capacity_margin``): the table of the env's
    entries (offset, size, owner, unit, scale, bound) is
    ``env.unwrapped.describe_observation()``, as data ``observation_layout()``.

    ## Rewards
    In [0, 1] per step, 0 only on a crash (staying in flight always pays), the sum of
    terms returned in ``info``: ``reward_alive`` = w_alive, ``reward_position`` =
    w_p exp(-(e_p / s_p)^2) (e_p the load position error, m), ``reward_position_coarse``
    (the same with a wider s_pc), ``reward_angle`` = w_C exp(-(e_C / s_C)^2) (e_C the
    cable-angle error norm, rad), ``reward_angle_coarse`` (the same with a wider s_Cc: a
    gradient back to the team's shape once it has drifted tenths of a radian),
    ``reward_effort`` = w_a exp(-(|a|^2 / n) / s_a). Weights (``reward_weights``, default
    alive 0.2, position 0.5, position_coarse 0, angle 0.2, angle_coarse 0, effort 0.1)
    and widths (``reward_widths``, default 0.05 m, 0.3 m, 0.1 rad, 0.5 rad, 0.5).
    Optional ``reward_capacity_margin`` = w_gamma (1 - exp(-max(gamma, 0) / s_gamma))
    (weight ``capacity_margin``, default 0; width ``capacity_margin_n``, default 5 N;
    needs ``compute_capacity_margin=True``).

    ## Starting State
    At rest in the air at the reference's start, perturbed uniformly by +-2 cm on the
    load position and +-2 deg on each cable angle (``task.initial_noise``), cables taut,
    each quadrotor in the trim attitude of the static thrust. (The paper's take-off from
    the ground through a "virtual ACTS" is not simulated: episodes start airborne.) A
    scenario's ``task.harsh_start`` (``acts/recovery``) starts it off target instead:
    shifted, moving, tilted, some cables slack (``HarshStartConfig`` of
    :mod:`multilift.envs.core.scenario`).

    ## Episode End
    ``terminated`` on a crash: quadrotor-quadrotor or quadrotor-ground contact, the load
    on the ground, numerical divergence, or the load farther from its reference than the
    task's ``max_position_error_m`` (2 m by default). ``truncated`` when the task's
    ``duration_s`` of simulated time is reached. ``info["termination"]`` says which:
    ``crash:quad_quad``, ``crash:quad_ground``, ``crash:load_ground``, ``diverged``,
    ``tracking_error`` or ``time_limit``; at ``fidelity="analytic"`` also ``slack``: a
    cable's tension would turn negative (the model holds taut cables only), and the
    contacts are found by geometry (hull spheres, the floor at z = 0).

    ## Info
    ``cable_tension`` (3,) N, ``thrust`` (3, 3) N, ``saturated`` (any clipping of the
    action or of the onboard thrust/rotor limits), ``capacity_margin`` (N, for the true
    configuration at the reference acceleration, computed in the compiled step; only with
    ``compute_capacity_margin=True``, as the benchmark runner sets it; the batch gives it
    per copy), ``position_error_m``, ``angle_error_rad``, the reward terms.

    ## Arguments
    ``config`` (path, dict merged over ``configs/acts.yaml``, or SystemConfig),
    ``scenario`` (``acts/<name>``, dict, or ScenarioConfig; default ``acts/hover``),
    ``action_level``, ``fidelity``, ``control_rate_hz`` (must divide 600),
    ``payload_mass`` (kg), ``cable_length`` (m), ``reward_weights``, ``reward_widths``,
    ``action_scale`` (0 < s <= 1), ``integral_time_constant_s`` (s or None),
    ``compute_capacity_margin``, ``observe_capacity_margin``, ``attitude_lag`` (analytic
    only), ``observation_scale`` (entry name to the scale that replaces its default, 1/unit,
    the entry's physical bound kept: ``{"cable_angle_error": 10}`` puts 0.1 rad at 1, which
    lets PPO learn the team's shape; recorded with a run, so ``bench --policy`` flies it
    the same), ``render_mode`` (``rgb_array`` or ``human``; not at ``analytic``, which also
    refuses mocap rates and latency, ``scenario.randomization`` and motor faults).

    ## Version History
    - v0: first release.
    """

    system = "acts"
    angle_mask = np.array([False] * 3 + [True] * 6)
    observation_coordinates = (CoordinateBlock("load_position", 3, "m"),
                               CoordinateBlock("cable_angle", 2, "rad", "quadrotor"))
    coordinate_names = ("x_p", "y_p", "z_p", "phi_1", "theta_1", "phi_2", "theta_2", "phi_3",
                        "theta_3")
    default_action_level = "thrust_vector"

    @cached_property
    def nominal_model(self) -> ACTSModel:
        """The ACTS model of the nominal config (what the controller believes)."""
        return ACTSModel.from_config(self.nominal_config())

    def _home_coordinates(self, cfg: SystemConfig) -> FloatArray:
        home = cfg.home
        if not isinstance(home, ACTSHome):
            raise ValueError("home.kind must be 'acts' for the ACTS env")
        return np.concatenate(
            [np.asarray(home.load_position), np.deg2rad(np.asarray(home.cable_angles_deg)).ravel()]
        )

    def _positions_from_coordinates(
        self, q: FloatArray, cfg: SystemConfig
    ) -> tuple[FloatArray, FloatArray, FloatArray]:
        model = ACTSModel.from_config(cfg)
        return model.quad_positions(q), np.asarray(q[:3]), np.array([1.0, 0.0, 0.0, 0.0])

    def coordinates(self, measurement: Mapping[str, FloatArray]) -> tuple[FloatArray, FloatArray]:
        """X = [x_p, C] and Xdot of a measured state, through the nominal model."""
        return self.nominal_model.state_from_positions(
            measurement["quad_pos"], measurement["quad_vel"], measurement["load_pos"],
            measurement["load_vel"],
        )


def make_vector_env(num_envs: int = 1, **kwargs: Any) -> CableTeamVectorEnv:
    """Vector entry point of this system's id: ``num_envs`` copies stepped as one batch."""
    return CableTeamVectorEnv(ACTSEnv, num_envs, **kwargs)
