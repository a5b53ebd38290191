"""Measurement noise of a scenario, drawn from the env's seeded generator."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from multilift.envs.scenario import MeasurementConfig

FloatArray = NDArray[np.float64]


def _rotate_quats(quat: FloatArray, max_angle: float, rng: np.random.Generator) -> FloatArray:
    """Compose each quaternion (k, 4) with a rotation of uniform angle about a random axis."""
    k = quat.shape[0]
    axis = rng.normal(size=(k, 3))
    axis /= np.linalg.norm(axis, axis=1, keepdims=True)
    half = 0.5 * rng.uniform(-max_angle, max_angle, size=k)
    dq = np.concatenate([np.cos(half)[:, None], np.sin(half)[:, None] * axis], axis=1)
    w1, v1 = dq[:, :1], dq[:, 1:]
    w2, v2 = quat[:, :1], quat[:, 1:]
    out = np.concatenate(
        [w1 * w2 - np.sum(v1 * v2, axis=1, keepdims=True),
         w1 * v2 + w2 * v1 + np.cross(v1, v2)], axis=1,
    )
    return out / np.linalg.norm(out, axis=1, keepdims=True)


def add_noise(
    meas: dict[str, FloatArray], cfg: MeasurementConfig, rng: np.random.Generator
) -> dict[str, FloatArray]:
    """Return ``meas`` with uniform noise on positions, attitudes and velocities."""
    out = dict(meas)
    if cfg.position_noise_m > 0:
        for key in ("quad_pos", "load_pos"):
            out[key] = meas[key] + rng.uniform(
                -cfg.position_noise_m, cfg.position_noise_m, meas[key].shape
            )
    if cfg.velocity_noise_m_s > 0:
        for key in ("quad_vel", "load_vel"):
            out[key] = meas[key] + rng.uniform(
                -cfg.velocity_noise_m_s, cfg.velocity_noise_m_s, meas[key].shape
            )
    if cfg.angle_noise_deg > 0:
        angle = np.deg2rad(cfg.angle_noise_deg)
        out["quad_quat"] = _rotate_quats(meas["quad_quat"], angle, rng)
        out["load_quat"] = _rotate_quats(meas["load_quat"][None], angle, rng)[0]
    return out
