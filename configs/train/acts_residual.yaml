# Residual PPO over ACTS backstepping under model error (acts/model-error: the paper's
# 30 Hz noisy study with the nominal load 20 % light, quadrotors 5 % light, cables 5 %
# long). The policy sees the low-passed load error and acts every 3 control periods.
# `multilift train configs/train/acts_residual.yaml` reproduces
# training/policies/acts-residual-ppo.
env_id: multilift/ACTS-v1
env_kwargs:
  scenario: acts/model-error
  action_level: thrust_vector
  fidelity: rigid_body
  integral_time_constant_s: 2.0
  reward_weights: {alive: 0.2, position: 0.4, position_coarse: 0.2, angle: 0.1, effort: 0.1}
  reward_widths: {position_m: 0.02, position_coarse_m: 0.1}
residual: {controller: backstepping, scale: 0.3, policy_repeat: 3}
algorithm: PPO
algorithm_kwargs:
  n_steps: 256
  batch_size: 1024
  n_epochs: 10
  learning_rate: 3.0e-4
  gamma: 0.98
  gae_lambda: 0.95
  policy_kwargs: {log_std_init: -2.7, net_arch: [128, 128]}
total_timesteps: 600000
n_envs: 16
seed: 0
checkpoint_every: 100000
eval_every: 100000
eval_seeds: [1000, 1001, 1002]
policy_dir: training/policies/acts-residual-ppo  # maintainers only: multilift train --into-policies
