# Gains of the bearing-formation baselines (the only place their defaults live).
#
# bearing-gradient (Schiano et al. 2016): v_i = k_v sum (+-) R P(beta) beta* / d,
# w_i = k_w sum e3 . (beta* x beta), saturated at quadrotor.max_velocity per agent.
bearing-gradient:
  gain_velocity: 1.0    # 1/s
  gain_yaw: 1.0         # rad/s per unit bearing error
  use_ranges: true      # the gradient (1/d_ij weights); false: bearing-only law
# bearing-mpc (paper: O = O_beta + O_M + O_u, eqs. 5-8), OSQP on the QP of the bearing
# kinematics linearised at each step, horizon N_p steps of the control period.
bearing-mpc:
  horizon: 10
  q_bearing: 75.0       # Q_beta
  q_manoeuvre: 25.0     # Q_M
  q_input: 5.0          # Q_u
  terminal_weight: 3750.0   # Q_beta at k = N_p ("high terminal gain"): 50 Q_beta
  centralized: false    # true: one QP over every agent's inputs
  qp_form: sparse       # the centralized QP: sparse (states as variables) or condensed
  qp_pattern: fixed     # the condensed QPs: fixed (OSQP set up once, updated) or dynamic
  slack_weight: 10000.0    # penalty of the soft field-of-view and collision constraints
  collision_margin_m: 0.15  # plan agents this much farther apart than safety_distance_m
  fov_margin_deg: 5.0   # plan inside a cone this much narrower than the camera's
  # Collision constraints with agents closer than this: the safety distance plus what two
  # plans can close in a horizon (2 x 1 m/s x sqrt(3) x 0.5 s = 1.7 m), rounded up.
  neighbour_radius_m: 2.5
