# Cable-team scenarios (names cableteam/<key>). The team's coordinates depend on its size
# and load (3 + 2n on a point mass, 6 + 2n on a plate), so these tasks hold the home.
hover:
  description: Hold the home configuration (RL default task)
  control_rate_hz: 100
  task: {kind: hover, duration_s: 10.0}
hover-noise:
  description: Hold home, 50 Hz outer loop, mocap 150 Hz / 5 ms, noise +-1 mm, +-1 deg
  control_rate_hz: 50
  task: {kind: hover, duration_s: 10.0}
  measurement:
    rate_hz: 150
    latency_s: 0.005
    position_noise_m: 0.001
    angle_noise_deg: 1.0
    velocity_noise_m_s: 0.01
# Team sizes and the plate by the scenario's system_config (team-spec fields, under the
# env's own n_quadrotors / load / cable_angle_deg arguments).
hover-n2:
  description: Hold home, a team of two (underactuated across the cables' plane)
  control_rate_hz: 100
  task: {kind: hover, duration_s: 10.0}
  system_config: {n_quadrotors: 2}
hover-n6:
  description: Hold home, a team of six
  control_rate_hz: 100
  task: {kind: hover, duration_s: 10.0}
  system_config: {n_quadrotors: 6}
hover-n8:
  description: Hold home, a team of eight
  control_rate_hz: 100
  task: {kind: hover, duration_s: 10.0}
  system_config: {n_quadrotors: 8}
plate-hover:
  description: Hold home, four quadrotors on a plate (no baseline flies it; for policies)
  control_rate_hz: 100
  task: {kind: hover, duration_s: 10.0}
  system_config: {load: rigid_body}
# A lost quadrotor hangs a cable length below the load: at 2 m it stays clear of the floor,
# so its agent can end alone (multi-agent envs) while the team goes on.
fault-quad-lost:
  description: Hover at 2 m, a team of four; quadrotor 0 fails (no thrust) at t = 4 s
  control_rate_hz: 100
  task: {kind: hover, duration_s: 10.0}
  system_config: {load_position: [0.0, 0.0, 2.0]}
  faults:
    - {kind: motor, quadrotor: 0, start_time_s: 4.0, thrust_scale: 0.0}
# Recovery from a harsh start, a team of four on the point load: as acts/recovery (the
# distributions are documented there and in HarshStartConfig), 1 to 3 of the four
# quadrotors' cables slack; +-2 cm and +-2 deg of initial noise (the default) besides.
recovery:
  description: "Recovery, a team of four: load <= 0.5 m off, <= 1.5 m/s, tilts <= 30 deg, 1-3 cables slack"
  control_rate_hz: 100
  task:
    kind: hover
    duration_s: 10.0
    harsh_start:
      load_offset_max_m: 0.5
      speed_max_m_s: 1.5
      tilt_max_deg: 30.0
      slack_quadrotors: [1, 3]
      slack_shortening: [0.05, 0.3]
  system_config: {n_quadrotors: 4}
