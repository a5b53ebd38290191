# Gains of the ACTS backstepping outer loop (paper, "Backstepping Controller"):
#   f^d = D (Xdd_d + k_D e_dot + k_P e) + G,   e = X_d - X,   X = [x_p (m), C (rad)].
# On the nominal model each coordinate's error then obeys e'' + k_D e' + k_P e = 0:
# natural frequency w_n = sqrt(k_P), damping ratio zeta = k_D / (2 sqrt(k_P)).
#
# Both blocks: w_n = 4 rad/s, zeta = 1 (critically damped, no overshoot on the model).
# - The thrust direction follows f^d through the onboard attitude loop
#   (quadrotor.attitude_frequency in configs/acts.yaml, 20 rad/s, zeta 0.9), so the outer
#   loop stays 5x slower: its crossover (~8 rad/s) then keeps ~25 deg of phase margin
#   after the attitude lag and the paper's slowest outer loop (30 Hz, 5 ms mocap latency).
# - Measured on the rigid-body MuJoCo scene (0.3 m / 0.2 m / 0.1 rad steps, 30 Hz, 5 ms):
#   8% overshoot on theta_1, none on position. w_n = 5 rad/s on the angles gave 21%,
#   w_n = 6 rad/s 38-92% (margin gone); w_n = 3 rad/s raised the error of a
#   trigonometric load trajectory 1.6-1.8x (to 4 mm RMS).
# - A 0.1 m position error asks 1.6 m/s^2 of the team, a 5 deg angle error 1.4 rad/s^2
#   (1.4 m/s^2 at l = 1 m): within the ~5 N per-quadrotor thrust margin at hover
#   (12.6 N of 18 N at theta = 40 deg).
#
# Each gain is a scalar per block or a list (3 for position, 6 for
# [phi_1, theta_1, phi_2, theta_2, phi_3, theta_3]); overrides may also give all 9.
k_p:            # 1/s^2
  position: 16.0
  angles: 16.0
k_d:            # 1/s
  position: 8.0
  angles: 8.0
