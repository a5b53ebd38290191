"""Pure-numpy models: geometry, kinematics, statics, dynamics, wrench analysis.

Nothing here imports MuJoCo: controllers build on these models only.
"""
