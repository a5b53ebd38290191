# PPO from scratch with stable-baselines3's default hyperparameters (only n_envs and
# total_timesteps set): hold the Flying Parallel Robot's platform at its hover pose
# (rigid-body quadrotors, velocity level, 25 Hz; the env's default level is
# thrust_vector, the impedance controller's). SB3's default exploration (sigma 1 in
# normalised units) is made safe by the action scale: a = +-1 commands +-0.04 m/s (0.02
# of v_max). The shape (platform attitude and leg angles) has a fine and a coarse kernel.
env_id: multilift/FPR-v1
env_kwargs:
  scenario: fpr/hover
  action_level: velocity
  fidelity: rigid_body
  control_rate_hz: 25
  action_scale: 0.02
  reward_weights: {alive: 0.2, position: 0.3, position_coarse: 0.1, angle: 0.2,
                   angle_coarse: 0.1, effort: 0.1}
  # Narrow kernels (1 cm, 2.9 deg fine; 5 cm, 11 deg coarse): at 5 cm and 0.1 rad the
  # reward was flat at the errors PPO reached (9 mm: 0.97 of its top), so it stalled there.
  reward_widths: {position_m: 0.01, position_coarse_m: 0.05, angle_rad: 0.05,
                  angle_coarse_rad: 0.2}
  # Errors near 1 where the policy works (1.9 deg, 3.3 cm; defaults 57 deg, 10 cm): with
  # the default scales PPO left the platform's attitude where the start put it.
  observation_scale: {platform_attitude_error: 30.0, leg_angle_error: 30.0,
                      platform_attitude_rate_error: 3.0, leg_angle_rate_error: 3.0,
                      platform_position_error: 30.0}
algorithm: PPO
total_timesteps: 450000
n_envs: 16
seed: 0
checkpoint_every: 150000
eval_every: 150000
eval_seeds: [1000, 1001, 1002, 1003, 1004]
policy_dir: training/policies/fpr-hover-ppo  # maintainers only: multilift train --into-policies
