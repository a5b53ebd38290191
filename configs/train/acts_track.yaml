# PPO from scratch: track the paper's trigonometric load and cable-angle trajectory at
# 50 Hz (acts/trig-50hz), the reference (errors, their rates, the reference acceleration)
# in the observation; rigid-body quadrotors at the velocity level.
# `multilift train configs/train/acts_track.yaml` reproduces training/policies/acts-track-ppo.
env_id: multilift/ACTS-v1
env_kwargs:
  scenario: acts/trig-50hz
  action_level: velocity
  fidelity: rigid_body
  # A coarse position kernel (0.3 m) beside the fine one (5 cm): the policy wanders far
  # from a moving reference early on, where a 5 cm kernel alone gives no gradient.
  reward_weights: {alive: 0.2, position: 0.3, position_coarse: 0.2, angle: 0.1,
                   angle_coarse: 0.1, effort: 0.1}
  # The cable angles' errors scaled to order one (10/rad: 5.7 deg at 1; the hover configs'
  # 30/rad learned slower here, where the errors start tens of degrees large), and the
  # coarse angle kernel (0.5 rad) beside the fine one: without both the angles drifted 32
  # deg from their reference while the load was tracked.
  observation_scale: {cable_angle_error: 10.0, cable_angle_rate_error: 3.0}
algorithm: PPO
algorithm_kwargs:
  n_steps: 512
  batch_size: 2048
  n_epochs: 10
  learning_rate: 3.0e-4
  gamma: 0.98
  gae_lambda: 0.95
  policy_kwargs: {log_std_init: -3.5, net_arch: [128, 128]}
total_timesteps: 3000000
n_envs: 16
seed: 0
checkpoint_every: 250000
eval_every: 250000
eval_seeds: [1000, 1001, 1002]
policy_dir: training/policies/acts-track-ppo  # maintainers only: multilift train --into-policies
