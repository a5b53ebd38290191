"""MuJoCo layer: scene building (MjSpec), compiled onboard loops, the simulation object."""
