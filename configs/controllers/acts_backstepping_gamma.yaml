# Reference shaper of backstepping-gamma (controllers/acts_backstepping_gamma.py): the
# cable angles it may choose and how fast it may move them. The backstepping gains are
# those of acts_backstepping.yaml, so both controllers fly the load alike.
#
# Bounds of the shape (each cable's angle from the vertical, the quadrotors' spacing):
# - theta_min_deg 10: phi_i and the ACTS Jacobian are singular at the vertical (1/sin).
# - theta_max_deg 80: the quadrotor stays above the load's horizontal plane.
# - min_distance_m 1.0: the paper's collision bound theta_min = 35 deg on 1 m cables
#   (sqrt(3) l sin(35 deg) = 0.99 m between quadrotors of the symmetric shape).
# - max_tilt_deg 60: tilt of the cone axis from the vertical.
theta_min_deg: 10.0
theta_max_deg: 80.0
min_distance_m: 1.0
max_tilt_deg: 60.0
# The shaping filter's share of each cable's turn rate (rad/s) and angular acceleration
# (rad/s^2; times l = 1 m, the quadrotor's acceleration relative to the load, m/s^2). The
# thrust these cost is counted by the dynamic margin, which limits the filter too; the
# tilt's own motion follows the reference's acceleration.
max_rate_rad_s: 4.0
max_acceleration_rad_s2: 3.0
# The shaper keeps the reference's own shape while its dynamic gamma (N) stays above this
# reserve, and moves towards the target cone as it falls, all the way at gamma = 0: a shape
# change costs tracking, a margin beyond the reserve buys nothing.
gamma_reserve_n: 2.0
# The share's goal holds its peak and falls back at most from 1 to 0 in this time (s), so
# the shape does not swing with each half-cycle of a periodic reference.
release_s: 3.0
# The shaped angles follow the goal through a critically damped second-order filter
# (natural frequency, rad/s); backstepping receives its rates and accelerations.
bandwidth_rad_s: 6.0
# Thrust (N) below each quadrotor's 18 N that backstepping's feedback may not take (its
# feedback is scaled down, one factor for the team). A quadrotor asked its full thrust has
# every rotor at its limit and cannot turn: on the rigid-body scene that, not gamma, ended
# the dynamic-limit runs at 4-6 m/s^2.
thrust_reserve_n: 2.0
# Thrust (N) the feedback may always add to the reference's own, up to the 18 N, whatever
# the reserve, so a load whose reference alone needs more than the cap is still held and
# corrected (without it the wrench-limit ramp lost the 1.65 kg load at its 25 deg start).
feedback_headroom_n: 1.0
