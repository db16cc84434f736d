"""Inverse kinematics: every solution of a target pose, verified by forward kinematics.

:func:`solve` (``robot.ik``) returns an :class:`IKSolution` for one target and
:func:`solve_batch` (``robot.ik_batch``) an :class:`IKBatch` of fixed-shape arrays for many.
Targets are ``world_T_tool`` (the table's base and tool transforms included).

Method: a closed form where the robot's geometry belongs to a known family
(:mod:`kinsim.ik.closed_form.families`: planar 3R and RPR, PUMA-like, Stanford-like, UR-like), for
``method="auto"`` the complete elimination of any other 6R arm it holds for
(:mod:`kinsim.ik.general_6r.solver`), else numeric Levenberg-Marquardt
(:mod:`kinsim.ik.numeric.solver`). Every candidate then goes through the same steps:

1. revolute angles move by multiples of 2 pi into the joint range where that fits (towards
   ``q_ref`` when given, else as little as possible);
2. FK verification: a solution counts only with position error <= 1e-9 m and rotation
   error <= 1e-9 rad (a candidate close to that is first polished by a few Newton steps);
3. :func:`solve` removes duplicates, keeps the solutions outside the limits in ``all_q``
   with a ``within_limits`` mask, and orders solutions by distance to ``q_ref``.

A target outside the workspace (no verified solution within the joint limits) gives
``reachable == False`` and empty ``q`` (no exception,
no NaN). At singular and boundary poses a representative set is returned (documented per
family) and ``singular`` is True.
"""

from __future__ import annotations

import math
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike

from kinsim.errors import ParameterError, ShapeError, TargetError
from kinsim.ik.closed import closed_form, complete_form
from kinsim.ik.closed_form.families import ClosedForm, Verified
from kinsim.ik.numeric.solver import (
    jacobians,
    levenberg_marquardt,
    pose_errors,
    solve_numeric,
)
from kinsim.ik.rules import (
    DUPLICATE,
    POLISH,
    POSITION_TOL,
    ROTATION_TOL,
    SINGULAR_CONDITION,
    joint_gap,
)
from kinsim.ik.solution import IKBatch, IKSolution, readonly
from kinsim.ik.solve_one import compiled_one, numeric_one, why_unreachable
from kinsim.ik.wrap import wrap_into_limits
from kinsim.model.bounds import MAX_JOINT_VALUE, MAX_POSITION
from kinsim.model.chain import SerialChain, real_array
from kinsim.model.transforms import RIGID_TOLERANCE, FloatArray, rigid_problem, rotation_angle

_NUMERIC_RESTARTS = 72
# Newton steps polishing a close candidate, and rescuing a singular target's seeds.
_POLISH_STEPS = 10
_RESCUE_STEPS = 60

Method = Literal["auto", "closed-form", "numeric"]


def _targets(targets: ArrayLike, name: str = "targets", rigid: bool = True) -> FloatArray:
    """Targets as ``(M, 4, 4)`` floats; with ``rigid`` each checked to be a rigid
    transform (else a :class:`TargetError` naming the first that is not)."""
    t = real_array(targets, name, "pose entries")
    if t.ndim != 3 or t.shape[1:] != (4, 4):
        raise ShapeError(name, "(m, 4, 4)", t.shape)
    _positions_within(t, name)
    problem = rigid_problem(t) if rigid else None
    if problem is not None:
        k, reason = problem
        where = f"{name}[{k}]" if name == "targets" else name
        raise TargetError(f"{where}: {reason}")
    return t


def _positions_within(t: FloatArray, name: str) -> None:
    """Refuse a finite position coordinate of targets ``(M, 4, 4)`` beyond
    ``MAX_POSITION`` (a ParameterError naming the first); NaN and inf are left to the
    rigid-transform check (a TargetError)."""
    p = t[:, :3, 3]
    if p.size <= 48:
        values = p.ravel().tolist()
        if not values or (min(values) >= -MAX_POSITION and max(values) <= MAX_POSITION):
            return
    elif np.minimum.reduce(p, axis=None) >= -MAX_POSITION and (
        np.maximum.reduce(p, axis=None) <= MAX_POSITION
    ):
        return
    beyond = np.isfinite(p) & (np.abs(p) > MAX_POSITION)
    if beyond.any():
        k, i = np.unravel_index(int(np.argmax(beyond)), beyond.shape)
        where = f"{name}[{k}]" if name == "targets" else name
        raise ParameterError(
            where,
            f"expected positions within [-{MAX_POSITION:g}, {MAX_POSITION:g}] m "
            f"(MAX_POSITION), got {float(p[k, i]):g} in entry [{i}, 3]",
        )


