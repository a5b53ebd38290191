# ACTS scenarios (names acts/<key>). Task coordinates: X = [x_p (m, 3), phi_1, theta_1,
# phi_2, theta_2, phi_3, theta_3 (deg)]; "center" defaults to the system's home.
hover:
  description: Hold the home configuration (RL default task)
  control_rate_hz: 100
  task: {kind: hover, duration_s: 10.0}

# The paper's simulation study: trigonometric load and cable-angle trajectories at
# outer-loop rates 200, 50 and 30 Hz, without and with noise (+-1 mm, +-1 deg).
trig-200hz: &trig
  description: Trigonometric tracking, outer loop 200 Hz, no noise
  control_rate_hz: 200
  task: &trigtask
    kind: trigonometric
    duration_s: 20.0
    amplitude: [0.3, 0.3, 0.1, 0.0, 5.0, 0.0, 5.0, 0.0, 5.0]
    frequency_hz: [0.1, 0.2, 0.2, 0.0, 0.1, 0.0, 0.15, 0.0, 0.2]
    # Cosine phases: every coordinate starts at rest (only the acceleration steps).
    phase_deg: [90.0, 90.0, 90.0, 90.0, 90.0, 90.0, 90.0, 90.0, 90.0]
    initial_noise: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
trig-50hz:
  <<: *trig
  description: Trigonometric tracking, outer loop 50 Hz, no noise
  control_rate_hz: 50
trig-50hz-noise: &trignoise
  <<: *trig
  description: Trigonometric tracking, 50 Hz, mocap 150 Hz / 5 ms, noise +-1 mm, +-1 deg
  control_rate_hz: 50
  measurement:
    rate_hz: 150
    latency_s: 0.005
    position_noise_m: 0.001
    angle_noise_deg: 1.0
    velocity_noise_m_s: 0.01
trig-30hz-noise:
  <<: *trignoise
  description: Trigonometric tracking, 30 Hz, mocap 150 Hz / 5 ms, noise +-1 mm, +-1 deg
  control_rate_hz: 30

quintic:
  description: Rest-to-rest quintic move of the load by (0.5, -0.3, 0.3) m in 4 s
  control_rate_hz: 100
  task:
    kind: quintic
    duration_s: 8.0
    goal: [0.5, -0.3, 1.3, 0.0, 40.0, 120.0, 40.0, 240.0, 40.0]
    move_time_s: 4.0
    start_time_s: 1.0

mass-error:
  <<: *trignoise
  description: Trigonometric, 50 Hz with noise, and the nominal load mass 1% low (paper's bias)
  model_error: {payload_mass_scale: 0.99}

# The paper's dynamic-trajectory test: 0.65 kg load, the desired acceleration raised step
# by step until the team fails. The runner scales this base trajectory (see
# multilift.evaluation.experiments.dynamic_limit).
dynamic-limit:
  description: Lateral sinusoid of the load with growing acceleration until failure
  control_rate_hz: 100
  payload_mass: 0.65
  measurement:
    rate_hz: 150
    latency_s: 0.005
  task:
    kind: trigonometric
    duration_s: 12.0
    amplitude: [0.5, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
    frequency_hz: [0.2, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
    initial_noise: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]

# Training and evaluation scenario of the ACTS residual policy
# (configs/train/acts_residual.yaml): the paper's 30 Hz noisy study with a nominal model
# that is wrong: load 20 % light, quadrotors 5 % light, cables 5 % long.
model-error:
  <<: *trignoise
  description: Trigonometric, 30 Hz with noise; nominal load -20 %, quadrotors -5 %, cables +5 %
  control_rate_hz: 30
  model_error: {payload_mass_scale: 0.8, quad_mass_scale: 0.95, cable_length_scale: 1.05}

# Decentralized baselines under degraded sensing and links (these options reach only
# the decentralized controllers; the centralized row is the reference).
agent-noise:
  <<: *trig
  description: Trigonometric, 50 Hz; each quadrotor's own sensors +-5 mm, +-0.05 m/s (decentralized)
  control_rate_hz: 50
  controller_gains:
    backstepping-decentralized: {agent_noise: {position_m: 0.005, velocity_m_s: 0.05}}
    backstepping-nc: {agent_noise: {position_m: 0.005, velocity_m_s: 0.05}}
comm-loss:
  <<: *trig
  description: Trigonometric, 50 Hz; links delayed 100 ms, half of the messages lost (decentralized)
  control_rate_hz: 50
  controller_gains:
    backstepping-decentralized: {communication: {delay_steps: 5, drop_rate: 0.5}}

# Agent faults mid-flight (scenario.faults; multilift.envs.models.faults). Errors after the
# fault: metric rms_position_error_after_fault_m.
fault-motor:
  description: Hover; quadrotor 0's rotors weaken to 70 % of their thrust at t = 4 s
  control_rate_hz: 100
  task: {kind: hover, duration_s: 10.0}
  faults:
    - {kind: motor, quadrotor: 0, start_time_s: 4.0, thrust_scale: 0.7}
fault-quad-lost:
  description: Hover; quadrotor 0 fails (no thrust) at t = 4 s
  control_rate_hz: 100
  task: {kind: hover, duration_s: 10.0}
  faults:
    - {kind: motor, quadrotor: 0, start_time_s: 4.0, thrust_scale: 0.0}
fault-comm:
  <<: *trig
  description: Trigonometric, 50 Hz; every link lost from t = 4 s to 8 s (decentralized)
  control_rate_hz: 50
  faults:
    - {kind: comm, quadrotor: null, start_time_s: 4.0, end_time_s: 8.0}
fault-sensor:
  description: Hover; quadrotor 1's own position sensor biased 3 cm in x from t = 4 s (decentralized)
  control_rate_hz: 100
  task: {kind: hover, duration_s: 10.0}
  faults:
    - {kind: sensor, quadrotor: 1, start_time_s: 4.0, position_bias_m: [0.03, 0.0, 0.0]}

# Recovery from a harsh start (task.harsh_start, drawn per episode from the env's seeded
# generator; multilift.envs.core.scenario.HarshStartConfig): the team shifted so that the
# load starts up to 0.5 m from its target (uniform direction, distance uniform in
# [0, 0.5] m), 1 or 2 quadrotors (uniform) moved toward the load by 5-30 % of their
# distance to it (their cables slack), each quadrotor tilted from its trim by up to 30 deg
# (uniform angle about a uniform axis), the load and every quadrotor moving at up to
# 1.5 m/s (uniform direction and speed; a taut cable neither stretching nor shortening),
# on top of +-5 deg on each cable angle. Success (evaluation.recovery): the load within
# 5 cm of its target over the last 2 s, no crash; the recovery rate is over seeds.
recovery:
  description: "Recovery: load <= 0.5 m off, <= 1.5 m/s, tilts <= 30 deg, 1-2 cables slack; hold home"
  control_rate_hz: 100
  task:
    kind: hover
    duration_s: 10.0
    initial_noise: [0.0, 0.0, 0.0, 5.0, 5.0, 5.0, 5.0, 5.0, 5.0]
    harsh_start:
      load_offset_max_m: 0.5
      speed_max_m_s: 1.5
      tilt_max_deg: 30.0
      slack_quadrotors: [1, 2]
      slack_shortening: [0.05, 0.3]
