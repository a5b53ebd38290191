# Fly-Crane of Sanalitra et al. (flycrane-robust-control paper): three quadrotors, six
# cables in pairs, a rigid platform. Prototype values from the paper: quadrotor 1.03 kg,
# platform 0.338 kg, cables 1.2 m, velocity loop k_R = 15 1/s.
#
# Platform (our choice, the paper gives no dimensions): a flat equilateral triangle of
# three carbon bars, side a = 0.8 m, centred on the load frame, in the plane z_L = 0.
# Quadrotor k holds the two anchors on side k of the triangle, whose outward normal has
# azimuth 120 k deg; the anchors sit 0.05 m in from the side's vertices, so each pair is
# d = 0.7 m apart, at midpoint r (cos 120k, sin 120k) with r = a / (2 sqrt 3) = 0.23094 m.
# Within a pair, B_{2k} -> B_{2k+1} runs clockwise seen from +z_L, so that the angle
# alpha_k of the cable plane is measured from the outer half of the load plane
# (alpha = 90 deg: quadrotor straight above its side). The six cables are the edges of a
# twisted octahedron (quadrotor triangle over the platform's sides), which is
# force-closed away from the singular configurations.
#
# Load inertia: three thin bars of m/3 and length a at distance r from the centre,
# I_z = m (a^2 / 12 + r^2) = 0.03605 kg m^2, I_x = I_y = I_z / 2 (planar, 3-fold symmetric).
#
# Home: load 1.0 m up, level, alpha = 60 deg on every pair; each quadrotor is then
# 0.994 m above the platform and 1.39 m from the others, the six tensions are equal
# (0.67 N), a quadrotor needs about 11.2 N of its 22 N (about twice its loaded hover
# thrust), and sigma_min(J) = 0.53 (the best alpha of a level platform) is far from the
# singular alpha = 0 or 180 deg (all six cables in the load plane).
name: flycrane
n_quadrotors: 3
quadrotor:
  mass: 1.03
  inertia: [0.0095, 0.0095, 0.017]
  arm_length: 0.2
  max_thrust: 22.0
  min_thrust: 0.0
  drag_coefficient: 0.0135
  motor_time_constant: 0.0
  attitude_frequency: 30.0
  attitude_damping: 0.9
  max_tilt_deg: 60.0
  radius: 0.25
  velocity_gain: 15.0
  max_velocity: 3.0
load:
  type: rigid_body
  mass: 0.338
  inertia: [0.018027, 0.018027, 0.036053]
  radius: 0.42
  thickness: 0.01
cables:
  # anchor = midpoint of side k +/- (d/2) * CCW tangent of side k (load frame, m).
  - {quadrotor: 0, length: 1.2, anchor: [0.230940, 0.350000, 0.0]}
  - {quadrotor: 0, length: 1.2, anchor: [0.230940, -0.350000, 0.0]}
  - {quadrotor: 1, length: 1.2, anchor: [-0.418579, 0.025000, 0.0]}
  - {quadrotor: 1, length: 1.2, anchor: [0.187639, 0.375000, 0.0]}
  - {quadrotor: 2, length: 1.2, anchor: [0.187639, -0.375000, 0.0]}
  - {quadrotor: 2, length: 1.2, anchor: [-0.418579, -0.025000, 0.0]}
home:
  kind: flycrane
  load_position: [0.0, 0.0, 1.0]
  # ZYX Euler angles [phi, theta, psi]: R_L = Rz(psi) Ry(theta) Rx(phi).
  load_euler_deg: [0.0, 0.0, 0.0]
  alpha_deg: [60.0, 60.0, 60.0]
physics:
  rate_hz: 600.0
  gravity: 9.81
