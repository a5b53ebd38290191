# PPO from scratch with stable-baselines3's default hyperparameters (only n_envs and
# total_timesteps set): hold the Fly-Crane platform at its hover pose (rigid-body
# quadrotors, velocity level, 25 Hz: with SB3's gamma 0.99 the horizon is 4 s of flight,
# where a velocity command's effect on the load plays out). SB3's default exploration
# (sigma 1 in normalised units) is made safe by the action scale: a = +-1 commands
# +-0.06 m/s (0.02 of v_max). The shape (platform attitude and cable-pair angles) has a
# fine and a coarse kernel.
env_id: multilift/FlyCrane-v1
env_kwargs:
  scenario: flycrane/hover
  action_level: velocity
  fidelity: rigid_body
  control_rate_hz: 25
  action_scale: 0.02
  reward_weights: {alive: 0.2, position: 0.3, position_coarse: 0.1, angle: 0.2,
                   angle_coarse: 0.1, effort: 0.1}
algorithm: PPO
total_timesteps: 200000
n_envs: 16
seed: 0
checkpoint_every: 200000
eval_every: 100000
eval_seeds: [1000, 1001, 1002, 1003, 1004]
out_dir: training/policies/flycrane-hover-ppo
