# multilift/CableTeam-v1: a symmetric team of n quadrotors, one cable each, on a point-mass
# load or a plate (configs/cableteam_schema.py generates the system config from this).
# The env's keyword arguments n_quadrotors, load and cable_angle_deg override these.
# Quadrotor, cable length and load mass are the ACTS prototype's (configs/acts.yaml).
# 45 deg (not the ACTS home's 40) keeps a team of 8 on 1 m cables 0.54 m apart, more than
# two hull radii (0.5 m).
n_quadrotors: 4
load: point_mass
cable_angle_deg: 45.0
cable_length: 1.0
load_mass: 0.65
load_radius: 0.05
# rigid_body: a disc plate of this radius with the anchors on its top face, at its rim.
plate_radius: 0.3
plate_thickness: 0.01
load_position: [0.0, 0.0, 1.0]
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
physics:
  rate_hz: 600.0
  gravity: 9.81
