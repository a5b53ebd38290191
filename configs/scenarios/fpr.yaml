# Flying Parallel Robot scenarios (names fpr/<key>). Task coordinates:
# x = [p (m, 3), eta = (phi, theta, psi) (deg, ZYX), theta_i (deg, 3: leg elevations)].
# Home: platform 1 m up, level, legs at 45 deg.
hover:
  description: Hold the home configuration (RL default task)
  control_rate_hz: 100
  task: {kind: hover, duration_s: 10.0}

# The paper's first experiment: control of the internal configuration (the leg angles)
# and of the platform orientation, the platform held in place: the legs swing +-10 deg
# and the platform rolls and pitches +-5 deg (phases apart), for 20 s.
track:
  description: "Exp. 1: leg angles +-10 deg and platform roll/pitch +-5 deg (sines)"
  control_rate_hz: 100
  task:
    kind: trigonometric
    duration_s: 20.0
    amplitude: [0, 0, 0, 5.0, 5.0, 0, 10.0, 10.0, 10.0]
    frequency_hz: [0, 0, 0, 0.1, 0.1, 0, 0.15, 0.15, 0.15]
    phase_deg: [0, 0, 0, 0, 90, 0, 0, 120, 240]

# The paper's second experiment: precise positioning of the platform by teleoperation, a
# sequence of setpoints reached by quintic legs of 3 s.
teleop:
  description: "Exp. 2: teleoperated positioning, 4 setpoints by 3 s quintic legs"
  control_rate_hz: 100
  task:
    kind: waypoints
    duration_s: 14.0
    start_time_s: 1.0
    move_time_s: 3.0
    waypoints:
      - [0.3, 0.0, 1.0, 0, 0, 0, 45, 45, 45]
      - [0.3, 0.3, 1.2, 0, 0, 0, 45, 45, 45]
      - [0.0, 0.3, 1.2, 0, 0, 30, 45, 45, 45]
      - [0.0, 0.0, 1.0, 0, 0, 0, 45, 45, 45]
    initial_noise: [0, 0, 0, 0, 0, 0, 0, 0, 0]

# A constant wrench on the platform from 2 s (force world, torque world): the observer
# estimates it (eqs. 10-12) and the impedance yields to it by (K^d)^-1 tau_e.
external-wrench:
  description: "Constant wrench [3, -2, 0] N, [0, 0, 0.3] N m on the platform from 2 s"
  control_rate_hz: 100
  task: {kind: hover, duration_s: 10.0, initial_noise: [0, 0, 0, 0, 0, 0, 0, 0, 0]}
  disturbance: {load_force_n: [3.0, -2.0, 0.0], load_torque_n_m: [0.0, 0.0, 0.3],
                start_time_s: 2.0}

# Push on the plate under the platform with 5 N: the env is made with the plate
# (config surface.enabled), the reference lowers the tool's tip onto the plate's top in 3 s
# and holds it there; the impedance controller's desired wrench is a 5 N push down.
contact:
  description: "Push the tool on the plate with 5 N (desired contact wrench)"
  control_rate_hz: 100
  system_config: {surface: {enabled: true, height: 0.6}}
  task:
    kind: quintic
    duration_s: 10.0
    start_time_s: 0.5
    move_time_s: 3.0
    goal: [0.0, 0.0, 0.77, 0, 0, 0, 45, 45, 45]
    initial_noise: [0, 0, 0, 0, 0, 0, 0, 0, 0]
  controller_gains:
    impedance: &push {desired_wrench: {position: [0.0, 0.0, -5.0]}}
    decentralized-c: *push
    decentralized-nc: *push
