"""Fly-Crane fly-through (walls with a gap) and full-pose tracking scenarios.

Covers: the walls of ``flycrane/fly-through`` are MuJoCo geoms where its config puts
them; a contact is found (and the clearance goes to zero) when the team is flown into a
wall; the cable-to-wall distance against dense sampling; the analytic backend refuses
walls; bad wall configs are refused naming the field; the references of the three
scenarios are smooth (finite differences of the position and velocity against the given
velocity and acceleration), start at rest and are feasible (cables taut, positive
capacity margin, far from singular; the fly-through's planned team clears the walls and
the gap is narrower than the team at home); and the robust kinematic controller flies
``flycrane/track-figure8`` and passes ``flycrane/fly-through`` in the simulator.
"""

from __future__ import annotations

from functools import cache

import gymnasium as gym
import numpy as np
import pytest

import multilift  # noqa: F401  (registers the ids)
from multilift.configs.schema import SystemConfig, load_system_config
from multilift.envs.core.scenario import load_scenario
from multilift.envs.core.trajectories import make_trajectory
from multilift.envs.models.cable_system import CableSystemModel
from multilift.envs.models.flycrane import FlyCraneModel, rotation_from_euler
from multilift.envs.models.wrench import system_capacity_margin
from multilift.envs.sim.walls import WALL_GEOMS, segment_box_distance, wall_boxes
from multilift.evaluation.episodes import run_episode
from multilift.evaluation.results_io import EpisodeResult

ENV_ID = "multilift/FlyCrane-v1"
FLY_THROUGH = "flycrane/fly-through"
TRACKS = ("flycrane/track-figure8", "flycrane/track-ellipse")
ANGLES = np.array([False] * 3 + [True] * 6)


def scenario_config(name: str) -> SystemConfig:
    """The Fly-Crane config with the scenario's overrides (its walls)."""
    return load_system_config("flycrane", None, **load_scenario(name, "flycrane").system_config)


def reference(name: str):
    """The scenario's trajectory around the Fly-Crane's home."""
    cfg = scenario_config(name)
    task = load_scenario(name, "flycrane").task
    return make_trajectory(task, FlyCraneModel.from_config(cfg).q_home, ANGLES), task


@pytest.mark.integration
def test_walls_are_built_where_the_config_says() -> None:
    env = gym.make(ENV_ID, scenario=FLY_THROUGH)
    walls = env.unwrapped.config.walls
    model = env.unwrapped.model
    left, right = (model.geom(name) for name in WALL_GEOMS)
    for geom in (left, right):
        assert geom.type[0] == 6  # mjGEOM_BOX
        assert geom.pos[0] == pytest.approx(walls.position)
        assert geom.size[0] == pytest.approx(walls.thickness / 2)
        assert geom.pos[2] - geom.size[2] == pytest.approx(0.0)  # on the floor
        assert geom.pos[2] + geom.size[2] == pytest.approx(walls.height)
    # The gap between their inner faces, and the span of their outer ones.
    assert left.pos[1] + left.size[1] == pytest.approx(walls.gap_center - walls.gap_width / 2)
    assert right.pos[1] - right.size[1] == pytest.approx(walls.gap_center + walls.gap_width / 2)
    assert right.pos[1] + right.size[1] - (left.pos[1] - left.size[1]) == pytest.approx(
        walls.span)
    _, info = env.reset(seed=0)
    assert info["wall_contact"] is False and info["load_past_walls"] is False
    assert 0.3 < info["wall_clearance_m"] < walls.position
    env.close()


