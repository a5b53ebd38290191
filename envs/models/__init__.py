"""Numpy models: geometry, kinematics, statics, dynamics, wrench analysis.

Nothing here imports MuJoCo: controllers build on these models only. A few hot closed
forms (the systems' coordinates, one step of the square-W capacity margin) are numba
functions on plain arrays, shared by the numpy API and the env's compiled step.
"""
