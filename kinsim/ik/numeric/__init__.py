"""Numeric IK: Levenberg-Marquardt with joint limits and restarts, for any DH chain.

Modules:

- ``solver``: every solution found from the reference and seeded restarts, verified
- ``lm``: the Levenberg-Marquardt kernels, compiled
- ``lm_numpy``: the kernels' iterations over many samples at once in numpy (interpreted runs)
- ``lm_one``: one target end to end in one compiled call
- ``position``: position-only IK (the tool's orientation free)
- ``position_lm``: Levenberg-Marquardt towards a tool position, compiled
"""
