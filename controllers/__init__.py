"""Classical baselines. Controllers see :mod:`multilift.envs.models` and numpy only."""
