"""Wrappers over the multilift envs: residual policies on top of a baseline."""

from multilift.envs.wrappers.residual import ResidualVectorEnv, ResidualWrapper

__all__ = ["ResidualVectorEnv", "ResidualWrapper"]
