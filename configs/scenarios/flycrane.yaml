# Fly-Crane scenarios (names flycrane/<key>): the paper's four experiments, and hover.
# Task coordinates: q = [p_L (m, 3), eta_L = (phi, theta, psi) (deg, ZYX), alpha (deg, 3)].
# The paper's target: p_L = (0.28, -0.06, 0.7) m, eta_L = (8, 13, 53) deg,
# alpha = (32, 20, 62) deg reached in T = 20 s. Our start is the shipped home (load 1 m up,
# level, alpha = 60 deg): the paper's start configuration is not given; from home the
# quintic keeps every cable taut (positive static tensions all along; see the tests).
hover:
  description: Hold the home configuration (RL default task)
  control_rate_hz: 100
  task: {kind: hover, duration_s: 10.0}

nominal: &nominal
  description: "Experiment 1: nominal model, quintic to the paper's target in 20 s"
  control_rate_hz: 100
  # Mocap at 120 Hz (the paper's), 5 ms latency, and some noise ("measurement errors and
  # noise are still present"): +-1 mm on positions, +-0.25 deg on attitudes.
  measurement: {rate_hz: 120, latency_s: 0.005, position_noise_m: 0.001, angle_noise_deg: 0.25}
  task: &reach
    kind: quintic
    duration_s: 26.0
    start_time_s: 1.0
    move_time_s: 20.0
    goal: [0.28, -0.06, 0.7, 8.0, 13.0, 53.0, 32.0, 20.0, 62.0]
    initial_noise: [0, 0, 0, 0, 0, 0, 0, 0, 0]

cable-error:
  <<: *nominal
  description: "Experiment 2: nominal cable lengths +10 %"
  model_error: {cable_length_scale: 1.1}

disturbance:
  <<: *nominal
  description: "Experiment 3: +[1.7, 1.7, 1.7] N added at each vehicle's low level from 10 s"
  disturbance: {low_level_force_n: [1.7, 1.7, 1.7], start_time_s: 10.0}

# Fast: the quasi-static assumption is violated on purpose; cable 5 goes slack for about
# 0.17 s at t = 3 s (braking out of the first leg) and the platform lags by up to 11 cm,
# but nothing crashes (tests/test_flycrane_closed_loop.py).
fast:
  <<: *nominal
  description: "Experiment 4: fast legs, up to ~3 m/s^2 and ~1.5 m/s, then the target"
  task:
    kind: waypoints
    duration_s: 12.0
    start_time_s: 1.0
    move_time_s: 1.6
    waypoints:
      - [-0.5, -0.4, 1.0, 0.0, 0.0, 0.0, 60.0, 60.0, 60.0]
      - [0.5, 0.4, 1.0, 0.0, 0.0, 30.0, 60.0, 60.0, 60.0]
      - [0.28, -0.06, 0.7, 8.0, 13.0, 53.0, 32.0, 20.0, 62.0]
    initial_noise: [0, 0, 0, 0, 0, 0, 0, 0, 0]

# Training scenario of the residual policy (configs/train/flycrane_residual.yaml): the
# nominal experiment with a low-level bias force drawn per episode from the env's
# generator: each axis uniform in [-1.7, 1.7] N (the paper's magnitude, any direction),
# starting at a time uniform in [0, 40] s (so about a third of the 26 s episodes stay
# undisturbed: the policy must leave the nominal flight alone). Held-out seeds of it are
# the evaluation.
random-disturbance:
  <<: *nominal
  description: "Nominal experiment with a random low-level force (<= 1.7 N per axis) from a random time (0-40 s)"
  disturbance:
    random: {low_level_force_max_n: 1.7, start_time_s: [0.0, 40.0]}

# Decentralized baselines under degraded sensing and links (these options reach only
# the decentralized controllers; the centralized row is the reference).
agent-noise:
  <<: *nominal
  description: "Experiment 1; each quadrotor's own sensors +-5 mm (decentralized)"
  controller_gains:
    robust-kinematic-decentralized: {agent_noise: {position_m: 0.005}}
    robust-kinematic-nc: {agent_noise: {position_m: 0.005}}
comm-loss:
  <<: *nominal
  description: "Experiment 1; links delayed 100 ms, half of the messages lost (decentralized)"
  controller_gains:
    robust-kinematic-decentralized: {communication: {delay_steps: 10, drop_rate: 0.5}}

