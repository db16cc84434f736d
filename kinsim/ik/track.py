"""Serial arms along a path, piece by piece: every closed-form branch continuous in time
(:class:`ClosedFormTrack`), else one numeric track (:class:`NumericTrack`).

A whole path is one piece (:meth:`kinsim.ik.robot.Robot.solve_path`); a run calls a
tracker with consecutive pieces and gets the same solutions, bit for bit, in memory that
does not grow with the path's duration. What carries from one piece to the next:

* closed form: each branch's last existing sample and the running sum of its 2 pi turns
  (carried in numpy, or once numba is loaded in one compiled pass, ``_continue_kernel``:
  the same bits);
* numeric: the keyframes (one in :data:`KEY_STRIDE` samples), solved in sequence over the
  whole path when the tracker is made, a few bytes a step, and the last sample's solution.

Solving sample after sample, each seeded with the previous solution, follows one branch
but costs one solver call per sample. The numeric track solves only its keyframes in
sequence, and the samples between them in one batch, seeded by linear interpolation
between the neighbouring keyframe solutions. A sample whose batched solution strays from
its seed (a branch jump) is solved again in sequence.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from kinsim.ik.rules import TWO_PI
from kinsim.ik.solve import solve, solve_batch
from kinsim.model import jit
from kinsim.model.chain import SerialChain
from kinsim.model.mechanism import PathSolutions
from kinsim.model.transforms import FloatArray

KEY_STRIDE = 20
"""Samples between two keyframes solved in sequence."""
JUMP = 0.05
"""A joint-space step larger than this between two samples is a discontinuity [rad | m]."""
KEY_BLOCK = 4096
"""Keyframes of a numeric track solved per block of targets (bounds their memory)."""


class ClosedFormTrack:
    """Every closed-form branch of the next targets ``(n, 4, 4)``, each continuous in time.

    The first sample's revolute angles are the 2 pi representatives nearest ``ref``;
    later samples of a branch follow its previous sample (a joint turning past pi keeps
    turning instead of jumping by 2 pi), where the joint range allows it, else they take
    the representative within the range. Call it with consecutive pieces of the path,
    from sample 0.
    """

    def __init__(self, robot: SerialChain, ref: FloatArray) -> None:
        self.robot, self.ref = robot, ref
        self._filled: FloatArray | None = None  # (K, dof) last existing solution of each branch
        self._turns: FloatArray | None = None  # (K, dof) running sum of the 2 pi turns
        self._lo = np.ascontiguousarray(robot.limits[:, 0])
        self._hi = np.ascontiguousarray(robot.limits[:, 1])
        self._revolute = np.ascontiguousarray(~robot.prismatic)

    def __call__(self, goal: FloatArray, start: int) -> PathSolutions:
        """``(n, K, dof)`` solutions of samples ``start ..``, ``(n, K)`` valid (verified
        and within the limits), the ``K`` branch labels."""
        batch = solve_batch(self.robot, goal, q_ref=self.ref)
        q = np.asarray(batch.q)
        exists = np.asarray(batch.exists)
        kernel = _compiled_continue()
        if kernel is None or not len(q):
            q, valid = self._continue(np.array(q), exists)
            return PathSolutions(q, valid, batch.branches, ordered=True)
        # The same numbers in one compiled pass (~0.1 against ~1.7 us a PUMA sample).
        first = self._filled is None or self._turns is None
        # The carried state, copied: the kernel writes the new one into these arrays.
        filled = np.empty(q.shape[1:]) if self._filled is None else np.array(self._filled)
        turns = np.zeros(q.shape[1:]) if self._turns is None else np.array(self._turns)
        out, valid = np.empty_like(q), np.empty(exists.shape, dtype=bool)
        kernel(q, exists, self._revolute, self._lo, self._hi, first, filled, turns, out, valid)
        self._filled, self._turns = filled, turns
        return PathSolutions(out, valid, batch.branches, ordered=True)

    def _continue(self, q: FloatArray, exists: np.ndarray) -> tuple[FloatArray, np.ndarray]:
        """The continuity of the next samples in numpy: their solutions and validity."""
        robot = self.robot
        revolute = ~robot.prismatic
        if self._filled is None:
            q_ext, ex_ext = q, exists
        else:
            # The previous piece's last filled row stands in for the samples before.
            q_ext = np.concatenate([self._filled[None], q])
            ex_ext = np.concatenate([np.ones((1, q.shape[1]), bool), exists])
        if ex_ext.all():
            filled = q_ext  # nothing to carry over (the usual case): the same values
        else:
            # Carry each branch's last existing sample forward over gaps.
            index = np.where(ex_ext, np.arange(len(q_ext))[:, None], 0)
            last = np.maximum.accumulate(index, axis=0)
            filled = np.take_along_axis(q_ext, last[..., None], axis=0)
        step = np.diff(filled, axis=0)
        turns = np.round(step / TWO_PI) * np.where(revolute, TWO_PI, 0.0)
        if self._turns is None:
            # The first sample: no turn yet.
            summed = np.cumsum(turns, axis=0)
            shift = np.concatenate([np.zeros((1, *q.shape[1:])), -summed])
        else:
            # cumsum is sequential: starting it from the carried sum adds in the same order.
            summed = np.cumsum(np.concatenate([self._turns[None], turns]), axis=0)[1:]
            shift = -summed
        if len(summed):
            self._turns = summed[-1]
        elif self._turns is None:
            self._turns = np.zeros(q.shape[1:])
        self._filled = filled[-1]
        shifted = q + shift
        lo, hi = robot.limits[:, 0], robot.limits[:, 1]
        in_shifted = np.all((shifted >= lo) & (shifted <= hi), axis=-1)
        in_q = np.all((q >= lo) & (q <= hi), axis=-1)
        take = in_shifted | ~in_q
        take &= exists
        q = np.where(take[..., None], shifted, q)
        # The limits of what was kept, without testing it again.
        valid = exists & np.where(take, in_shifted, in_q)
        return q, valid


class NumericTrack:
    """One numeric solution of each of the next targets, continuous from ``ref``.

    Its keyframes are solved when it is made, from ``goal_at`` (sample indices ``(k,)``
    -> their targets ``(k, 4, 4)``) over the path's ``n_samples``; then call it with
    consecutive pieces of the path, from sample 0.
    """

    def __init__(
        self,
        robot: SerialChain,
        ref: FloatArray,
        n_samples: int,
        goal_at: Callable[[np.ndarray], FloatArray],
    ) -> None:
        self.robot = robot
        keys = np.unique(np.r_[np.arange(0, n_samples, KEY_STRIDE), n_samples - 1])
        key_q = np.zeros((len(keys), robot.dof))
        key_ok = np.zeros(len(keys), dtype=bool)
        prev = ref
        for lo in range(0, len(keys), KEY_BLOCK):
            block = keys[lo : lo + KEY_BLOCK]
            goal = goal_at(block)
            for i, target in enumerate(goal):
                sol = solve(robot, target, q_ref=prev, restarts=0)
                if not len(sol.q):
                    sol = solve(robot, target, q_ref=prev)
                if len(sol.q):
                    key_q[lo + i], key_ok[lo + i], prev = sol.q[0], True, sol.q[0]
        self._good = keys[key_ok]
        self._good_q = key_q[key_ok]
        self._limit = max(2.0 * np.abs(np.diff(self._good_q, axis=0)).max(initial=0.0), JUMP)
        self._last_q: FloatArray | None = None
        self._last_valid = False

    def __call__(self, goal: FloatArray, start: int) -> PathSolutions:
        """``(n, 1, dof)`` solutions of samples ``start ..`` and ``(n, 1)`` valid (verified
        and within the limits), labelled ``"numeric"``."""
        robot, n = self.robot, len(goal)
        if not len(self._good):
            return PathSolutions(
                np.zeros((n, 1, robot.dof)), np.zeros((n, 1), bool), ("numeric",), False
            )
        index = np.arange(start, start + n)
        seeds = np.stack(
            [np.interp(index, self._good, self._good_q[:, j]) for j in range(robot.dof)], axis=1
        )
        batch = solve_batch(robot, goal, q_ref=seeds, method="numeric", restarts=0)
        q = batch.q[:, 0].copy()
        valid = batch.valid[:, 0].copy()
        strayed = valid & (np.abs(q - seeds).max(axis=1) > self._limit)
        for k in np.flatnonzero(~valid | strayed):
            if k:
                before, ok = q[k - 1], bool(valid[k - 1])
            else:
                before, ok = self._last_q, self._last_valid
            seed = before if (start + k) and ok and before is not None else seeds[k]
            sol = solve(robot, goal[k], q_ref=seed)
            valid[k] = bool(len(sol.q))
            if valid[k]:
                q[k] = sol.q[0]
        if n:
            self._last_q, self._last_valid = q[-1].copy(), bool(valid[-1])
        return PathSolutions(q[:, None], valid[:, None], ("numeric",), ordered=False)


def _continue_kernel(
    q: FloatArray,
    exists: np.ndarray,
    revolute: np.ndarray,
    lo: FloatArray,
    hi: FloatArray,
    first: bool,
    filled: FloatArray,
    turns: FloatArray,
    out: FloatArray,
    valid: np.ndarray,
) -> None:
    """:meth:`ClosedFormTrack._continue` sample by sample, bit for bit: ``out (n, K, dof)``
    and ``valid (n, K)`` of ``q`` and ``exists``; ``filled`` and ``turns`` ``(K, dof)`` hold
    the carried state (read unless ``first``) and receive the new one.

    numpy's operations, in its order: a branch's filled sample is its own where it exists,
    else the one before (the first sample of a path its own either way); a step's turns
    are ``rint(step / 2 pi) * (2 pi or 0)``, summed in sequence from the carried sum (from
    the first turn on a path's first piece, whose first sample is shifted by ``+0.0``)."""
    n, cols, dof = q.shape
    shifted = np.empty(dof)
    for i in range(n):
        for k in range(cols):
            for j in range(dof):
                x = q[i, k, j]
                if first and i == 0:
                    filled[k, j] = x
                    shifted[j] = x + 0.0
                    continue
                src = x if exists[i, k] else filled[k, j]
                step = src - filled[k, j]
                if abs(step) < 3.0:
                    # |step / 2 pi| < 0.48: rint gives a zero of the step's sign, and so
                    # does its product by 2 pi or 0 (without the division: ~3x faster).
                    turn = math.copysign(0.0, step)
                else:
                    turn = np.rint(step / TWO_PI) * (TWO_PI if revolute[j] else 0.0)
                total = turn if first and i == 1 else turns[k, j] + turn
                turns[k, j], filled[k, j] = total, src
                shifted[j] = x + -total
            in_shifted, in_q = True, True
            for j in range(dof):
                in_shifted = in_shifted and lo[j] <= shifted[j] <= hi[j]
                in_q = in_q and lo[j] <= q[i, k, j] <= hi[j]
            take = (in_shifted or not in_q) and exists[i, k]
            for j in range(dof):
                out[i, k, j] = shifted[j] if take else q[i, k, j]
            valid[i, k] = exists[i, k] and (in_shifted if take else in_q)


_compiled_continue = jit.once_loaded(_continue_kernel, cache=True, nogil=True)
"""_continue_kernel compiled once numba is loaded (:func:`kinsim.model.jit.once_loaded`)."""