def _few_compiled(robot: SerialChain, targets: ArrayLike) -> bool:
    """True when ``targets`` are a few rigid transforms of an arm whose IK is compiled
    (six joints or more), checked here by the compiled test; False means: check them with
    :func:`rigid_problem` (which names the first bad one)."""
    t = targets if isinstance(targets, np.ndarray) else None
    if robot.dof < 6 or t is None or t.dtype != np.float64 or t.ndim != 3 or len(t) > 16:
        return False
    from kinsim.ik.closed_form.six_dof import (
        is_rigid,  # numba is loaded for these arms anyway
    )

    return t.shape[1:] == (4, 4) and all(
        is_rigid(np.ascontiguousarray(x), RIGID_TOLERANCE) for x in t
    )


def _q_ref(robot: SerialChain, q_ref: ArrayLike | None, m: int) -> FloatArray | None:
    if q_ref is None:
        return None
    r = real_array(q_ref, "q_ref", "joint values [rad, m]")
    if m == 1 and r.shape == (robot.dof,):
        if not all(map(math.isfinite, r.tolist())):
            raise TargetError("q_ref: expected finite joint values, got NaN or inf")
        return robot.checked_q(r, "q_ref").reshape(1, robot.dof).copy()
    if r.shape == (robot.dof,):
        r = np.broadcast_to(r, (m, robot.dof))
    if r.shape != (m, robot.dof):
        raise ShapeError("q_ref", f"({robot.dof},) or ({m}, {robot.dof})", r.shape)
    if not np.all(np.isfinite(r)):
        raise TargetError("q_ref: expected finite joint values, got NaN or inf")
    return np.array(robot.checked_q(r, "q_ref"))


def _verify(
    robot: SerialChain, q: FloatArray, targets: FloatArray
) -> tuple[FloatArray, FloatArray]:
    """Position [m] and rotation [rad] residuals ``(M, K)`` of ``fk(q)`` to ``targets``
    (arms of six joints and more, whose IK is compiled anyway, by the compiled DH walk:
    the same table, without numpy's per-call cost). A candidate with a value beyond
    ``MAX_JOINT_VALUE`` (an iterate that ran away) is no solution: NaN residuals, never
    verified."""
    m, k, dof = q.shape
    beyond = (np.abs(q) > MAX_JOINT_VALUE).any(axis=-1, keepdims=True)
    if beyond.any():
        q = np.where(beyond, np.nan, q)
    if dof >= 6:
        return pose_errors(robot, q, targets)
    t = robot.fk(q.reshape(m * k, dof)).reshape(m, k, 4, 4)
    d = t[..., :3, 3] - targets[:, None, :3, 3]
    pos = np.sqrt(np.einsum("mki,mki->mk", d, d))
    rot = rotation_angle(t[..., :3, :3], targets[:, None, :3, :3])
    return pos, rot


def solve_batch(
    robot: SerialChain,
    targets: ArrayLike,
    q_ref: ArrayLike | None = None,
    *,
    method: Method = "auto",
    restarts: int = _NUMERIC_RESTARTS,
) -> IKBatch:
    """IK for many targets ``world_T_tool`` ``(M, 4, 4)`` at once.

    Args:
        robot: The robot.
        targets: Target poses.
        q_ref: None, ``(dof,)`` or ``(M, dof)`` reference configurations (first numeric
            seed; 2 pi wrapping and singular representatives follow it).
        method: ``"auto"`` (closed form when the geometry has one, else the general 6R
            elimination where it holds, else numeric), ``"closed-form"`` (an error when
            there is none) or ``"numeric"``.
        restarts: Numeric seeds tried after ``q_ref``.

    Returns:
        An :class:`IKBatch`. A numeric batch has a single column ``"numeric"``.
    """
    form = _form(robot, method)
    # A compiled closed form checks the targets itself, in the same pass; a few targets of
    # a compiled arm are checked compiled (numpy's check costs ~50 us a call).
    compiled = form is not None and form.verified is not None
    t = _targets(targets, rigid=not compiled and not _few_compiled(robot, targets))
    m = t.shape[0]
    ref = _q_ref(robot, q_ref, m)
    return _solve(robot, t, ref, method, restarts, every_seed=False)


