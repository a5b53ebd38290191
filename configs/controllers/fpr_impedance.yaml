# Gains of the FPR impedance controller with the momentum-based wrench observer
# (paper, FPR part, eqs. 10-17). Coordinates nu = [v (m/s, world), omega (rad/s, platform
# frame), theta_dot (rad/s, legs)]; each gain is a scalar per block or a list of 3.
#
# Desired impedance (eq. 13): M^d (nu_dot^d - nu_dot) + B^d (nu^d - nu) + K^d eps_q = eps_tau.
# M^d is near the robot's own inertia at home (3.6 kg in total; about 0.5 kg m^2 of
# platform, legs and quadrotors about the platform's x and y; 1.05 kg x 0.6 m^2 per leg),
# so the closed loop keeps the robot's own time scale; K^d = M^d w^2 and B^d = 2 zeta w M^d
# with w = 4 rad/s, zeta = 1 (critically damped), 5x slower than the quadrotors' 20 rad/s
# attitude loop that turns each f_i into an orientation. The apparent translational
# stiffness is then K^d = 57.6 N/m: a 5 N push moves the platform 8.7 cm.
desired_mass:       # kg, kg m^2, kg m^2
  position: 3.6
  orientation: 0.5
  legs: 0.4
stiffness:          # N/m, N m/rad, N m/rad
  position: 57.6
  orientation: 8.0
  legs: 6.4
damping:            # N s/m, N m s/rad, N m s/rad
  position: 28.8
  orientation: 4.0
  legs: 3.2
# K_O of eq. (12), 1/s: the estimate follows a constant wrench as 1 - exp(-K_O t).
observer_gain:
  position: 10.0
  orientation: 10.0
  legs: 10.0
# tau_e^d of eq. (14): the wrench the robot should exert on its environment (N, N m,
# N m; world force, platform-frame torque, leg torques). fpr/contact sets a push.
desired_wrench:
  position: [0.0, 0.0, 0.0]
  orientation: [0.0, 0.0, 0.0]
  legs: [0.0, 0.0, 0.0]