@pytest.mark.integration
def test_a_contact_is_found_when_the_team_is_flown_into_a_wall() -> None:
    # Walls 1.35 m ahead with the gap far to the side: flying +x at 0.5 m/s hits them.
    scenario = {"base": FLY_THROUGH, "task": {"kind": "hover", "duration_s": 5.0},
                "system_config": {"walls": {"position": 1.35, "gap_center": 4.0,
                                            "span": 12.0}}}
    env = gym.make(ENV_ID, scenario=scenario, action_level="velocity")
    env.reset(seed=0)
    action = np.tile([0.5 / env.unwrapped.config.quadrotor.max_velocity, 0.0, 0.0], 3)
    clearances, contact_step = [], None
    for step in range(300):
        _, _, terminated, _, info = env.step(action)
        clearances.append(info["wall_clearance_m"])
        if info["wall_contact"]:
            contact_step = step
            break
        assert not terminated
    assert contact_step is not None, f"no contact; clearances down to {min(clearances):.3f} m"
    assert clearances[-1] <= 1e-3  # touching (MuJoCo's contact: distance <= 0)
    assert clearances[0] > 0.1 and np.all(np.diff(clearances) < 1e-4)  # closing in
    # The quadrotor 0, leading at +x, is the one that touches: MuJoCo's contact sensor.
    sensor = env.unwrapped.data.sensor("walls/quad0").data
    assert sensor[0] > 0
    env.close()


def test_cable_to_wall_distance_matches_dense_sampling() -> None:
    rng = np.random.default_rng(0)
    center, half = np.array([1.0, -0.5, 1.5]), np.array([0.05, 2.0, 1.5])
    start, end = rng.uniform(-1, 3, (200, 3)), rng.uniform(-1, 3, (200, 3))
    s = np.linspace(0.0, 1.0, 20001)
    points = start[:, None] + s[None, :, None] * (end - start)[:, None]
    sampled = np.linalg.norm(np.maximum(np.abs(points - center) - half, 0.0), axis=2).min(1)
    got = segment_box_distance(start, end, center, half)
    step = np.linalg.norm(end - start, axis=1) / 20000
    assert np.all(got <= sampled + 1e-9) and np.all(sampled - got <= step)
    assert np.any(got == 0.0) and np.any(got > 0.5)  # both crossing and clear segments


def test_the_analytic_backend_refuses_walls() -> None:
    with pytest.raises(ValueError, match="fidelity='analytic'.*walls"):
        gym.make(ENV_ID, scenario={"base": FLY_THROUGH,
                                   "measurement": {"rate_hz": None, "latency_s": 0.0}},
                 fidelity="analytic")


@pytest.mark.parametrize(("walls", "field"), [
    ({"gap_width": 6.5}, "walls.gap_width"),
    ({"gap_width": -1.0}, "walls.gap_width"),
    ({"thickness": 0.0}, "walls.thickness"),
    ({"position": 0.5}, "walls.position"),  # through the team at home
])
def test_bad_walls_are_refused_naming_the_field(walls: dict, field: str) -> None:
    base = {"position": 1.5, "gap_width": 1.5, "span": 6.0}
    with pytest.raises(ValueError, match=field.replace(".", r"\.")):
        load_system_config("flycrane", {"walls": {**base, **walls}})


def test_a_ramp_is_refused_on_a_task_without_oscillation() -> None:
    with pytest.raises(ValueError, match=r"task\.ramp_time_s"):
        load_scenario({"base": FLY_THROUGH, "task": {"ramp_time_s": 2.0}}, "flycrane")


@pytest.mark.parametrize("name", (FLY_THROUGH, *TRACKS))
def test_references_are_smooth_with_their_derivatives(name: str) -> None:
    traj, task = reference(name)
    h = 1e-4
    times = np.arange(0.0, task.duration_s, 0.05) + 2 * h
    now, before, after = traj(times), traj(times - h), traj(times + h)
    vel_fd = (after.pos - before.pos) / (2 * h)
    acc_fd = (after.vel - before.vel) / (2 * h)
    assert np.max(np.abs(vel_fd - now.vel)) < 1e-5
    assert np.max(np.abs(acc_fd - now.acc)) < 1e-3
    start = traj(0.0)
    assert np.allclose(start.vel, 0.0) and np.allclose(start.acc, 0.0)  # from rest
    assert np.any(np.ptp(now.pos[:, 3:6], axis=0) > np.deg2rad(9))  # the attitude moves


