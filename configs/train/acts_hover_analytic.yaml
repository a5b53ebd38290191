# PPO from scratch on the analytic backend (fidelity=analytic: taut-cable model, point-mass
# quadrotors whose thrust axis lags as the onboard attitude loop's does), the task of
# acts_hover.yaml; evaluated on MuJoCo rigid_body for the transfer table
# (`python benchmarks/transfer.py`). Without attitude_lag the policy learns to lean on a
# thrust that turns at once and loses 37x its accuracy on rigid_body (measured). `multilift train
# configs/train/acts_hover_analytic.yaml` reproduces training/policies/acts-hover-analytic-ppo.
env_id: multilift/ACTS-v1
env_kwargs:
  scenario: acts/hover
  action_level: velocity
  fidelity: analytic
  attitude_lag: true
  # acts_hover.yaml's task: narrow kernels and the shape's errors scaled to order one.
  reward_weights: {alive: 0.2, position: 0.3, position_coarse: 0.1, angle: 0.2,
                   angle_coarse: 0.1, effort: 0.1}
  reward_widths: {position_m: 0.01, position_coarse_m: 0.05, angle_rad: 0.05,
                  angle_coarse_rad: 0.2}
  observation_scale: {cable_angle_error: 30.0, cable_angle_rate_error: 3.0,
                      load_position_error: 30.0}
algorithm: PPO
algorithm_kwargs:
  n_steps: 512
  batch_size: 2048
  n_epochs: 10
  learning_rate: 3.0e-4
  gamma: 0.99
  gae_lambda: 0.95
  # Exploration of 0.03 in normalised units (6 cm/s), as acts_hover.yaml.
  policy_kwargs: {log_std_init: -3.5, net_arch: [128, 128]}
total_timesteps: 2000000
n_envs: 16
seed: 0
checkpoint_every: 200000
eval_every: 200000
eval_seeds: [1000, 1001, 1002, 1003, 1004]
policy_dir: training/policies/acts-hover-analytic-ppo  # maintainers only: multilift train --into-policies
