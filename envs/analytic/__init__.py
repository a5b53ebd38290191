"""The analytic backend (``fidelity="analytic"``): the taut-cable model, compiled, no MuJoCo.

:mod:`~multilift.envs.analytic.dynamics` (tensions from the cable constraints, semi-implicit
Euler), :mod:`~multilift.envs.analytic.period` (a control period, the state row, contacts)
and :mod:`~multilift.envs.analytic.simulation` (the simulation object the env steps).
"""
