"""Bearing formation of n quadrotors: ``multilift/BearingFormation-v0`` (system ``formation``).

There is no load and no link, so the env is not a :class:`TeamEnv` (whose step kernel
computes load coordinates, cable tensions and capacity margins): it builds the scene from
the same quadrotor (:mod:`multilift.envs.sim.formation_sim`), flies it through the same
compiled onboard loops, maps actions with the same :class:`ActionMap`, and does its own
post-step (bearings, field of view, observation, reward, termination) in one compiled
call (:class:`~multilift.envs.systems.formation_kernel.FormationStage`, here with one
copy). Its batch is :class:`~multilift.envs.systems.formation_vector.FormationVectorEnv`:
the physics and this post-step of every copy in one call each, the env of a copy reading
its row of the batch's arrays (:meth:`bind`).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import gymnasium as gym
import numpy as np
from numpy.typing import NDArray

from multilift.configs.formation_schema import FormationConfig, load_formation_config
from multilift.envs.core.action_map import ActionMap
from multilift.envs.core.arguments import (
    check_bool,
    check_choice,
    check_number,
    check_render_size,
    check_weights,
)
from multilift.envs.models import bearing as bm
from multilift.envs.models.formation import FormationModel, FormationReference
from multilift.envs.models.formation_assignment import assign_places
from multilift.envs.models.formation_morph import FormationMorph
from multilift.envs.models.rotations import wrap_angle
from multilift.envs.sim.formation_sim import FormationReadout, FormationSimulation
from multilift.envs.sim.view import SceneView
from multilift.envs.systems import formation_kernel as fk
from multilift.envs.systems.formation_kernel import OWN_WIDTH, SLOT_WIDTH, FormationStage

FloatArray = NDArray[np.float64]

DEFAULT_REWARD_WEIGHTS = {"alive": 0.2, "bearing": 0.5, "manoeuvre": 0.2, "effort": 0.1,
                          "bearing_coarse": 0.0}
DEFAULT_REWARD_WIDTHS = {"bearing": 0.1, "manoeuvre_m_s": 0.2, "effort": 1.0,
                         "bearing_coarse": 1.0}
_START_FOV_MARGIN = np.deg2rad(3.0)  # rad: starts see every neighbour this far inside the cone


class BearingFormationEnv(gym.Env):
    """n quadrotors that reach a bearing formation, then steer it, from their own bearings.

    ## Description
    Each agent i has the state q_i = [p_i, psi_i]. A directed sensing graph (config
    ``graph``) says whom it sees; it measures the bearings beta_ij = R_i^T p_ij / d_ij in
    its own frame (yaw-only R_i: the onboard attitude loop levels the camera), with noise
    (``sensing.bearing_noise_deg``), and ranges d_ij (``sensing.range_noise_m``); with a
    camera field of view (``sensing.fov_half_angle_deg``, a cone about body x) a bearing
    outside the cone is not seen. Obstacles (vertical cylinders) are optional. The graph
    must make the desired formation infinitesimally bearing rigid, else the constructor
    refuses it, saying why. The task: reach the desired bearings, then follow the
    manoeuvre command (``task.manoeuvre``: translation velocity, yaw rate about z, scale
    rate: the kernel of the bearing kinematics, paper eq. 3). With ``desired.assignment:
    free`` the places of the desired shape are assigned to the agents at each reset from
    the start (:mod:`~multilift.envs.models.formation_assignment`): ``formation`` then holds
    the relabelled goal, ``labelled_formation`` the configured one. With ``task.morph`` the
    desired shape changes with time (:mod:`~multilift.envs.models.formation_morph`).

    ## Action Space
    ``Box(-1, 1, (4 n,))``, agent-major: per quadrotor the ``velocity`` level's reference
    velocity v* (world frame, +-``quadrotor.max_velocity`` m/s per axis) and a yaw-rate
    command (+-``max_yaw_rate_deg_s``), tracked onboard at the physics rate
    (u = k_R (v* - v), a rate loop on yaw, the geometric attitude loop). Zero is hover.

    ## Observation Space
    n blocks of ``13 + 8 K`` float32 entries (K: the most bearings one agent measures),
    block i holding only agent i's own state and its own bearings: velocity / v_max (3),
    cos and sin of its yaw (2), position relative to the formation's reference point /
    ``task.max_distance_m`` (3; zeros with ``observe_position=False``, for agents that know
    only their bearings and ranges, their velocity and their yaw), the manoeuvre command
    (v_F / v_max, psi_dot_F / r_max, (s_dot/s) / 0.2), then per measured edge slot: the
    measured bearing (3, zeros when not seen), the desired bearing (3), seen (1), range /
    (2 max_distance) (1); unused slots are zeros. ``agent_observation(obs, i)`` gives block i.

    ## Rewards
    In [0, 1], 0 only on a crash, terms in ``info``: ``reward_alive`` (weight),
    ``reward_bearing`` w exp(-(e_beta / w_beta)^2) (e_beta the RMS bearing error per edge of
    the true state), ``reward_manoeuvre`` w exp(-(e_M / w_M)^2) (e_M the RMS per agent of
    the team's kernel motion minus the manoeuvre), ``reward_effort``
    w exp(-(|a|^2 / n) / w_a), and ``reward_bearing_coarse`` w exp(-e_beta / w_c), a Laplace
    kernel of the same error (default weight 0, width 1): its slope does not vanish
    from random starts (RMS bearing errors about 1.3) down to zero, for learning.

    ## Starting State
    ``task.start``: ``random`` (agents uniform in a cube of side ``start_spread_m``, by
    default the desired formation's 3 m x sqrt(n / 4), about the desired centre, at least
    ``start_min_separation_m`` apart, yaws within +-``start_yaw_spread_deg``) or
    ``perturbed`` (the desired formation moved by up to ``start_spread_m`` per axis, by
    default 1 m, yaws within +-``start_yaw_spread_deg`` of the desired
    ones); with ``desired.face_neighbours`` the yaws are within that spread of facing the
    neighbours at the drawn positions. At rest and level; drawn again until clear of the
    obstacles and, with a field of view, with every sensing edge 3 deg inside the cone.

    ## Episode End
    Terminated on a crash (``info["termination"]``: ``crash:quad_quad``,
    ``crash:quad_ground``, ``crash:quad_obstacle``), when an agent is farther than
    ``task.max_distance_m`` from the reference point (``tracking_error``) or the state is
    not finite (``diverged``); truncated at ``task.duration_s`` (``time_limit``).

    ## Arguments
    ``config`` (path, dict merged over ``configs/formation.yaml``, or a
    :class:`FormationConfig`), ``scenario`` (``formation/<name>`` or a dict), ``n_agents``,
    ``control_rate_hz``, ``action_level`` (``velocity`` only), ``fidelity``
    (``rigid_body`` only: yaw needs the attitude loop), ``reward_weights``,
    ``reward_widths``, ``observe_position``, ``render_mode``, ``render_size``.

    ## Version History
    v0: first version.
    """

    metadata = {"render_modes": ["rgb_array", "human"], "render_fps": 30}
    system = "formation"
    default_action_level = "velocity"

    def __init__(
        self,
        config: str | Mapping[str, Any] | FormationConfig | None = None,
        scenario: str | Mapping[str, Any] | None = None,
        n_agents: int | None = None,
        control_rate_hz: float | None = None,
        action_level: str = "velocity",
        fidelity: str = "rigid_body",
        reward_weights: Mapping[str, float] | None = None,
        reward_widths: Mapping[str, float] | None = None,
        observe_position: bool = True,
        render_mode: str | None = None,
        render_size: tuple[int, int] = (480, 640),
    ) -> None:
        super().__init__()
        check_choice("action_level", action_level, ("velocity",))
        check_choice("fidelity", fidelity, ("rigid_body",))
        check_choice("render_mode", render_mode, self.metadata["render_modes"], allow_none=True)
        rate = check_number("control_rate_hz", control_rate_hz)
        if n_agents is not None and (isinstance(n_agents, bool)
                                     or not isinstance(n_agents, (int, np.integer))):
            raise TypeError(f"n_agents must be an int, got {n_agents!r}")
        cfg = load_formation_config(config, scenario)
        over: dict[str, Any] = {}
        if n_agents is not None:
            over["n_agents"] = int(n_agents)
        if rate is not None:
            over["control_rate_hz"] = rate
        if over:
            cfg = load_formation_config({**cfg.model_dump(), **over})
        self.config = cfg
        self.action_level, self.fidelity = action_level, fidelity
        self.observe_position = check_bool("observe_position", observe_position)
        # The configured formation (agent i at place i); ``formation`` is this episode's,
        # relabelled at reset when ``desired.assignment`` is ``free``.
        self.labelled_formation = FormationModel.from_config(cfg)
        self.formation = self.labelled_formation
        self._morph = None if cfg.task.morph is None else FormationMorph(
            self.labelled_formation, cfg.task.morph, cfg.desired.face_neighbours)
        self.n = cfg.n_agents
        self._reward_weights = check_weights(reward_weights, DEFAULT_REWARD_WEIGHTS,
                                             "reward_weights", allow_zero=True)
        self._reward_widths = check_weights(reward_widths, DEFAULT_REWARD_WIDTHS,
                                            "reward_widths", allow_zero=False)
        self.sim = FormationSimulation(cfg, self.formation.desired_positions)
        self.action_map = ActionMap("velocity", cfg.quadrotor, self.n,
                                    yaw_rate_limit=self.formation.max_yaw_rate)
        self.action_space = gym.spaces.Box(-1.0, 1.0, (self.action_map.size,), np.float32)
        self._slots = self._edge_slots()
        self.agent_width = OWN_WIDTH + SLOT_WIDTH * self._slots.shape[1]
        bound = np.full(self.agent_width, 1.0, dtype=np.float32)
        bound[:3] = 10.0  # velocity / v_max: the onboard loop may overshoot the command
        bound[5:8] = 1.0
        self.agent_observation_space = gym.spaces.Box(-bound, bound, dtype=np.float32)
        self.observation_space = gym.spaces.Box(np.tile(-bound, self.n), np.tile(bound, self.n),
                                                dtype=np.float32)
        self.render_mode = render_mode
        self._render_size = check_render_size(render_size, (480, 640))
        self._view = SceneView(self.sim, render_mode, self._render_size)
        self._noise = (float(np.deg2rad(cfg.sensing.bearing_noise_deg)),
                       float(cfg.sensing.range_noise_m))
        self._stage = self.make_stage([self.sim], self.sim._command[None],
                                      self.sim.saturated[None])
        self._row, self._rows = 0, np.zeros(1, dtype=np.int64)
        self._stage.origin[0] = self.formation.desired_positions.mean(axis=0)
        self._ended = False

    # ------------------------------------------------------------------ set-up
    def make_stage(self, sims: list[FormationSimulation], command: FloatArray,
                   saturated: NDArray[np.bool_]) -> FormationStage:
        """The compiled post-step of ``sims`` (copies of this env's scene), a row each.

        ``command`` (N, n, 4) and ``saturated`` (N, n) are the copies' loaded commands and
        saturation flags (their simulations' rows), which ``info`` reports.
        """
        w, cfg = self._reward_weights, self.config
        params = fk.stage_params(self.formation, cfg.task.manoeuvre, cfg.quadrotor.max_velocity,
                                 cfg.task.max_distance_m, cfg.task.duration_s,
                                 self._reward_widths, self._noise, self.observe_position)
        space = self.agent_observation_space
        return FormationStage(FormationReadout(sims), self.formation, self._slots, params,
                              space.low, space.high,
                              np.array([w["alive"], w["bearing"], w["manoeuvre"], w["effort"],
                                        w["bearing_coarse"]]),
                              command, saturated)

    def bind(self, stage: FormationStage, row: int) -> None:
        """Read and write row ``row`` of ``stage`` (a batch's) from now on."""
        stage.origin[row] = self._stage.origin[self._row]
        self._stage, self._row = stage, row
        self._rows = np.array([row], dtype=np.int64)

    def _edge_slots(self) -> NDArray[np.int64]:
        """Per agent, the indices of its measured edges padded with -1 (n, K)."""
        model = self.formation
        slots = np.full((self.n, max(model.max_out_degree, 1)), -1, dtype=np.int64)
        for i in range(self.n):
            out = model.out_edges(i)
            slots[i, :out.size] = out
        return slots

    @property
    def dt(self) -> float:
        """Control period, s."""
        return self.sim.dt

    @property
    def model(self) -> Any:
        """The MuJoCo ``MjModel``."""
        return self.sim.model

    @property
    def data(self) -> Any:
        """The MuJoCo ``MjData``."""
        return self.sim.data

    @property
    def reward_widths(self) -> dict[str, float]:
        """The reward kernels' widths (a copy)."""
        return dict(self._reward_widths)

    @property
    def scenario(self) -> FormationConfig:
        """The resolved config (it holds the scenario: ``name``, ``controller_gains``)."""
        return self.config

    def nominal_config(self) -> FormationConfig:
        """The controllers' config (the truth: the formation papers have no model error)."""
        return self.config

    # ------------------------------------------------------------------ episode
    def _start(self) -> tuple[FloatArray, FloatArray]:
        task, rng, model = self.config.task, self.np_random, self.labelled_formation
        spread = self.config.start_spread_m()
        yaw_spread = np.deg2rad(task.start_yaw_spread_deg)
        center = np.array(self.config.desired.center)
        for _ in range(1000):
            if task.start == "random":
                pos = center + rng.uniform(-spread / 2, spread / 2, size=(self.n, 3))
                yaws = np.zeros(self.n)
            else:
                pos = model.desired_positions + rng.uniform(-spread, spread, size=(self.n, 3))
                yaws = model.desired_yaws
            if self.config.desired.face_neighbours:
                yaws = bm.facing_yaws(pos, model.edges)
            yaws = yaws + rng.uniform(-yaw_spread, yaw_spread, size=self.n)
            pos[:, 2] = np.maximum(pos[:, 2], 4 * self.config.quadrotor.radius)
            gaps = np.linalg.norm(pos[:, None] - pos[None], axis=-1) + np.eye(self.n) * 1e9
            clear = _obstacle_clearance(pos, model)
            seen = bm.in_field_of_view(bm.bearings(pos, yaws, model.edges), None if (
                model.fov_half_angle is None) else model.fov_half_angle - _START_FOV_MARGIN)
            if (gaps.min() >= task.start_min_separation_m and seen.all()
                    and clear.min() > model.safety_distance):
                return pos, wrap_angle(yaws)
        raise ValueError(f"cannot place {self.n} agents {task.start_min_separation_m} m apart, "
                         "clear of the obstacles and seeing their neighbours (task.start_"
                         f"spread_m = {spread} m); change the start")

    def reset(self, *, seed: int | None = None,
              options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict[str, Any]]:
        """Start an episode: agents placed by ``task.start``, at rest and level."""
        super().reset(seed=seed)
        pos, yaws = self._start()
        self.formation = self.labelled_formation
        if self.config.desired.assignment == "free":
            self.formation, _ = assign_places(self.labelled_formation, pos,
                                              self.config.desired.face_neighbours)
        self.sim.reset(pos, yaws)
        stage = self._stage
        stage.origin[self._row] = pos.mean(axis=0)
        stage.effort_action[self._row] = 0.0
        self._ended = False
        self.before_post_step()
        stage.run(self._rows)
        return self._observe(), self._info(False)

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        """Hold one normalised action for one control period."""
        a = np.asarray(action, dtype=float)
        if a.shape != (self.action_map.size,):
            raise ValueError(f"action shape {a.shape} must be ({self.action_map.size},) for "
                             f"{self.n} quadrotors (v*, yaw rate each)")
        if not np.all(np.isfinite(a)):
            raise ValueError("action contains NaN or inf; allowed range is [-1, 1]")
        if self._ended:
            gym.logger.warn("step() called after the episode ended; call reset() first")
        clipped = np.clip(a, -1.0, 1.0)
        self.sim.load_command(self.action_map.to_physical(clipped))
        self.sim.advance()
        self._stage.effort_action[self._row] = clipped
        self.before_post_step()
        self._stage.run(self._rows)
        info = self._info(bool(np.any(clipped != a)))
        terminated = info["termination"] not in (None, "time_limit")
        truncated = info["termination"] == "time_limit"
        self._ended = terminated or truncated
        if self.render_mode == "human":
            self.render()
        return self._observe(), info["reward"], terminated, truncated, info

    # ------------------------------------------------------------------ sensing
    def before_post_step(self) -> None:
        """Set this copy's row of the coming post-step: this period's goal, its noise.

        The goal's desired bearings are this episode's (a place assignment's) or, with
        ``task.morph``, the morph's at the time reached; the sensing noise is drawn from the
        env's generator.
        """
        if self._morph is not None:
            self.formation = self._morph.at(float(self.sim.data.time))
        self._stage.desired[self._row] = self.formation.desired_bearings
        sigma, range_sigma = self._noise
        if sigma > 0:
            self.np_random.standard_normal(out=self._stage.noise_bearing[self._row])
        if range_sigma > 0:
            self.np_random.standard_normal(out=self._stage.noise_range[self._row])

    def _manoeuvre(self, time: float) -> tuple[FloatArray, float, float]:
        man = self.config.task.manoeuvre
        if man is None or time < man.start_time_s - 1e-9:
            return np.zeros(3), 0.0, 0.0
        return np.array(man.velocity), float(np.deg2rad(man.yaw_rate_deg_s)), man.scale_rate

    def reference_point(self, time: float | None = None) -> FloatArray:
        """The formation's reference point (m): the start centroid moved by the manoeuvre."""
        t = float(self.sim.data.time) if time is None else time
        man = self.config.task.manoeuvre
        origin = self._stage.origin[self._row]
        if man is None:
            return origin.copy()
        return origin + np.array(man.velocity) * max(0.0, t - man.start_time_s)

    def reference(self) -> FormationReference:
        """The broadcast reference now: desired bearings, manoeuvre, the team's centre."""
        t = float(self.sim.data.time)
        vel, yaw_rate, scale_rate = self._manoeuvre(t)
        return FormationReference(t, self.formation.desired_bearings.copy(), vel, yaw_rate,
                                  scale_rate, self._stage.readout.pos[self._row].mean(axis=0))

    def physical_state(self) -> dict[str, FloatArray]:
        """True state, SI units, world frame (the keys of a system without a load).

        ``time``, ``quad_pos``, ``quad_vel``, ``quad_quat``, ``quad_omega``, ``thrust`` and
        ``yaw`` (n,), rad; ``bearings`` (m, 3) and ``ranges`` (m,) of the true state.
        """
        st, e, r = self._stage, self._row, self._stage.readout
        return {"time": np.array(r.time[e]), "quad_pos": r.pos[e].copy(),
                "quad_vel": r.vel[e].copy(), "quad_quat": r.quat[e].copy(),
                "quad_omega": r.omega[e].copy(), "thrust": r.thrust[e].copy(),
                "yaw": st.yaw[e].copy(), "bearings": st.true_bearings[e].copy(),
                "ranges": st.true_ranges[e].copy()}

    def measurement(self) -> dict[str, FloatArray]:
        """What the agents measure now (noise and field of view applied).

        ``bearings`` (m, 3, zeros where not seen), ``visible`` (m,), ``ranges`` (m,), m,
        and each agent's own ``quad_pos``, ``quad_vel`` and ``yaw`` (onboard estimates,
        taken as exact), ``time``.
        """
        st, e, r = self._stage, self._row, self._stage.readout
        return {"time": np.array(r.time[e]), "bearings": st.bearings[e].copy(),
                "visible": st.visible[e].copy(), "ranges": st.ranges[e].copy(),
                "quad_pos": r.pos[e].copy(), "quad_vel": r.vel[e].copy(),
                "yaw": st.yaw[e].copy()}

    def bearing_error(self) -> float:
        """RMS bearing error per edge of the true state (dimensionless, about rad)."""
        return float(self._stage.scores[self._row, fk.BEARING_ERROR])

    # ------------------------------------------------------------------ outputs
    def _observe(self) -> np.ndarray:
        return self._stage.obs[self._row].copy()

    def own_bearing_columns(self) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
        """Where each agent's measured and desired bearings lie in the team observation.

        Returns:
            Two (n, 3 K) index arrays: agent i's measured bearings (zeros when not seen)
            and its desired ones, slot by slot (unused slots: zeros in both).
        """
        slot = np.arange(3)[None, :] + OWN_WIDTH + SLOT_WIDTH * np.arange(
            self._slots.shape[1])[:, None]
        measured = (np.arange(self.n)[:, None] * self.agent_width
                    + slot.reshape(-1)[None, :]).astype(np.int64)
        return measured, measured + 3

    def agent_observation(self, obs: np.ndarray, agent: int) -> np.ndarray:
        """Agent ``agent``'s block of a team observation (its own state and bearings)."""
        return np.asarray(obs).reshape(self.n, self.agent_width)[agent]

    def _info(self, clipped: bool) -> dict[str, Any]:
        """This copy's ``info`` (``clipped``: the action was clipped), from its stage row."""
        rows = self._stage.info(self._rows, np.array([clipped]))
        return {k: (v[0].item() if v.ndim == 1 and k != "termination" else v[0])
                for k, v in rows.items()}

    # ------------------------------------------------------------------ rendering
    def render(self) -> np.ndarray | None:
        """Render a frame (``rgb_array``) or update the viewer (``human``)."""
        return self._view.render()

    def close(self) -> None:
        """Release the renderer and viewer."""
        self._view.close()


def _obstacle_clearance(positions: FloatArray, model: FormationModel) -> FloatArray:
    """Each agent's distance to the nearest obstacle surface (n,), m (inf without any)."""
    if model.obstacle_radii.size == 0:
        return np.full(positions.shape[0], np.inf)
    d = np.linalg.norm(positions[:, None, :2] - model.obstacle_centers[None], axis=-1)
    return (d - model.obstacle_radii[None]).min(axis=1)
