# RLlib PPO, one policy shared by the three ACTS quadrotors (parameter sharing), each on
# its own local observation; the team holds the load at hover (rigid-body quadrotors,
# velocity level, 100 Hz), as configs/train/acts_hover_shared.yaml does with
# stable-baselines3. `multilift train --backend rllib configs/train/acts_hover_rllib_shared.yaml`
# (add --ray ADDRESS for a cluster; raise num_env_runners there).
env_id: multilift/ACTS-v1
env_kwargs: {scenario: acts/hover, action_level: velocity, fidelity: rigid_body}
multi_agent: {system: ACTS, communication: null, reward_mix: 0.0}
policies: shared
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
policy_dir: training/policies/acts-hover-rllib-shared  # maintainers only: multilift train --into-policies
