"""Decentralized baselines: every quadrotor runs its own copy of a centralized controller.

Quadrotor i measures itself and the load with its own sensors (optionally with its own
noise, ``agent_noise``) and builds the team measurement the controller needs from

- the other quadrotors' states as communicated (``communication`` with ``neighbours``:
  over the lossy, delayed links of :class:`~multilift.envs.models.communication.
  CommunicationChannel`, the last received value held), the C-controller of the FPR
  paper ("zeta_j are shared between the drones"); or
- their DESIRED states where they are not communicated (``neighbours: False``), the
  NC-controller of the FPR paper ("using of desired state zeta^d_j for the other drones
  on each drone i"): quadrotor j placed where the reference's coordinates of its cable
  put it relative to the load quadrotor i measures.

It then runs the controller on that measurement and keeps only its own row of the
output. All n views of N copies go through the controller in one batched call (N n
rows). With perfect links and no agent noise each view is the team measurement, so the
output equals the centralized controller's, bit for bit (tested).

Options (the ``gains`` of a decentralized registry entry, beside the base gains):
``communication`` (``neighbours``, ``delay_steps``, ``drop_rate``), ``agent_noise``
(``position_m``, ``velocity_m_s``: half-widths of uniform noise on what each agent's own
sensors measure of itself and the load), ``camera`` (``position_m``, ``angle_deg``:
standard deviations of Gaussian noise on the load pose each agent's onboard camera
measures, the FPR paper's virtual camera, :data:`PAPER_CAMERA`; the load's velocities stay
as measured) and ``seed`` (of the drops and the agent noise, drawn again from the seed at
every ``reset()``).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any, Protocol

import numpy as np
from numpy.typing import NDArray

from multilift.controllers.base import Controller, Measurement, batch_inputs
from multilift.envs.models.acts_geometry import cable_frames
from multilift.envs.models.communication import CommunicationChannel, check_communication
from multilift.envs.models.faults import comm_lost, sensor_bias
from multilift.envs.models.flycrane import euler_from_rotation
from multilift.envs.models.reference import Reference
from multilift.envs.models.rotations import quats_to_rots

FloatArray = NDArray[np.float64]
#: Option keys of a decentralized controller (the rest are the base controller's gains).
OPTION_KEYS = ("communication", "agent_noise", "camera", "seed")


def split_options(gains: Mapping[str, Any] | None) -> tuple[dict[str, Any] | None,
                                                             dict[str, Any]]:
    """Split a decentralized entry's ``gains`` into the base gains and the options."""
    gains = dict(gains or {})
    options = {k: gains.pop(k) for k in OPTION_KEYS if k in gains}
    return gains or None, options


class ACTSView:
    """ACTS (and any point-load team): quadrotor j from the reference's cable angles.

    x_j = x_p + l_j u_j, for the n cables of the model.
    """

    own_keys = ("quad_pos", "quad_vel")

    def __init__(self, model: Any) -> None:
        self.lengths = np.asarray(model.lengths, dtype=float)
        n = self.lengths.size
        self.tails = {"quad_pos": (n, 3), "quad_vel": (n, 3), "load_pos": (3,),
                      "load_vel": (3,)}

    def desired(self, meas: dict[str, FloatArray], pos: FloatArray,
                vel: FloatArray) -> dict[str, FloatArray]:
        """Quadrotor positions and velocities (N, n, 3) the reference puts at the load.

        Paper (ACTS), loop closure x_j = x_p + l_j u_j and its rate
        xdot_j = xdot_p + l_j (u_phi phidot_j + u_theta thetadot_j).
        """
        frames = cable_frames(pos[:, 3:])
        l_j = self.lengths[:, None]
        rates = vel[:, 3:].reshape(-1, self.lengths.size, 2)
        qpos = meas["load_pos"][:, None] + l_j * frames.u
        qvel = meas["load_vel"][:, None] + l_j * (frames.u_phi * rates[..., :1]
                                                 + frames.u_theta * rates[..., 1:])
        return {"quad_pos": qpos, "quad_vel": qvel}


