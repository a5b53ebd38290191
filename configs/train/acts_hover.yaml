# PPO from scratch: hold the ACTS load at its hover pose (rigid-body quadrotors, velocity
# level, 100 Hz). `multilift train configs/train/acts_hover.yaml` reproduces
# training/policies/acts-hover-ppo (about 8 min on one core of the 2-core machine).
env_id: multilift/ACTS-v1
env_kwargs:
  scenario: acts/hover
  action_level: velocity
  fidelity: rigid_body
  # Narrow kernels (1 cm, 2.9 deg fine; 5 cm, 11 deg coarse), as acts_hover_sb3.yaml's.
  reward_weights: {alive: 0.2, position: 0.3, position_coarse: 0.1, angle: 0.2,
                   angle_coarse: 0.1, effort: 0.1}
  reward_widths: {position_m: 0.01, position_coarse_m: 0.05, angle_rad: 0.05,
                  angle_coarse_rad: 0.2}
  # Errors near 1 where the policy works (1.9 deg, 3.3 cm; defaults 57 deg, 10 cm): with
  # the default scales PPO left the team's shape where the start put it.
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
  # Exploration of 0.03 in normalised units (6 cm/s): wider noise lets the load drift.
  policy_kwargs: {log_std_init: -3.5, net_arch: [128, 128]}
total_timesteps: 2000000
n_envs: 16
seed: 0
checkpoint_every: 200000
eval_every: 200000
eval_seeds: [1000, 1001, 1002, 1003, 1004]
policy_dir: training/policies/acts-hover-ppo  # maintainers only: multilift train --into-policies
