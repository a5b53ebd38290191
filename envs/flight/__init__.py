"""What every physics backend shares, in numba and numpy only (no MuJoCo).

Onboard flight control at the physics rate (``control.py``), the named state row
(``state_row.py``) and the rotors' layout and mixer (``rotors.py``), used by the MuJoCo
layer (``envs/sim``), the analytic backend (``envs/analytic``) and the env core's step
kernel.
"""
