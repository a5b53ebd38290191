title: "Transfer: a policy trained on the analytic backend, flown on MuJoCo"
about: >-
  `acts-hover-analytic-ppo` (`configs/train/acts_hover_analytic.yaml`: PPO on
  `fidelity="analytic"` with `attitude_lag=True`, the task and hyperparameters of
  `acts_hover.yaml`) flown unchanged on held-out seeds on the analytic backend and on
  MuJoCo `rigid_body` (rotors and the onboard attitude loop), beside backstepping.
  (`ideal_thrust` cannot host the policy: its observation has no thrust axes.)
