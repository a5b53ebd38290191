# Parameter-shared PPO on 512 analytic ACTS teams (1,536 agent rows): every quadrotor flies
# the same policy on its own local observation (its cable, its state, the load relative
# to it), the critic also sees the team's state; the task and the recipe are
# acts_hover_fast.yaml's (velocity level, 25 Hz, action scale 0.02, narrow kernels, 8-step
# rollouts). The teams train from seeds 0-511, so the table flies seeds 2000-2009.
# `multilift train --multi-agent configs/train/acts_hover_shared_fast.yaml` reproduces
# training/policies/acts-hover-shared-fast-ppo; its table: docs/guides/training.md.
env_id: multilift/ACTS-v1
env_kwargs:
  scenario: acts/hover
  action_level: velocity
  fidelity: analytic
  attitude_lag: true
  control_rate_hz: 25
  action_scale: 0.02
  reward_weights: {alive: 0.2, position: 0.3, position_coarse: 0.1, angle: 0.2,
                   angle_coarse: 0.1, effort: 0.1}
  reward_widths: {position_m: 0.01, position_coarse_m: 0.05, angle_rad: 0.05,
                  angle_coarse_rad: 0.2}
  # Errors near 1 where the policy works (1.9 deg, 3.3 cm; defaults 57 deg, 10 cm): with
  # the default scales PPO left the team's shape where the start put it.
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
  n_steps: 8
  batch_size: 1024
  n_epochs: 5
  learning_rate: 3.0e-4
  gamma: 0.99
  gae_lambda: 0.95
  policy_kwargs: {log_std_init: 0.0, net_arch: [64, 64]}
# Counted in agent rows: 3 rows per team step.
total_timesteps: 3000000
n_envs: 512
seed: 0
checkpoint_every: 4000000  # past the end: one checkpoint, at the end
eval_every: 750000
eval_seeds: [3000, 3001, 3002]
policy_dir: training/policies/acts-hover-shared-fast-ppo  # maintainers only: multilift train --into-policies
