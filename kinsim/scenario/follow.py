"""Path following: pick, sample after sample, one of the solver's solutions.

Given every admissible solution of every sample (:class:`~kinsim.model.mechanism.PathSolutions`),
:func:`follow` takes the one nearest the previous command, reports every branch switch
with its time, and holds the last command through unreachable stretches. A path taken in
pieces (:func:`follow_chunk`, carrying a :class:`FollowState` from piece to piece) is
followed to the same commands and events, bit for bit, as the whole path at once.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from kinsim.ik.track import JUMP
from kinsim.model import jit
from kinsim.model.transforms import FloatArray
from kinsim.scenario.events import Event


def distance(q: FloatArray, ref: FloatArray) -> FloatArray:
    """Joint-space distance of candidates ``q (..., n)`` from ``ref`` (broadcast)."""
    d = q - ref
    return np.sqrt(np.sum(d * d, axis=-1))


@dataclass(frozen=True)
class FollowState:
    """Where following stands after the samples taken so far.

    Attributes:
        prev: ``(m,)`` the last command (the reference before the first sample).
        label: Branch label of the last run followed (``""`` before the first).
        col: Solution column of the run the last sample belongs to; -1 when none (the
            last sample was unreachable, or no sample was taken yet).
        unreachable: The last sample was unreachable.
        started: At least one sample was taken.
        branch: The branch label reported for the last sample.
    """

    prev: FloatArray
    label: str = ""
    col: int = -1
    unreachable: bool = False
    started: bool = False
    branch: str = ""


def follow(
    time: FloatArray,
    q: FloatArray,
    valid: np.ndarray,
    labels: tuple[str, ...],
    ref: FloatArray,
) -> tuple[FloatArray, np.ndarray, list[str], list[Event]]:
    """Pick, sample after sample, the admissible solution nearest the previous command.

    Vectorised by runs: while the path stays on one column ``j`` the previous command at
    sample ``k`` is ``q[k - 1, j]``, so the first sample where ``j`` stops being the
    nearest admissible solution is found for the whole run at once; the loop turns only
    at branch switches and unreachable stretches.
    """
    out, unreachable, branch, events, _ = follow_chunk(time, q, valid, labels, FollowState(ref))
    return out, unreachable, branch, events


PAIRWISE_BLOCK = 128
"""The most terms numpy sums in one pairwise block (beyond, it splits: the kernel of
:func:`_run_end` sums up to this many joints as numpy does)."""


def _run_end(q: FloatArray, valid: np.ndarray, j: int, k: int) -> int:
    """First sample after ``k`` where column ``j`` stops being followed (it is invalid, or
    another admissible column is strictly nearer the previous command); ``len(q)`` if none.

    Sample by sample, stopping where the run ends, by a compiled kernel once numba is
    loaded (a run's kernels load it): the same distances, bit for bit, as numpy's
    :func:`distance` of every column of every sample, which it evaluated for the rest of
    the piece (~0.5 us a step)."""
    kernel = _compiled_run_end()
    if kernel is not None and q.shape[-1] <= PAIRWISE_BLOCK:
        return int(kernel(q, valid, j, k))
    seg_q = q[k + 1 :]
    seg_prev = q[k:-1, j]
    d_all = np.where(valid[k + 1 :], distance(seg_q, seg_prev[:, None, :]), np.inf)
    leave = ~valid[k + 1 :, j] | (d_all.min(axis=1) < d_all[:, j])
    return k + 1 + int(np.argmax(leave)) if leave.any() else len(q)


def follow_chunk(
    time: FloatArray,
    q: FloatArray,
    valid: np.ndarray,
    labels: tuple[str, ...],
    state: FollowState,
) -> tuple[FloatArray, np.ndarray, list[str], list[Event], FollowState]:
    """:func:`follow` on the next piece of a path, continuing from ``state``.

    Returns:
        The commands ``(T, m)``, the unreachable samples ``(T,)``, the branch label of
        each sample, the events of these samples, and the state after the last sample.
    """
    n_t = len(time)
    out = np.zeros((n_t, q.shape[-1]))
    unreachable: np.ndarray = np.asarray(~valid.any(axis=1))
    col = np.full(n_t, -1)
    events: list[Event] = []
    prev, prev_label = state.prev, state.label

    def before_unreachable(k: int) -> bool:
        return bool(unreachable[k - 1]) if k else state.unreachable

    k = 0
    if n_t and state.unreachable and not unreachable[0]:
        # The stretch of the previous piece ended with it.
        events.append(Event(float(time[0]), "unreachable", "reachable again"))
    elif n_t and state.col >= 0 and not unreachable[0]:
        # Inside a run of column j: stay on it unless sample 0 leaves it, exactly as if
        # the path had not been cut (the previous command is the run's last sample).
        j = state.col
        d0 = np.where(valid[0], distance(q[0], prev), np.inf)
        if valid[0, j] and not d0.min() < d0[j]:
            end = _run_end(q, valid, j, 0)
            out[:end] = q[:end, j]
            col[:end] = j
            prev = out[end - 1]
            k = end
    while k < n_t:
        if unreachable[k]:
            end = k + int(np.argmax(~unreachable[k:])) if (~unreachable[k:]).any() else n_t
            out[k:end] = prev
            if k or not state.unreachable:  # else the stretch began in an earlier piece
                events.append(Event(float(time[k]), "unreachable", "no admissible IK solution"))
            if end < n_t:
                events.append(Event(float(time[end]), "unreachable", "reachable again"))
            k = end
            continue
        cols = np.flatnonzero(valid[k])
        j = int(cols[int(np.argmin(distance(q[k, cols], prev)))])
        label = labels[j] if len(labels) > 1 else labels[0]
        after_gap = before_unreachable(k)
        if prev_label and label != prev_label and not after_gap:
            events.append(Event(float(time[k]), "branch_switch", f"{prev_label} -> {label}"))
        elif (
            (k or state.started) and not after_gap and float(np.max(np.abs(q[k, j] - prev))) > JUMP
        ):
            events.append(Event(float(time[k]), "branch_switch", f"joint jump on {label}"))
        # Stay on j until it is invalid or another admissible column is strictly nearer.
        end = _run_end(q, valid, j, k)
        out[k:end] = q[k:end, j]
        col[k:end] = j
        prev, prev_label = out[end - 1], label
        k = end
    names = labels if len(labels) > 1 else labels * max(1, q.shape[1])
    # Each sample's label is its column's, else (held) the last sample's with a column,
    # else the previous piece's: the columns filled forward, in one pass of numpy's.
    held = np.maximum.accumulate(np.where(col >= 0, np.arange(n_t), -1)) if n_t else col
    index = np.where(held >= 0, col[np.maximum(held, 0)], len(names))
    extended = (*names, state.branch)
    branch: list[str] = [extended[i] for i in index.tolist()]
    last = branch[-1] if n_t else state.branch
    ended_in_run = bool(n_t) and not unreachable[-1]
    after = FollowState(
        prev=np.asarray(prev, dtype=float),
        label=prev_label,
        col=int(col[-1]) if ended_in_run else (-1 if n_t else state.col),
        unreachable=bool(unreachable[-1]) if n_t else state.unreachable,
        started=state.started or bool(n_t),
        branch=last,
    )
    return out, unreachable, branch, events, after


def _run_end_kernel(q: FloatArray, valid: np.ndarray, j: int, k: int) -> int:
    """:func:`_run_end` sample by sample. Each squared distance is summed as numpy sums a
    contiguous last axis (pairwise: in order below 8 terms, else 8 running sums, joined
    in pairs, then the rest in order), and a NaN distance of an admissible column makes
    the nearest NaN (no switch), as numpy's ``min`` does."""
    n, cols, dof = q.shape
    sq = np.empty(dof)
    for i in range(k + 1, n):
        if not valid[i, j]:
            return i
        own = 0.0
        nearest = 0.0
        for c in range(-1, cols):
            col = j if c < 0 else c
            if c == j or (c >= 0 and not valid[i, c]):
                continue
            for t in range(dof):
                d = q[i, col, t] - q[i - 1, j, t]
                sq[t] = d * d
            if dof < 8:
                total = 0.0
                for t in range(dof):
                    total += sq[t]
            else:
                r0, r1, r2, r3 = sq[0], sq[1], sq[2], sq[3]
                r4, r5, r6, r7 = sq[4], sq[5], sq[6], sq[7]
                t = 8
                while t < dof - dof % 8:
                    r0 += sq[t]
                    r1 += sq[t + 1]
                    r2 += sq[t + 2]
                    r3 += sq[t + 3]
                    r4 += sq[t + 4]
                    r5 += sq[t + 5]
                    r6 += sq[t + 6]
                    r7 += sq[t + 7]
                    t += 8
                total = ((r0 + r1) + (r2 + r3)) + ((r4 + r5) + (r6 + r7))
                while t < dof:
                    total += sq[t]
                    t += 1
            dist = np.sqrt(total)
            if c < 0:
                own = dist
                nearest = dist
            elif np.isnan(dist):
                nearest = dist
                break
            elif dist < nearest:
                nearest = dist
        if nearest < own:
            return i
    return n


_compiled_run_end = jit.once_loaded(_run_end_kernel, cache=True, nogil=True)
"""_run_end_kernel compiled once numba is loaded (:func:`kinsim.model.jit.once_loaded`)."""
