# RLlib PPO, one policy per ACTS quadrotor (independent policies quad_0, quad_1, quad_2),
# each on its own local observation; the team holds the load at hover (rigid-body quadrotors,
# velocity level, 100 Hz), learning from the shared team reward.
# `multilift train --backend rllib configs/train/acts_hover_rllib_independent.yaml`
# (add --ray ADDRESS for a cluster; raise num_env_runners there).
env_id: multilift/ACTS-v1
env_kwargs: {scenario: acts/hover, action_level: velocity, fidelity: rigid_body}
multi_agent: {system: ACTS, communication: null, reward_mix: 0.0}
policies: independent
algorithm: PPO
algorithm_kwargs:
  lr: 3.0e-4
  gamma: 0.99
  lambda_: 0.95
  train_batch_size_per_learner: 4000
  minibatch_size: 500
  num_epochs: 10
model: {fcnet_hiddens: [128, 128]}
num_env_runners: 1
num_envs_per_env_runner: 4
# Team env steps (each gives every agent one transition).
total_timesteps: 1000000
seed: 0
checkpoint_every: 100000
eval_every: 100000
eval_seeds: [1000, 1001, 1002, 1003, 1004]
policy_dir: training/policies/acts-hover-rllib-independent  # maintainers only: multilift train --into-policies