class FlyCraneView:
    """Fly-Crane: quadrotor j at p_R = f([p_L, eta_L, alpha^d]) of the measured load pose."""

    tails = {"quad_pos": (3, 3), "load_pos": (3,), "load_quat": (4,)}
    own_keys = ("quad_pos",)

    def __init__(self, model: Any) -> None:
        self.model = model

    def desired(self, meas: dict[str, FloatArray], pos: FloatArray,
                vel: FloatArray) -> dict[str, FloatArray]:
        """Quadrotor positions (N, 3, 3) of the measured load pose and the desired alpha.

        Paper (Fly-Crane), eqs. (1)-(2): p_R = f(q) with q = [p_L, eta_L, alpha_d].
        """
        rot = quats_to_rots(meas["load_quat"] / np.linalg.norm(meas["load_quat"], axis=-1,
                                                                keepdims=True))
        q = np.concatenate([meas["load_pos"], euler_from_rotation(rot), pos[:, 6:9]], axis=1)
        return {"quad_pos": np.stack([self.model.forward_kinematics(row) for row in q])}


class FprView:
    """FPR: quadrotor j at its leg's end, at theta_j^d, on the platform pose i measures.

    Quadrotor i measures the platform's pose with its own camera.
    """

    tails = {"quad_pos": (3, 3), "quad_vel": (3, 3), "load_pos": (3,), "load_vel": (3,),
             "load_quat": (4,), "load_omega": (3,)}
    own_keys = ("quad_pos", "quad_vel")

    def __init__(self, model: Any) -> None:
        self.model = model

    def desired(self, meas: dict[str, FloatArray], pos: FloatArray,
                vel: FloatArray) -> dict[str, FloatArray]:
        """Quadrotor positions and velocities (N, 3, 3) of the measured platform and theta^d.

        Paper (FPR), NC-controller: x_j = p + R (r_j + l u_j(theta_j^d)) and
        xdot_j = v + R (omega x c_j + l du_j/dtheta theta_dot_j^d), c_j = r_j + l u_j.
        """
        model = self.model
        rot = quats_to_rots(meas["load_quat"] / np.linalg.norm(meas["load_quat"], axis=-1,
                                                                keepdims=True))
        qpos, qvel = np.empty((pos.shape[0], 3, 3)), np.empty((pos.shape[0], 3, 3))
        for b in range(pos.shape[0]):
            u, du = model.leg_directions(pos[b, 6:9])
            c = model.attach + model.leg_length * u
            rate = np.cross(meas["load_omega"][b], c) + model.leg_length * du * vel[b, 6:9, None]
            qpos[b] = meas["load_pos"][b] + c @ rot[b].T
            qvel[b] = meas["load_vel"][b] + rate @ rot[b].T
        return {"quad_pos": qpos, "quad_vel": qvel}


class AgentView(Protocol):
    """What a system's view gives the decentralized controller (the classes above)."""

    @property
    def tails(self) -> Mapping[str, tuple[int, ...]]:
        """Trailing shape of each measured key."""

    @property
    def own_keys(self) -> tuple[str, ...]:
        """The keys each agent measures of itself (and sends to its neighbours)."""

    def desired(self, meas: dict[str, FloatArray], pos: FloatArray,
                vel: FloatArray) -> dict[str, FloatArray]:
        """The other agents' keys as the reference puts them (without communication)."""


VIEWS: dict[str, Callable[[Any], AgentView]] = {
    "acts": ACTSView, "cableteam": ACTSView, "flycrane": FlyCraneView, "fpr": FprView}
#: The FPR paper's virtual camera: Gaussian noise of 2 cm (each axis) on the relative
#: position and 2 deg (each axis of the rotation vector) on the relative attitude.
PAPER_CAMERA = {"position_m": 0.02, "angle_deg": 2.0}


