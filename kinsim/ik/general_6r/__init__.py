"""General 6R: every solution of a 6-joint revolute arm with no special geometry.

Modules:

- ``solver``: the reading of an arm and its solutions (Raghavan and Roth's elimination)
- ``elimination``: the elimination as Manocha and Canny's eigenproblem, in numpy
- ``kernel``: the elimination compiled: one target from pose to polished, distinct roots
- ``lapack``: LAPACK's eigenvalues, SVD and linear solve for compiled code
"""
