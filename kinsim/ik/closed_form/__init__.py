"""Closed forms: IK of the arms whose geometry gives every solution in closed form.

Modules:

- ``families``: what the closed-form families share: result types and geometry tests
- ``poe``: an arm's joint-axis lines at zero and what they say about its shape
- ``geometric``: the 6-joint families recognised by their axis lines, bound to a solver
- ``planar``: planar 3-DOF arms: 3R (the lecture's wrist-point method) and RPR
- ``subproblems``: the Paden-Kahan subproblems and their 3-vector algebra, compiled
- ``six_dof``: 6-joint families: candidates by subproblems, wrapped, verified by FK, sorted
"""
