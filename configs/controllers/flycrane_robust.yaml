# Gain of the Fly-Crane robust kinematic controller (paper, eq. (5)):
#   v_R* = J_hat(q) (k_q e_q + q_dot_d),   e_q = q_d - q,   K_q = k_q I_9,
# with the onboard velocity loop u = k_R (v_R* - v_R), k_R = quadrotor.velocity_gain.
#
# k_q = 0.38 1/s is the paper's H-infinity gain for its bounds delta^2 = 0.055,
# iota^2 = 0.078, rho^2 = 0.01 and k_R = 15 1/s; multilift.controllers.hinf_tuning
# reproduces it (tune_hinf_gain(0.055, 0.078, 0.01, 15.0).k_q = 0.379; `multilift tune`).
# It is also certified for the shipped Fly-Crane: along a 40 s quintic from home to the
# paper's final configuration with all cables +-10%, the bounds (21) are delta^2 = 0.052,
# iota^2 = 0.070, rho^2 = 0.014, for which certify_gain(0.38, ...) gives gamma = 8.4
# (the optimum there is k_q = 0.29, gamma = 7.6).
k_q: 0.38       # 1/s