def _solve(
    robot: SerialChain,
    t: FloatArray,
    ref: FloatArray | None,
    method: Method,
    restarts: int,
    every_seed: bool,
) -> IKBatch:
    m = t.shape[0]
    form = _form(robot, method)
    if form is not None and form.verified is not None:
        return _solve_verified(robot, form, form.verified(t, ref), t, ref)
    if form is None and m == 1 and not every_seed:
        fast = numeric_one(
            robot, t, ref, restarts, SINGULAR_CONDITION, (POSITION_TOL, ROTATION_TOL)
        )
        if fast is not None:
            return fast
    if form is not None and form.solve is not None:
        cand = form.solve(t, ref)
        q, ok, singular = cand.q, cand.ok, cand.singular.copy()
    else:
        q, ok = solve_numeric(robot, t, ref, restarts=restarts, every_seed=every_seed)
        singular = np.zeros(m, dtype=bool)
    q = wrap_into_limits(robot, q, ref)
    pos, rot = _verify(robot, q, t)
    verified = ok & (pos <= POSITION_TOL) & (rot <= ROTATION_TOL)
    close = ok & ~verified & (pos <= POLISH) & (rot <= POLISH)
    singular = singular & ok.any(axis=1)
    if np.any(close):
        _polish(robot, t, ref, q, close, verified, pos, rot, _POLISH_STEPS)
    if (form is None or form.singular_check) and np.any(verified):
        mi, ki = np.nonzero(verified)
        np.logical_or.at(singular, mi, singular_configurations(robot, q[mi, ki]))
    within = robot.within_limits(q)
    q = np.where(verified[..., None], q, 0.0)
    if form is None:
        branches, name = ("numeric",) * q.shape[1], "numeric"
    else:
        branches, name = form.branches, form.method
    return IKBatch(
        q=readonly(q),
        valid=readonly(verified & within),
        exists=readonly(verified),
        branches=tuple(branches),
        reachable=readonly(np.asarray((verified & within).any(axis=1))),
        singular=readonly(np.asarray(singular)),
        position_error=readonly(np.where(verified, pos, 0.0)),
        rotation_error=readonly(np.where(verified, rot, 0.0)),
        method=name,
    )


def _solve_verified(
    robot: SerialChain, form: ClosedForm, v: Verified, t: FloatArray, ref: FloatArray | None
) -> IKBatch:
    """The IKBatch of a compiled closed form's output (its arrays are updated in place)."""
    if not v.rigid.all():
        _targets(t)  # raises, naming the first target that is not a rigid transform
    q, verified, pos, rot, within = v.q, v.verified, v.position_error, v.rotation_error, v.within
    # A singular target without a verified branch (an angle free, a tangent) may still be
    # reachable: its representatives seed longer Newton runs.
    for rescue in (False, True):
        mask = (v.singular & ~verified.any(axis=1))[:, None] & ~verified if rescue else v.close
        if np.any(mask):
            _polish(
                robot,
                t,
                ref,
                q,
                mask,
                verified,
                pos,
                rot,
                _RESCUE_STEPS if rescue else _POLISH_STEPS,
            )
            mi, ki = np.nonzero(mask)
            within[mi, ki] = robot.within_limits(q[mi, ki])
    unverified = ~verified
    q[unverified] = 0.0
    pos[unverified] = 0.0
    rot[unverified] = 0.0
    valid = verified & within
    return IKBatch(
        q=readonly(q),
        valid=readonly(valid),
        exists=readonly(verified),
        branches=form.branches,
        reachable=readonly(valid.any(axis=1)),
        singular=readonly(v.singular),
        position_error=readonly(pos),
        rotation_error=readonly(rot),
        method=form.method,
    )


def _form(robot: SerialChain, method: Method) -> ClosedForm | None:
    form = closed_form(robot) if method != "numeric" else None
    if method == "closed-form" and form is None:
        raise ParameterError(
            "method", f"{robot.name} has no closed-form IK for its geometry; use 'numeric'"
        )
    if form is None and method == "auto":
        form = complete_form(robot)
    return form


