# The team of two's outer loop across its cables' plane (controllers/pair_backstepping.py):
# the load's position s along the plane's normal is a chain s'''' = g sec^2(gamma) gammaddot
# (+ a gammadot^2 term) driven by the plane's tilt gamma; its four poles are put at
# -lateral_pole. The other coordinates keep the ACTS backstepping's gains
# (acts_backstepping.yaml: w_n = 4 rad/s, zeta = 1).
#
# The tilt's own loop is then gammaddot = -6 lambda^2 gamma - 4 lambda gammadot - ...:
# w_n = 2.45 lambda, zeta = 0.82 (8 rad/s at 3.25), against the onboard attitude loop's
# 20 rad/s. Measured (rigid_body, n_quadrotors = 2, seeds 100-109; load RMS error mean /
# worst seed, and the periods with a thrust saturated):
#   lambda   cableteam/hover          cableteam/hover-noise (50 Hz, mocap noise)
#   3.0      6.3 / 9.6 mm             6.2 / 9.5 mm, 0.5 %
#   3.25     5.6 / 8.8 mm, 0.3 %      5.6 / 8.7 mm, 1.9 %
#   3.5      5.1 / 8.2 mm, 0.5 %      6.3 / 9.3 mm, 72-87 % (seeds 100, 101): the noise
#                                     of the measured tilt saturates the rotors
# At 4.0 a 0.2-0.75 mm oscillation stays in the last second (seeds 0, 100, 101) and at 4.5
# each of them diverged and fell. The error is mostly the start's: its +-2 deg cable angles
# tilt the plane and push the load across it.
lateral_pole: 3.25   # rad/s
