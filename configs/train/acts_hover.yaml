# Example: PPO on ACTS hover at the thrust-vector level (multilift train configs/train_acts_hover.yaml)
env_id: multilift/ACTS-v0
env_kwargs: {scenario: acts/hover, action_level: thrust_vector, fidelity: ideal_thrust}
algorithm: PPO
algorithm_kwargs: {n_steps: 512, batch_size: 128}
total_timesteps: 20000
n_envs: 2
seed: 0
out_dir: runs/acts-hover-ppo
