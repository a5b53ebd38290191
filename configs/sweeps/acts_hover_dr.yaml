# A Ray Tune sweep: PPO on ACTS hover (configs/train/acts_hover.yaml) at two learning
# rates x three domain randomisations (none; load mass and thrust coefficient; the same
# with random low-level forces), 6 trials of 400k steps, each scored by its last held-out
# evaluation. `multilift sweep configs/sweeps/acts_hover_dr.yaml [--ray ADDRESS]`.
train: ../train/acts_hover.yaml
grid:
  algorithm_kwargs.learning_rate: [1.0e-4, 3.0e-4]
  env_kwargs.scenario:
    - acts/hover
    - {base: hover, name: acts/hover-dr-mass,
       randomization: {payload_mass_scale: [0.8, 1.2], thrust_scale: [0.95, 1.05]}}
    - {base: hover, name: acts/hover-dr-mass-force,
       randomization: {payload_mass_scale: [0.8, 1.2], thrust_scale: [0.95, 1.05]},
       disturbance: {random: {load_force_max_n: 0.5}}}
overrides: {total_timesteps: 400000, eval_every: 100000, checkpoint_every: 100000}
metric: rms_position_error_m
mode: min
out_dir: training/sweeps/acts-hover-dr
