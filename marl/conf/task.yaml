# The BenchMARL task config of every multilift task (multilift.marl.benchmarl_tasks.TaskConfig).
max_cycles: 200      # episode length in control periods
scenario: null       # a scenario name or dict; null: the system's default
action_level: null   # thrust_vector | acceleration | velocity | rotor; null: the config's
reward_mix: 0.0      # beta in [0, 1]: each agent's share of its own effort term
