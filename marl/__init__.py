"""The MARL libraries' forms of the multi-agent envs (the optional extra ``[marl]``).

``multilift.marl.torchrl_env`` (TorchRL: the compiled batch as one ``EnvBase``, and
TorchRL's ``PettingZooWrapper`` path) and ``multilift.marl.benchmarl_tasks`` (BenchMARL
task classes) import torch, TorchRL and BenchMARL; this package itself imports nothing, so
``import multilift`` and ``multilift.envs`` never load them.
"""
