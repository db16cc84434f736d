"""The IK layer: every solution of a target pose, verified by forward kinematics.

:func:`~kinsim.ik.solve.solve` (``robot.ik``) and :func:`~kinsim.ik.solve.solve_batch`
(``robot.ik_batch``); closed forms recognised by geometry (:mod:`~kinsim.ik.closed`),
numeric Levenberg-Marquardt (:mod:`~kinsim.ik.numeric.solver`), path following
(:mod:`~kinsim.ik.track`), and :class:`~kinsim.ik.robot.Robot`: a serial chain with its IK.
Imports only from :mod:`kinsim.model` below it.

One dispatch: :mod:`closed` picks a family's solver by the arm's geometry once per arm,
:mod:`solve` runs it (or the numeric solver) and verifies every answer by the rules of
:mod:`rules`. The solvers live in subpackages by concept, each importing only the shared
modules here and the subpackages below it (closed forms < numeric < general 6R <
redundancy; user solvers on top), as ``pyproject.toml``'s import contracts check.

Modules:

- ``robot``: the :class:`Robot`, a serial chain with its IK, and :func:`load_robot`
- ``solve``: every solution of a target or a batch, verified by FK (``robot.ik``)
- ``solve_one``: single-target paths of ``solve`` that answer in one compiled call
- ``closed``: the closed form chosen by the arm's geometry, never by its name
- ``rules``: IK's rules, written once: verification, polish, duplicates, singularity
- ``solution``: what IK returns: one target's solutions, a batch's fixed-shape arrays
- ``wrap``: joint ranges and the 2 pi periodicity of revolute joints
- ``track``: serial arms along a path, piece by piece, every branch continuous
- ``redundant_path``: paths of a 7-joint arm over its self-motion
- ``closed_form``: the closed-form families (subpackage)
- ``numeric``: Levenberg-Marquardt for any chain (subpackage)
- ``general_6r``: every solution of a general 6R arm (subpackage)
- ``redundancy``: 7-joint arms over their self-motion (subpackage)
- ``user_solvers``: a user's own functions, sandboxed (subpackage)
"""

from kinsim.errors import TargetError
from kinsim.ik.solution import IKBatch, IKSolution
from kinsim.ik.solve import solve, solve_batch

__all__ = ["IKBatch", "IKSolution", "TargetError", "solve", "solve_batch"]