class DecentralizedController(Controller):
    """n copies of ``base``, one per quadrotor, each on its own view (see the module).

    Args:
        base: The centralized controller (its ``model`` is the nominal model).
        system: ``acts``, ``cableteam``, ``flycrane`` or ``fpr`` (how a desired state places a
            quadrotor).
        communication: As :func:`~multilift.envs.models.communication.check_communication`;
            default perfect links (``{"neighbours": True}``).
        agent_noise: ``{"position_m": a, "velocity_m_s": b}``.
        camera: ``{"position_m": s_p, "angle_deg": s_a}``: each agent's camera noise on
            the load pose (needs ``load_quat`` in the view: the FPR).
        seed: Seed of the drops and the agent noise.
    """

    def __init__(self, base: Controller, system: str, communication: Any = True,
                 agent_noise: Mapping[str, float] | None = None,
                 camera: Mapping[str, float] | None = None, seed: int = 0) -> None:
        self.base = base
        self.action_level = base.action_level
        self.view = VIEWS[system](base.model)  # type: ignore[attr-defined]
        self.communication = check_communication(communication)
        noise = dict(agent_noise or {})
        unknown = set(noise) - {"position_m", "velocity_m_s"}
        if unknown:
            raise ValueError(f"agent_noise keys {sorted(unknown)} unknown; allowed "
                             "['position_m', 'velocity_m_s']")
        self.noise = {k: float(noise.get(k, 0.0)) for k in ("position_m", "velocity_m_s")}
        if any(not np.isfinite(v) or v < 0 for v in self.noise.values()):
            raise ValueError(f"agent_noise={noise!r} must be finite half-widths >= 0")
        cam = dict(camera or {})
        unknown = set(cam) - {"position_m", "angle_deg"}
        if unknown:
            raise ValueError(f"camera keys {sorted(unknown)} unknown; allowed "
                             "['angle_deg', 'position_m']")
        self.camera = {k: float(cam.get(k, 0.0)) for k in ("position_m", "angle_deg")}
        if any(not np.isfinite(v) or v < 0 for v in self.camera.values()):
            raise ValueError(f"camera={cam!r} must be finite standard deviations >= 0")
        self.seed = int(seed)
        self.faults: tuple[Any, ...] = ()
        self.reset()

    def set_faults(self, faults: Any) -> None:
        """Fly under the scenario's agent faults (:mod:`multilift.envs.models.faults`).

        Its ``comm`` windows cut links, its ``sensor`` biases shift what an agent
        measures of itself (and so what it sends).
        """
        self.faults = tuple(faults)

    def reset(self) -> None:
        """Reset the base controller, the links and the random draws."""
        self.base.reset()
        self.rng = np.random.default_rng(self.seed)
        self.channel: CommunicationChannel | None = None

    def _own_measurements(self, m: dict[str, FloatArray], n: int) -> dict[str, FloatArray]:
        """What each agent's sensors measure (N, n, ...): the team measurement plus its noise."""
        out = {key: np.repeat(arr[:, None], n, axis=1) for key, arr in m.items()}
        for key, amp in (("pos", self.noise["position_m"]), ("vel", self.noise["velocity_m_s"])):
            if amp == 0.0:
                continue
            for name in (f"quad_{key}", f"load_{key}"):
                if name in out:
                    out[name] = out[name] + self.rng.uniform(-amp, amp, out[name].shape)
        sigma_p, sigma_a = self.camera["position_m"], np.deg2rad(self.camera["angle_deg"])
        if sigma_p > 0:
            out["load_pos"] = out["load_pos"] + self.rng.normal(0.0, sigma_p,
                                                                out["load_pos"].shape)
        if sigma_a > 0:
            out["load_quat"] = _rotate_quats(out["load_quat"], self.rng.normal(
                0.0, sigma_a, out["load_quat"].shape[:-1] + (3,)))
        return out

    def compute(self, measurement: Measurement, reference: Reference) -> FloatArray:
        """Each quadrotor's own row of the controller's output on its own view.

        Same shapes as the base controller: (n, 3), or (N, n, 3) batched.
        """
        view = self.view
        inputs = batch_inputs(measurement, view.tails, reference, np.shape(reference.pos)[-1],
                              reference_groups=(("pos",), ("vel",), ("acc",)))
        m, num = inputs.measurement, inputs.size
        n = m["quad_pos"].shape[1]
        own = self._own_measurements(m, n)  # [:, i] is agent i's
        idx = np.arange(n)
        time = float(np.asarray(reference.time, dtype=float).reshape(-1)[0])
        if self.faults:
            bias = sensor_bias(self.faults, n, time)
            own["quad_pos"][:, idx, idx] += bias
        views = {key: own[key].copy() for key in own}  # (N, n viewers, ...)
        if self.communication["neighbours"]:
            sent = np.concatenate([own[k][:, idx, idx].reshape(num, n, -1)
                                   for k in view.own_keys], axis=2)
            if self.channel is None or self.channel.num != num:
                self.channel = CommunicationChannel(num, n, sent.shape[2],
                                                    self.communication["delay_steps"],
                                                    self.communication["drop_rate"])
                self.channel.reset(sent)
            draws = (self.rng.random((num, n, n)) if self.communication["drop_rate"] > 0
                     else None)
            lost = comm_lost(self.faults, n, time) if self.faults else None
            if lost is not None and lost.any():
                draws = np.ones((num, n, n)) if draws is None else draws
                draws[:, lost] = -1.0  # below any drop rate: lost
            held = self.channel.transmit(sent, draws)  # (N, receiver, sender, width)
            start = 0
            for key in view.own_keys:
                views[key] = held[..., start: start + 3].copy()
                start += 3
        else:
            flat = {key: arr.reshape((num * n,) + arr.shape[2:]) for key, arr in own.items()}
            desired = view.desired(flat, np.repeat(inputs.pos, n, axis=0),
                                   np.repeat(inputs.vel, n, axis=0))
            for key, arr in desired.items():
                views[key] = arr.reshape((num, n) + arr.shape[1:])
        for key in view.own_keys:  # each agent measures itself
            views[key][:, idx, idx] = own[key][:, idx, idx]
        flat = {key: arr.reshape((num * n,) + arr.shape[2:]) for key, arr in views.items()}
        if "time" in measurement:
            flat["time"] = np.repeat(np.broadcast_to(np.asarray(measurement["time"], float),
                                                     (num,)), n)
        assert inputs.acc is not None  # requested in reference_groups
        acc = np.repeat(inputs.acc, n, axis=0)
        ref = Reference(np.zeros(num * n), np.repeat(inputs.pos, n, axis=0),
                        np.repeat(inputs.vel, n, axis=0), acc)
        out = self.base.compute(flat, ref).reshape(num, n, n, -1)
        self._team = (num, n)
        return inputs.unbatch(out[:, idx, idx])

    @property
    def desired_wrench(self) -> FloatArray:
        """The base controller's desired wrench (the FPR impedance's tau_e^d)."""
        return self.base.desired_wrench  # type: ignore[attr-defined]

    def wrench_estimate(self) -> FloatArray | None:
        """The agents' mean wrench estimate (N, 6), where the base controller has one."""
        get = getattr(self.base, "wrench_estimate", None)
        est = get() if get is not None else None
        if est is None:
            return None
        num, n = self._team
        return est.reshape(num, n, -1).mean(axis=1)


def _rotate_quats(quat: FloatArray, rotvec: FloatArray) -> FloatArray:
    """Unit quaternions (..., 4) turned by the rotation vectors (..., 3) (rad, body side)."""
    angle = np.linalg.norm(rotvec, axis=-1, keepdims=True)
    axis = rotvec / np.maximum(angle, 1e-12)
    w1, v1 = np.cos(0.5 * angle), np.sin(0.5 * angle) * axis
    w0, v0 = quat[..., :1], quat[..., 1:]
    w = w0 * w1 - np.sum(v0 * v1, axis=-1, keepdims=True)
    v = w0 * v1 + w1 * v0 + np.cross(v0, v1)
    out = np.concatenate([w, v], axis=-1)
    return out / np.linalg.norm(out, axis=-1, keepdims=True)
