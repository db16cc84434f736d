"""Numeric IK along a path: one solution per sample, continuous from a start configuration.

Solving sample after sample, each seeded with the previous solution, follows one branch
but costs one solver call per sample. Here only keyframes (every :data:`KEY_STRIDE`
samples) are solved in sequence, and the samples between them in one batch, seeded by
linear interpolation between the neighbouring keyframe solutions. A sample whose batched
solution strays from its seed (a branch jump) is solved again in sequence.
"""

from __future__ import annotations

import numpy as np

from kinsim.ik.solve import solve, solve_batch
from kinsim.model.chain import SerialChain
from kinsim.model.transforms import FloatArray

KEY_STRIDE = 20
"""Samples between two keyframes solved in sequence."""
JUMP = 0.05
"""A joint-space step larger than this between two samples is a discontinuity [rad | m]."""


def numeric_track(
    robot: SerialChain, targets: FloatArray, ref: FloatArray
) -> tuple[FloatArray, np.ndarray]:
    """Numeric IK along targets ``(T, 4, 4)``, continuous with ``ref`` ``(dof,)``.

    Returns:
        ``(T, dof)`` solutions and ``(T,)`` bool: verified and within the limits.
    """
    n_t = len(targets)
    keys = np.unique(np.r_[np.arange(0, n_t, KEY_STRIDE), n_t - 1])
    key_q = np.zeros((len(keys), robot.dof))
    key_ok = np.zeros(len(keys), dtype=bool)
    prev = ref
    for i, k in enumerate(keys):
        sol = solve(robot, targets[k], q_ref=prev, restarts=0)
        if not len(sol.q):
            sol = solve(robot, targets[k], q_ref=prev)
        if len(sol.q):
            key_q[i], key_ok[i], prev = sol.q[0], True, sol.q[0]
    good = keys[key_ok]
    if not len(good):
        return np.zeros((n_t, robot.dof)), np.zeros(n_t, dtype=bool)
    seeds = np.stack(
        [np.interp(np.arange(n_t), good, key_q[key_ok, j]) for j in range(robot.dof)], axis=1
    )
    batch = solve_batch(robot, targets, q_ref=seeds, method="numeric", restarts=0)
    q = batch.q[:, 0].copy()
    valid = batch.valid[:, 0].copy()
    step = np.abs(np.diff(key_q[key_ok], axis=0)).max(initial=0.0)
    strayed = valid & (np.abs(q - seeds).max(axis=1) > max(2.0 * step, JUMP))
    redo = np.flatnonzero(~valid | strayed)
    for k in redo:
        sol = solve(robot, targets[k], q_ref=q[k - 1] if k and valid[k - 1] else seeds[k])
        valid[k] = bool(len(sol.q))
        if valid[k]:
            q[k] = sol.q[0]
    return q, valid


def closed_form_track(
    robot: SerialChain, targets: FloatArray, ref: FloatArray
) -> tuple[FloatArray, np.ndarray, tuple[str, ...]]:
    """Every closed-form branch along targets ``(T, 4, 4)``, each continuous in time.

    The first sample's revolute angles are the 2 pi representatives nearest ``ref``;
    later samples of a branch follow its previous sample (a joint turning past pi keeps
    turning instead of jumping by 2 pi), where the joint range allows it, else they take
    the representative within the range.

    Returns:
        ``(T, K, dof)`` solutions, ``(T, K)`` bool (verified and within the limits), the
        ``K`` branch labels.
    """
    batch = solve_batch(robot, targets, q_ref=ref)
    q = np.array(batch.q)
    exists = np.asarray(batch.exists)
    revolute = ~robot.prismatic
    two_pi = 2.0 * np.pi
    # Carry each branch's last existing sample forward over gaps, then unwrap in time.
    index = np.where(exists, np.arange(len(q))[:, None], 0)
    last = np.maximum.accumulate(index, axis=0)
    filled = np.take_along_axis(q, last[..., None], axis=0)
    step = np.diff(filled, axis=0)
    turns = np.round(step / two_pi) * np.where(revolute, two_pi, 0.0)
    shift = np.concatenate([np.zeros((1, *q.shape[1:])), -np.cumsum(turns, axis=0)])
    shifted = q + shift
    keep = robot.within_limits(shifted) | ~robot.within_limits(q)
    q = np.where((keep & exists)[..., None], shifted, q)
    valid = exists & robot.within_limits(q)
    return q, valid, batch.branches
