# Residual PPO over the robust kinematic controller of the Fly-Crane, trained under random
# low-level disturbances (flycrane/random-disturbance). The policy sees the low-passed
# position error (integral_time_constant_s) and acts every 10 control periods; the
# baseline acts every period. `multilift train configs/train/flycrane_residual.yaml`
# reproduces training/policies/flycrane-residual-ppo.
env_id: multilift/FlyCrane-v1
env_kwargs:
  scenario: flycrane/random-disturbance
  action_level: velocity
  fidelity: rigid_body
  integral_time_constant_s: 2.0
  # A 1 cm kernel (the undisturbed error is ~1 mm, so a 5 cm kernel cannot tell 1 from
  # 4 mm) beside a 0.3 m one (the disturbed error starts at ~0.3 m).
  reward_weights: {alive: 0.2, position: 0.3, position_coarse: 0.3, angle: 0.1, effort: 0.1}
  reward_widths: {position_m: 0.01, position_coarse_m: 0.3}
residual: {controller: robust-kinematic, scale: 0.2, policy_repeat: 10}
algorithm: PPO
algorithm_kwargs:
  n_steps: 256
  batch_size: 1024
  n_epochs: 10
  learning_rate: 3.0e-4
  gamma: 0.99
  gae_lambda: 0.95
  # 0.15 x scale 0.2 = 0.03 of the velocity range: exploration that does not drift the load.
  policy_kwargs: {log_std_init: -1.9, net_arch: [128, 128]}
total_timesteps: 500000
n_envs: 16
seed: 0
checkpoint_every: 50000
eval_every: 50000
eval_seeds: [1000, 1001, 1002, 1003]
policy_dir: training/policies/flycrane-residual-ppo  # maintainers only: multilift train --into-policies