def _polish(
    robot: SerialChain,
    t: FloatArray,
    ref: FloatArray | None,
    q: FloatArray,
    close: np.ndarray,
    verified: np.ndarray,
    pos: FloatArray,
    rot: FloatArray,
    steps: int,
) -> None:
    """``steps`` Newton (LM) steps for the candidates marked ``close``, then wrapping and
    verification again; ``q``, ``verified``, ``pos`` and ``rot`` are updated in place."""
    mi, ki = np.nonzero(close)
    qp, _ = levenberg_marquardt(robot, t[mi], q[mi, ki], max_iter=steps, clamp=False)
    qp = wrap_into_limits(robot, qp[:, None], None if ref is None else ref[mi])[:, 0]
    p, r = _verify(robot, qp[:, None], t[mi])
    q[mi, ki] = qp
    pos[mi, ki], rot[mi, ki] = p[:, 0], r[:, 0]
    verified[mi, ki] = (p[:, 0] <= POSITION_TOL) & (r[:, 0] <= ROTATION_TOL)


def singular_configurations(robot: SerialChain, q: FloatArray) -> np.ndarray:
    """``(N,)`` bool: the Jacobian at ``q`` ``(N, dof)`` is singular (scale-aware, see
    :data:`SINGULAR_CONDITION`)."""
    jac = jacobians(robot, q) if robot.dof >= 6 else robot.jacobian(q)
    jac[..., :3, :] /= robot.reach
    sigma = np.linalg.svd(jac, compute_uv=False)
    out: np.ndarray = sigma[:, -1] < SINGULAR_CONDITION * sigma[:, 0]
    return out


def solve(
    robot: SerialChain,
    target: ArrayLike,
    q_ref: ArrayLike | None = None,
    *,
    method: Method = "auto",
    restarts: int = _NUMERIC_RESTARTS,
) -> IKSolution:
    """Every solution of one target pose ``world_T_tool`` (4x4).

    Args:
        robot: The robot.
        target: Target pose.
        q_ref: ``(dof,)`` reference configuration: solutions are ordered by distance to it,
            it is the first numeric seed, and angles wrap towards it. Without it solutions
            keep the branch order.
        method: See :func:`solve_batch`.
        restarts: Numeric seeds tried after ``q_ref`` (all of them, to collect distinct
            solutions).
    """
    t = real_array(target, "target", "pose entries")
    if t.shape != (4, 4):
        raise ShapeError("target", "(4, 4)", t.shape)
    _positions_within(t[None], "target")
    ref = _q_ref(robot, q_ref, 1)
    form = _form(robot, method)
    if form is not None and form.one is not None:
        fast = compiled_one(robot, form, t, None if ref is None else ref[0])
        if fast is not None:
            return fast
    t = _targets(t[None], "target")
    b = _solve(robot, t, ref, method, restarts, every_seed=True)
    rows = np.flatnonzero(b.exists[0])
    q_all = b.q[0, rows]
    labels = [b.branches[i] for i in rows]
    pos, rot = b.position_error[0, rows], b.rotation_error[0, rows]
    within = robot.within_limits(q_all)
    dist = np.zeros(len(rows)) if ref is None else np.linalg.norm(q_all - ref[0], axis=-1)
    order = np.lexsort((dist, ~within))
    q_all, pos, rot, within = q_all[order], pos[order], rot[order], within[order]
    labels = [labels[i] for i in order]
    # Revolute angles 2 pi apart are the same arm configuration (a joint range wider than
    # 2 pi admits both): keep the first, i.e. the within-limits one nearest to q_ref.
    revolute = ~robot.prismatic
    keep: list[int] = []
    for i in range(len(q_all)):
        gap = q_all[i] - q_all[keep]
        if not len(keep) or np.all(joint_gap(gap, revolute).max(axis=-1) > DUPLICATE):
            keep.append(i)
    q_all, pos, rot, within = q_all[keep], pos[keep], rot[keep], within[keep]
    labels = [labels[i] for i in keep]
    inside = np.flatnonzero(within)
    reachable = bool(b.reachable[0])
    reason = why_unreachable(robot, b.method, t[0], reachable, int((~within).sum()))
    if reason and b.singular[0]:
        reason = f"singular pose: {reason}"
    return IKSolution(
        q=readonly(q_all[inside].reshape(-1, robot.dof)),
        branches=tuple(labels[i] for i in inside),
        reachable=reachable,
        singular=bool(b.singular[0]),
        all_q=readonly(q_all.reshape(-1, robot.dof)),
        all_branches=tuple(labels),
        within_limits=readonly(within),
        position_error=readonly(pos[inside]),
        rotation_error=readonly(rot[inside]),
        method=b.method,
        reason=reason,
    )
