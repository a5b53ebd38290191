# PPO from scratch in about a minute: hold the ACTS load at its hover pose, trained on
# the analytic backend (taut or slack cables solved per physics step, rigid-body
# quadrotors under rigid_body's own attitude loop, mixer and rotor limits) with 1,024
# copies, 8-step rollouts and 1,024-sample minibatches; evaluated on MuJoCo rigid_body.
# The task is acts_hover_sb3.yaml's (velocity level, 25 Hz, action scale 0.02, narrow
# kernels). `multilift train configs/train/acts_hover_fast.yaml` reproduces
# training/policies/acts-hover-fast-ppo; its table: docs/guides/training.md.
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
  # Errors near 1 where the policy works: 1.9 deg and 3.3 cm (defaults 57 deg and 10 cm).
  # With the default scales the 64-64 MLP never saw the cable angles' few degrees and left
  # the team's shape where the start put it (3.3 deg against backstepping's 0.5).
  observation_scale: {cable_angle_error: 30.0, cable_angle_rate_error: 3.0,
                      load_position_error: 30.0}
algorithm: PPO
algorithm_kwargs:
  n_steps: 8
  batch_size: 1024
  n_epochs: 5
  learning_rate: 3.0e-4
  gamma: 0.99
  gae_lambda: 0.95
  policy_kwargs: {log_std_init: 0.0, net_arch: [64, 64]}
total_timesteps: 750000
n_envs: 1024
seed: 0
checkpoint_every: 1000000  # past the end: one checkpoint, at the end
eval_every: 250000
# Copy i trains from seed i (0-1023): the evaluation and the committed table use seeds
# above them (3000-3002 here; the table 2000-2009).
eval_seeds: [3000, 3001, 3002]
policy_dir: training/policies/acts-hover-fast-ppo  # maintainers only: multilift train --into-policies
