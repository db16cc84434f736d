"""The IK layer: every solution of a target pose, verified by forward kinematics.

:func:`~kinsim.ik.solve.solve` (``robot.ik``) and :func:`~kinsim.ik.solve.solve_batch`
(``robot.ik_batch``); closed forms recognised by geometry (:mod:`~kinsim.ik.closed`),
numeric Levenberg-Marquardt (:mod:`~kinsim.ik.numeric`), path following
(:mod:`~kinsim.ik.track`), and :class:`~kinsim.ik.robot.Robot`: a serial chain with its IK.
Imports only from :mod:`kinsim.model` below it.
"""

from kinsim.errors import TargetError
from kinsim.ik.solution import IKBatch, IKSolution
from kinsim.ik.solve import solve, solve_batch

__all__ = ["IKBatch", "IKSolution", "TargetError", "solve", "solve_batch"]
