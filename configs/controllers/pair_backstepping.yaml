# The team of two's outer loop across its cables' plane (controllers/pair_backstepping.py):
# the load's position s along the plane's normal is a chain s'''' = g sec^2(gamma) gammaddot
# (+ a gammadot^2 term) driven by the plane's tilt gamma; its four poles are put at
# -lateral_pole. The other coordinates keep the ACTS backstepping's gains
# (acts_backstepping.yaml: w_n = 4 rad/s, zeta = 1), which these ride on.
lateral_pole: 3.0   # rad/s
