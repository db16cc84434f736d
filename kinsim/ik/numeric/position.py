"""Position-only IK: joint values that put the tool point at a target position, its
orientation free (ikpy's ``orientation_mode=None``, mink's position task alone).

Three equations for ``dof`` unknowns: an arm of three joints or more has a family of
solutions (a 6-joint arm a 3-parameter one), so the answer is the one Levenberg-Marquardt
reaches from the reference configuration, the first seed; when that seed does not
converge within the limits the numeric pose solver's seeds follow in the same order
(:func:`kinsim.ik.numeric.solver.seeds`). The iterations run compiled
(:mod:`kinsim.ik.numeric.position_lm`, the pose solver's walk and step); revolute angles then move
by 2 pi towards the reference (:func:`kinsim.ik.wrap.wrap_into_limits`) and every answer
is verified by forward kinematics (:meth:`SerialChain.fk`): position error at most
:data:`kinsim.ik.rules.POSITION_TOL`, every joint within its limits.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike

from kinsim.errors import ParameterError, ShapeError, TargetError
from kinsim.ik.numeric.solver import PARALLEL_MIN, kernel_chain, seed_iterations, seeds
from kinsim.ik.rules import POSITION_TOL
from kinsim.ik.solution import readonly
from kinsim.ik.wrap import wrap_into_limits
from kinsim.model.bounds import MAX_POSITION
from kinsim.model.chain import SerialChain, real_array
from kinsim.model.transforms import FloatArray

RESTARTS = 72
"""Seeds tried after the reference (as the pose solver's numeric method)."""


class PositionIK(NamedTuple):
    """Answers to position targets ``(..., 3)``: one configuration each (read-only)."""

    q: FloatArray
    """``(..., dof)`` the answer; where ``success`` is False, the reference itself."""
    success: np.ndarray
    """``(...)`` bool: the answer is verified by FK and within the joint limits."""
    position_error: FloatArray
    """``(...)`` distance [m] from ``fk(q)``'s tool point to the target."""


def points_of(robot: SerialChain, target: ArrayLike, name: str = "target") -> FloatArray:
    """Position targets ``(..., 3)`` [m] as floats (a ``(..., 4, 4)`` pose gives its
    translation), finite and within ``MAX_POSITION``.

    Raises:
        ShapeError: neither ``(..., 3)`` nor ``(..., 4, 4)``.
        TargetError: a NaN or infinite coordinate.
        ParameterError: a coordinate beyond ``MAX_POSITION``.
    """
    t = real_array(target, name, "positions [m]")
    if t.ndim >= 2 and t.shape[-2:] == (4, 4):
        t = t[..., :3, 3]
    if t.ndim == 0 or t.shape[-1] != 3:
        raise ShapeError(name, "(..., 3) positions or (..., 4, 4) poses", t.shape)
    if not np.all(np.isfinite(t)):
        raise TargetError(f"{name}: expected finite positions, got NaN or inf")
    if np.any(np.abs(t) > MAX_POSITION):
        raise ParameterError(
            name, f"expected positions within [-{MAX_POSITION:g}, {MAX_POSITION:g}] m"
        )
    return t


def solve_position(
    robot: SerialChain, points: ArrayLike, q_ref: ArrayLike, *, restarts: int = RESTARTS
) -> PositionIK:
    """One configuration per target position.

    Args:
        robot: The robot.
        points: ``(..., 3)`` tool positions in the world frame [m] (or ``(..., 4, 4)``
            poses, of which only the translation counts).
        q_ref: ``(dof,)`` or ``(..., dof)`` reference configurations [rad, m]: the first
            seed, and what revolute angles wrap towards.
        restarts: Seeds tried after ``q_ref``.

    Returns:
        A :class:`PositionIK` of the batch shape of ``points``.
    """
    p = points_of(robot, points)
    batch = p.shape[:-1]
    flat = np.ascontiguousarray(p.reshape(-1, 3))
    m, dof = flat.shape[0], robot.dof
    ref = robot.checked_q(q_ref, "q_ref")
    if not np.all(np.isfinite(ref)):
        raise TargetError("q_ref: expected finite joint values, got NaN or inf")
    try:
        refs = np.ascontiguousarray(np.broadcast_to(ref, batch + (dof,)).reshape(m, dof))
    except ValueError:
        raise ShapeError("q_ref", f"({dof},) or {batch + (dof,)}", ref.shape) from None
    # Imported here: numba loads in about half a second, which FK alone never needs.
    from kinsim.ik.numeric import position_lm

    params, ends, limits = kernel_chain(robot)
    pool = np.ascontiguousarray(seeds(robot, restarts))
    q = np.zeros((m, dof))
    ok = np.zeros(m, dtype=bool)
    run = position_lm.first_solution_parallel if m >= PARALLEL_MIN else position_lm.first_solution
    run(params, ends, limits, flat, refs, True, pool, seed_iterations(restarts, True), q, ok)
    q = wrap_into_limits(robot, q[:, None, :], refs)[:, 0]
    q = np.where(ok[:, None], q, refs)
    err = np.linalg.norm(robot.fk(q)[:, :3, 3] - flat, axis=-1)
    success = ok & (err <= POSITION_TOL) & robot.within_limits(q)
    refused = np.flatnonzero(ok & ~success)  # converged, then failed FK or the limits: rare
    if refused.size:
        q[refused] = refs[refused]
        err[refused] = np.linalg.norm(robot.fk(q[refused])[:, :3, 3] - flat[refused], axis=-1)
    return PositionIK(
        q=readonly(q.reshape(batch + (dof,))),
        success=readonly(success.reshape(batch)),
        position_error=readonly(err.reshape(batch)),
    )


def why_not(robot: SerialChain, point: FloatArray) -> str:
    """Why a position target has no answer, in words."""
    base = robot.fk_all(np.zeros(robot.dof))[0, :3, 3]
    distance = float(np.linalg.norm(point - base))
    if distance > robot.reach:
        return (
            f"outside the workspace: {distance:.4g} m from the base, farther than the arm "
            f"reaches ({robot.reach:.4g} m at most)"
        )
    return "no seed converged to the position within the joint limits"