# Recovery from a harsh start (task.harsh_start; the distributions as acts/recovery's,
# documented in HarshStartConfig): the platform up to 0.5 m from its target, level
# attitude perturbed by +-10 deg per Euler angle and each cable-pair angle alpha by
# +-5 deg (task.initial_noise), 1 or 2 quadrotors moved toward their two anchors'
# midpoint by 5-30 % (both their cables slack), tilts up to 30 deg, speeds up to 1.5 m/s
# (the platform does not rotate). Success: the platform within 5 cm and 5 deg of its
# target over the last 2 s, no crash.
recovery:
  description: "Recovery: platform <= 0.5 m off, +-10 deg per angle, <= 1.5 m/s, tilts <= 30 deg, 1-2 quadrotors slack"
  control_rate_hz: 100
  task:
    kind: hover
    duration_s: 10.0
    initial_noise: [0, 0, 0, 10, 10, 10, 5, 5, 5]
    harsh_start:
      load_offset_max_m: 0.5
      speed_max_m_s: 1.5
      tilt_max_deg: 30.0
      slack_quadrotors: [1, 2]
      slack_shortening: [0.05, 0.3]
# Fly-through and full-pose tracking (issue 25), with the paper's sensing (mocap 120 Hz,
# 5 ms, noise) and the default start perturbation (+-2 cm, +-2 deg).
#
# fly-through: two walls (static boxes with contact, config.walls) in the plane
# x = 1.5 m, 3 m tall, leave a 1.5 m gap; at home the team is 1.89 m wide across it
# (quadrotor hulls of radius 0.25 m included), and 1.71 m at its best yaw, so turning
# alone cannot pass it. The robust kinematic controller tracks q = [p_L, eta_L, alpha],
# and through p_R = f(q) (the paper's eqs. (1)-(2)) alpha is the team's width: at alpha = 78 deg the quadrotors stand 0.47 m (not
# 0.81 m) from the platform's centre, 0.81 m apart, and with psi = 90 deg the team spans
# y in [-0.485, 0.72] m about the platform: 1.20 m wide. The reference narrows and turns
# in place, moves the platform 3 m along x with y = -0.12 m (the narrowed team centred in
# the gap, 0.15 m from each wall), then widens again past the walls. Success: the load
# ends past the walls, no period in contact with them, no crash.
fly-through:
  <<: *nominal
  description: "Through a 1.5 m gap between walls (1.89 m team): narrow (alpha 78 deg), yaw 90 deg, pass"
  system_config:
    walls: {position: 1.5, thickness: 0.1, height: 3.0, span: 6.0, gap_width: 1.5,
            gap_center: 0.0}
  task:
    kind: waypoints
    duration_s: 21.0
    start_time_s: 1.0
    move_time_s: 6.0
    waypoints:
      - [0.0, -0.12, 1.0, 0.0, 0.0, 90.0, 78.0, 78.0, 78.0]
      - [3.0, -0.12, 1.0, 0.0, 0.0, 90.0, 78.0, 78.0, 78.0]
      - [3.0, -0.12, 1.0, 0.0, 0.0, 90.0, 60.0, 60.0, 60.0]

# Full-pose tracking: the platform's position and attitude (roll, pitch, yaw) follow a
# figure-eight or an ellipse around home, alpha held at 60 deg; the amplitudes grow from
# zero over the first 3 s (ramp_time_s), so the reference starts at rest.
# Figure-eight (10 s period): x = 0.6 sin(wt), y = 0.3 sin(2wt), z = 1 + 0.1 sin(2wt),
# psi = 30 sin(wt) deg, phi = 5 sin(2wt) deg, theta = 5 cos(wt) deg.
track-figure8:
  <<: *nominal
  description: "Full pose along a figure-eight (0.6 x 0.3 m, yaw +-30 deg, roll/pitch +-5 deg, 10 s)"
  task:
    kind: trigonometric
    duration_s: 23.0
    ramp_time_s: 3.0
    amplitude: [0.6, 0.3, 0.1, 5.0, 5.0, 30.0, 0.0, 0.0, 0.0]
    frequency_hz: [0.1, 0.2, 0.2, 0.2, 0.1, 0.1, 0, 0, 0]
    phase_deg: [0.0, 0.0, 0.0, 0.0, 90.0, 0.0, 0.0, 0.0, 0.0]
# Ellipse (10 s period): x = 0.6 sin(wt), y = 0.4 cos(wt), psi = 20 cos(wt) deg (the
# platform turns with the ellipse), phi = 5 sin(wt) deg, theta = 5 cos(wt) deg.
track-ellipse:
  <<: *nominal
  description: "Full pose along an ellipse (0.6 x 0.4 m, yaw +-20 deg, roll/pitch +-5 deg, 10 s)"
  task:
    kind: trigonometric
    duration_s: 23.0
    ramp_time_s: 3.0
    amplitude: [0.6, 0.4, 0.0, 5.0, 5.0, 20.0, 0.0, 0.0, 0.0]
    frequency_hz: [0.1, 0.1, 0, 0.1, 0.1, 0.1, 0, 0, 0]
    phase_deg: [0.0, 90.0, 0.0, 0.0, 90.0, 90.0, 0.0, 0.0, 0.0]
