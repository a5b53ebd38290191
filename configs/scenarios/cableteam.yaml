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
