# ACTS: aerial cable-towed system of Erskine, Chriette and Caro (2018).
# Three quadrotors, three cables to a point-mass load. Prototype values from the paper:
# quadrotor 1.05 kg with f_bar = 18 N. Cable length 1.0 m and the 0.65 kg load of the
# paper's dynamic tests are our choices (the wrench tests use 1.15-2.15 kg: payload_mass=...).
name: acts
n_quadrotors: 3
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
  max_tilt_deg: 60.0
  radius: 0.25
load:
  type: point_mass
  mass: 0.65
  radius: 0.05
cables:
  - {quadrotor: 0, length: 1.0}
  - {quadrotor: 1, length: 1.0}
  - {quadrotor: 2, length: 1.0}
home:
  kind: acts
  load_position: [0.0, 0.0, 1.0]
  # (phi_i, theta_i) per cable: azimuth and angle from the vertical (deg).
  cable_angles_deg: [[0.0, 40.0], [120.0, 40.0], [240.0, 40.0]]
physics:
  rate_hz: 600.0
  gravity: 9.81
