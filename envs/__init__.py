"""Environments, simulation and models of multilift.

Importing this package is cheap: the MuJoCo simulation lives in :mod:`multilift.envs.sim`
and the pure-numpy models in :mod:`multilift.envs.models`.
"""