@pytest.mark.parametrize("name", (FLY_THROUGH, *TRACKS))
def test_references_are_feasible(name: str) -> None:
    traj, task = reference(name)
    cfg = scenario_config(name)
    crane, cables = FlyCraneModel.from_config(cfg), CableSystemModel.from_config(cfg)
    for t in np.arange(0.0, task.duration_s, 0.25):
        ref = traj(t)
        quads, rot = crane.forward_kinematics(ref.pos), rotation_from_euler(ref.pos[3:6])
        dirs = cables.cable_directions(quads, ref.pos[:3], rot)
        assert np.min(cables.static_tensions(dirs, rot)) > 0.3  # N: taut at rest
        assert crane.singularity_measure(ref.pos).sigma_min > 0.3
        gamma = system_capacity_margin(cables, quads, ref.pos[:3], load_rot=rot,
                                       load_acc=ref.acc[:3])
        # Home's margin is 0.49 N; the narrowed team's (alpha 78 deg) 0.23 N.
        assert gamma > 0.1, f"{name} at t = {t}: capacity margin {gamma:.3g} N"


def test_the_planned_fly_through_clears_the_walls_of_a_gap_narrower_than_the_team() -> None:
    traj, task = reference(FLY_THROUGH)
    cfg = scenario_config(FLY_THROUGH)
    walls, crane, radius = cfg.walls, FlyCraneModel.from_config(cfg), cfg.quadrotor.radius
    home = crane.forward_kinematics(crane.q_home)
    assert walls.gap_width < np.ptp(home[:, 1]) + 2 * radius  # narrower than at home...
    for psi in np.deg2rad(np.arange(0, 120, 5)):  # ... and than at any yaw, alpha at home
        q = crane.q_home.copy()
        q[5] = psi
        assert walls.gap_width < np.ptp(crane.forward_kinematics(q)[:, 1]) + 2 * radius
    owner = [c.quadrotor for c in cfg.cables]
    load = cfg.load
    corners = np.array([[sx, sy, 0.0] for sx, sy in ((1, 1), (1, -1), (-1, -1), (-1, 1))]
                       ) * load.radius
    quads, anchors, edges = [], [], []  # the team along the plan, every 20 ms
    for t in np.arange(0.0, task.duration_s, 0.02):
        q = traj(t).pos
        rot = rotation_from_euler(q[3:6])
        quads.append(crane.forward_kinematics(q))
        anchors.append(q[:3] + np.array([c.anchor for c in cfg.cables]) @ rot.T)
        edges.append(q[:3] + corners @ rot.T)  # the platform's box, by its edges
    quad, anchor, edge = (np.concatenate(x) for x in (quads, anchors, edges))
    cable_quad = np.concatenate([q[owner] for q in quads])
    edge_end = np.concatenate([np.roll(e, 1, 0) for e in edges])
    clearance = min(min(np.min(segment_box_distance(quad, quad, center, half)) - radius,
                        np.min(segment_box_distance(cable_quad, anchor, center, half)),
                        np.min(segment_box_distance(edge, edge_end, center, half))
                        - load.thickness)
                    for center, half in wall_boxes(walls))
    assert clearance > 0.1
    assert traj(task.duration_s).pos[0] > walls.position + walls.thickness / 2 + load.radius


@cache
def fly(scenario: str) -> EpisodeResult:
    """One run of the robust kinematic controller (seed 0)."""
    return run_episode("flycrane", "robust-kinematic", scenario, 0,
                       env_kwargs={"compute_capacity_margin": False, "compute_hinf": False})


@pytest.mark.integration
def test_robust_kinematic_tracks_the_figure_eight() -> None:
    m = fly("flycrane/track-figure8").metrics
    assert not m["crashed"] and m["success"]
    assert m["rms_position_error_m"] < 0.05  # measured 25 mm (seed 0): the kinematic lag
    assert m["rms_attitude_error_deg"] < 2.5  # measured 1.1 deg
    assert m["wall_contacts"] is None


@pytest.mark.integration
def test_robust_kinematic_passes_the_gap_without_contact() -> None:
    m = fly(FLY_THROUGH).metrics
    assert m["passed_walls"] and m["wall_contacts"] == 0 and not m["crashed"]
    assert m["success"] and m["failure_reason"] is None
    assert 0.05 < m["min_wall_clearance_m"] < 0.3
