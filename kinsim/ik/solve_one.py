"""Single-target paths of :mod:`kinsim.ik.solve` that answer in one compiled call: a
closed form's sorted rows (:func:`compiled_one`) and a numeric first solution
(:func:`numeric_one`); and the words for a target without a solution
(:func:`why_unreachable`).
Each gives what the batch pipeline gives for the same target (the tests compare them).
"""

from __future__ import annotations

import weakref
from collections.abc import Callable, Iterator
from itertools import repeat

import numpy as np
from numpy.typing import ArrayLike

from kinsim.ik.closed_form.families import ClosedForm, DeferredOne, OneFn, OneKernel
from kinsim.ik.numeric.solver import first_one
from kinsim.ik.solution import SET_RAW, IKBatch, IKSolution, Labels, SortedRows, built
from kinsim.model.bounds import MAX_JOINT_VALUE, MAX_POSITION
from kinsim.model.chain import SerialChain
from kinsim.model.transforms import FloatArray


def within_max_position(target: FloatArray) -> bool:
    """True when a ``(4, 4)`` float target's position is within ``MAX_POSITION`` (False
    for NaN too: the general path then says what is wrong)."""
    b = MAX_POSITION
    return abs(target.item(3)) <= b and abs(target.item(7)) <= b and abs(target.item(11)) <= b


def within_max_joint_value(ref: FloatArray) -> bool:
    """False when a value of ``ref`` lies beyond ``MAX_JOINT_VALUE`` (a NaN is not: the
    general path says what is wrong with it)."""
    b = MAX_JOINT_VALUE
    return not any(abs(x) > b for x in ref.tolist())


def why_unreachable(
    robot: SerialChain, method: str, target: FloatArray, reachable: bool, outside: int
) -> str:
    """Why a target has no solution within the limits, in words (``""`` if it has one)."""
    if reachable:
        return ""
    if outside:
        return f"outside the joint limits: {outside} solution(s) exist beyond them"
    origin = robot.fk_all(np.zeros(robot.dof))[0, :3, 3]
    distance = float(np.linalg.norm(target[:3, 3] - origin))
    if distance > robot.reach:
        return (
            f"outside the workspace: {distance:.4g} m from frame 0, beyond the arm's reach "
            f"of {robot.reach:.4g} m"
        )
    if method.startswith("algebraic"):
        return "outside the workspace: the elimination's polynomial has no real root"
    if method != "numeric":
        return "outside the workspace: the closed form's equations have no real solution"
    return "no solution found by the numeric seeds (outside the workspace, or missed)"


def numeric_one(
    robot: SerialChain,
    t: FloatArray,
    ref: FloatArray | None,
    restarts: int,
    condition: float,
    tolerances: tuple[float, float],
) -> IKBatch | None:
    """The numeric IKBatch of one target in one compiled call (the same result as the
    numpy steps of :func:`kinsim.ik.solve.solve_batch`), or None where a solution needs
    polishing. ``condition`` and ``tolerances`` are the singularity test's and the
    verification's."""
    code, out = first_one(robot, t, ref, restarts, condition, tolerances)
    if code == 2:
        return None
    n = robot.dof
    if code == 0:
        out[:] = 0.0
    # Flags: valid (= reachable), exists, singular; every array a read-only view.
    flags = np.array([out[n + 2] > 0.0, code == 1, out[n + 3] > 0.0])
    out.setflags(write=False)
    flags.setflags(write=False)
    return built(
        IKBatch,
        q=out[:n].reshape(1, 1, n),
        valid=flags[:1].reshape(1, 1),
        exists=flags[1:2].reshape(1, 1),
        branches=("numeric",),
        reachable=flags[:1],
        singular=flags[2:],
        position_error=out[n : n + 1].reshape(1, 1),
        rotation_error=out[n + 1 : n + 2].reshape(1, 1),
        method="numeric",
    )


_new = object.__new__
BLOCK = 16
"""Results of one arm's compiled single-pose path share a block of this many (a result
kept keeps its block, ~20 kB, alive)."""

OnePose = Callable[[FloatArray, FloatArray | None], IKSolution | None]
"""``(target (4, 4), ref (dof,) | None) -> IKSolution | None`` of one arm (see
:func:`one_pose`): both arrays float64 of the native byte order, ``target`` 2-D and
``ref`` 1-D; any other shape or layout answers None."""

_BOUND: weakref.WeakKeyDictionary[SerialChain, OnePose | None] = weakref.WeakKeyDictionary()


