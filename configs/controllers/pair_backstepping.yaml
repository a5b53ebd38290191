# The team of two's outer loop across its cables' plane (controllers/pair_backstepping.py):
# the load's position s along the plane's normal is a chain s'''' = g sec^2(gamma) gammaddot
# (+ a gammadot^2 term) driven by the plane's tilt gamma; its four poles are put at
# -lateral_pole. The other coordinates keep the ACTS backstepping's gains
# (acts_backstepping.yaml: w_n = 4 rad/s, zeta = 1).
#
# The tilt's own loop is then gammaddot = -6 lambda^2 gamma - 4 lambda gammadot - ...:
# w_n = 2.45 lambda, zeta = 0.82 (8.6 rad/s at 3.5), against the onboard attitude loop's
# 20 rad/s. Measured (rigid_body, cableteam/hover, n_quadrotors = 2, seeds 100-109): load
# RMS error 6.3 mm mean, 9.6 mm worst at 3.0 rad/s; 5.1 / 8.2 mm at 3.5 (hover-noise:
# 6.3 / 9.3 mm); at 4.0 a 0.2-0.75 mm oscillation stays in the last second (seeds 0, 100,
# 101) and at 4.5 every one of them diverged and fell. The error is mostly the start's: the
# +-2 deg cable angles of the start tilt the plane and push the load across it.
lateral_pole: 3.5   # rad/s
