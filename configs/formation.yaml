# Bearing formation of quadrotors (paper: Fantoni, dynamic control of bearing-rigid
# formations; the MPC of Erskine, Balderas-Hill, Fantoni, Chriette, ICRA 2021). The paper
# gives no vehicle figures: the quadrotor is the ACTS prototype of acts.yaml, commanded
# at the velocity level (4 numbers each: v* in m/s and a yaw rate) at 20 Hz.
name: formation
n_agents: 4
control_rate_hz: 20.0
max_yaw_rate_deg_s: 90.0
# Two hull radii (0.5 m) plus 0.1 m.
safety_distance_m: 0.6
quadrotor:
  mass: 1.05
  inertia: [0.010, 0.010, 0.018]
  arm_length: 0.2
  max_thrust: 18.0
  min_thrust: 0.0
  drag_coefficient: 0.0135
  motor_time_constant: 0.0
  attitude_frequency: 20.0
  attitude_damping: 0.9
  max_tilt_deg: 45.0
  radius: 0.25
  # u = k_R (v* - v) onboard (the velocity level), and |v*| <= 1 m/s per axis.
  velocity_gain: 4.0
  max_velocity: 1.0
physics:
  rate_hz: 600.0
  gravity: 9.81
# Unset, the cyclic graph's out-degree is min(3, n - 1), the desired formation's cube side
# 3 m x sqrt(n / 4) and the random start's cube that side (3 m for 4 agents).
graph: {kind: cyclic}
desired: {seed: 0, min_separation_m: 1.2, center: [0.0, 0.0, 2.5]}
sensing: {bearing_noise_deg: 0.5, range_noise_m: 0.02, fov_half_angle_deg: null}
obstacles: []
task:
  duration_s: 30.0
  start: random
  start_yaw_spread_deg: 60.0
  start_min_separation_m: 1.0
  converged_bearing_error: 0.05
  max_distance_m: 20.0