def one_pose(robot: SerialChain, form: ClosedForm | None) -> OnePose | None:
    """:func:`solve` of one target in one compiled call, bound to ``robot`` once: the
    kernel, its constants and the labels looked up here, not per call; the result's fields
    made on first access (:class:`~kinsim.ik.solution.SortedRows`). None where ``form``
    has no single-target solver; the solver answers None where the general path must
    (invalid input, a candidate to polish)."""
    kernel = None if form is None else form.one
    if isinstance(kernel, DeferredOne):
        kernel = kernel.make()
    if form is None or kernel is None:
        return None
    labels, method = form.branches, form.method
    if isinstance(kernel, OneKernel) and kernel.scratch is not None:
        entry, family, geometry, rows, scratch = kernel
        zero, empty, new, set_raw = np.zeros(robot.dof), np.empty, _new, SET_RAW
        context = (Labels(labels), method)
        # Imported here: the compiled families load numba, which a planar arm never needs.
        from kinsim.ik.closed_form.six_dof import WIDTH

        shape = (BLOCK, 2, rows, WIDTH)
        slots: Iterator[tuple[FloatArray, int]] = iter(())

        def read_only_block() -> FloatArray:
            # Flagged read-only for the results' views (no setflags a view, ~0.3 us); the
            # compiled kernel writes it all the same.
            block = empty(shape)
            block.setflags(write=False)
            return block

        def compiled(target: FloatArray, ref: FloatArray | None) -> IKSolution | None:
            # The whole call in one frame (each Python call costs ~0.1 us of ~5). The rows
            # are a slot of a block of results, taken by one step of an iterator (atomic
            # under the GIL: no two calls share a slot), not an allocation a call (~0.3
            # us); a for loop, not next(): the end of a block raises no StopIteration
            # (~1 us a block).
            nonlocal slots
            for block, slot in slots:  # noqa: B007 (used after the loop)
                break
            else:
                slots = zip(repeat(read_only_block(), BLOCK), range(BLOCK), strict=True)
                block, slot = next(slots)
            if ref is None:
                got = entry(family, geometry, target, zero, False, block, slot, scratch)
            else:
                got = entry(family, geometry, target, ref, True, block, slot, scratch)
            if got < 0:
                return None
            made = new(SortedRows)
            set_raw(made, (block, slot, got, context))
            if not got & 992:  # none within the limits (kinsim.ik.solution.packed)
                reason = why_unreachable(robot, method, target, False, got & 31)
                made.__dict__["reason"] = f"singular pose: {reason}" if got & 1024 else reason
            return made

        return compiled
    made_of = SortedRows.of
    call: OneFn
    if isinstance(kernel, OneKernel):
        # Imported here: the compiled families load numba, which a planar arm never needs.
        from kinsim.ik.closed_form.six_dof import WIDTH

        entry, family, geometry, rows, _ = kernel
        zero, empty = np.zeros(robot.dof), np.empty

        def direct(
            target: FloatArray, ref: FloatArray | None
        ) -> tuple[int, bool, int, int, FloatArray]:
            out = empty((rows, WIDTH))
            got: tuple[int, bool, int, int]
            if ref is None:
                got = entry(family, geometry, target, zero, False, out)
            else:
                got = entry(family, geometry, target, ref, True, out)
            return got[0], got[1], got[2], got[3], out

        call = direct
    else:
        # A plain function: the target's bound checked here (the compiled closed forms
        # check it in their kernel).
        solver = kernel

        def bounded(
            target: FloatArray, ref: FloatArray | None
        ) -> tuple[int, bool, int, int, FloatArray]:
            if not within_max_position(target):
                return 1, False, 0, 0, np.zeros((0, 0))
            return solver(target, ref)

        call = bounded

    dof = (robot.dof,)

    def solve(target: FloatArray, ref: FloatArray | None) -> IKSolution | None:
        if target.shape != (4, 4) or not target.flags.c_contiguous:
            return None
        if ref is not None and (
            ref.shape != dof or not ref.flags.c_contiguous or not within_max_joint_value(ref)
        ):
            return None
        code, singular, n, inside, out = call(target, ref)
        if code:
            return None
        reason = ""
        if not inside:
            reason = why_unreachable(robot, method, target, False, n)
            if singular:
                reason = f"singular pose: {reason}"
        return made_of(out, n, inside, labels, singular, method, reason)

    return solve


def compiled_one(
    robot: SerialChain, form: ClosedForm, t: FloatArray, q_ref: ArrayLike | None
) -> IKSolution | None:
    """:func:`one_pose` of ``robot`` (bound on first use) for a ``(4, 4)`` float target."""
    try:
        solve = _BOUND[robot]
    except KeyError:
        solve = _BOUND[robot] = one_pose(robot, form)
    if solve is None:
        return None
    ref = None
    if q_ref is not None:
        ref = np.asarray(q_ref, dtype=float)
        if ref.shape != (robot.dof,):
            return None
        ref = np.ascontiguousarray(ref)
    return solve(np.ascontiguousarray(t), ref)
