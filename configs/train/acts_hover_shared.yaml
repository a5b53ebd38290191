# Parameter-shared PPO: every ACTS quadrotor flies the same policy on its own local
# observation (its cable, its state, the load relative to it) and the team holds the load
# at hover (rigid-body quadrotors, velocity level, 100 Hz), as configs/train/acts_hover.yaml
# does for one centralized policy. The critic also sees the team's global state (the actor
# does not). `multilift train --multi-agent configs/train/acts_hover_shared.yaml`
# reproduces training/policies/acts-hover-shared-ppo.
env_id: multilift/ACTS-v1
env_kwargs:
  scenario: acts/hover
  action_level: velocity
  fidelity: rigid_body
  # acts_hover.yaml's task: narrow kernels and the shape's errors scaled to order one.
  reward_weights: {alive: 0.2, position: 0.3, position_coarse: 0.1, angle: 0.2,
                   angle_coarse: 0.1, effort: 0.1}
  reward_widths: {position_m: 0.01, position_coarse_m: 0.05, angle_rad: 0.05,
                  angle_coarse_rad: 0.2}
  observation_scale: {cable_angle_error: 30.0, cable_angle_rate_error: 3.0,
                      load_position_error: 30.0}
multi_agent:
  system: ACTS
  communication: null
  reward_mix: 0.0
  agent_id: false
  centralized_critic: true
algorithm: PPO
algorithm_kwargs:
  n_steps: 256
  batch_size: 2048
  n_epochs: 10
  learning_rate: 3.0e-4
  gamma: 0.99
  gae_lambda: 0.95
  # Exploration of 0.03 in normalised units (6 cm/s), as the single-agent hover policy.
  policy_kwargs: {log_std_init: -3.5, net_arch: [128, 128]}
# Counted in agent rows: 3 rows per team step (16 teams x 3 agents = 48 rows).
total_timesteps: 3000000
n_envs: 16
seed: 0
checkpoint_every: 300000
eval_every: 300000
eval_seeds: [1000, 1001, 1002, 1003, 1004]
policy_dir: training/policies/acts-hover-shared-ppo  # maintainers only: multilift train --into-policies
