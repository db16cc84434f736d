"""Path following: pick, sample after sample, one of the solver's solutions.

Given every admissible solution of every sample (:class:`~kinsim.model.mechanism.PathSolutions`),
:func:`follow` takes the one nearest the previous command, reports every branch switch
with its time, and holds the last command through unreachable stretches.
"""

from __future__ import annotations

import numpy as np

from kinsim.ik.track import JUMP
from kinsim.model.transforms import FloatArray
from kinsim.scenario.events import Event


def distance(q: FloatArray, ref: FloatArray) -> FloatArray:
    """Joint-space distance of candidates ``q (..., n)`` from ``ref`` (broadcast)."""
    d = q - ref
    return np.sqrt(np.sum(d * d, axis=-1))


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
    n_t = len(time)
    out = np.zeros((n_t, q.shape[-1]))
    unreachable: np.ndarray = np.asarray(~valid.any(axis=1))
    col = np.full(n_t, -1)
    events: list[Event] = []
    prev = ref
    prev_label = ""
    k = 0
    while k < n_t:
        if unreachable[k]:
            end = k + int(np.argmax(~unreachable[k:])) if (~unreachable[k:]).any() else n_t
            out[k:end] = prev
            events.append(Event(float(time[k]), "unreachable", "no admissible IK solution"))
            if end < n_t:
                events.append(Event(float(time[end]), "unreachable", "reachable again"))
            k = end
            continue
        cols = np.flatnonzero(valid[k])
        j = int(cols[int(np.argmin(distance(q[k, cols], prev)))])
        label = labels[j] if len(labels) > 1 else labels[0]
        if prev_label and label != prev_label and not (k and unreachable[k - 1]):
            events.append(Event(float(time[k]), "branch_switch", f"{prev_label} -> {label}"))
        elif k and not unreachable[k - 1] and float(np.max(np.abs(q[k, j] - prev))) > JUMP:
            events.append(Event(float(time[k]), "branch_switch", f"joint jump on {label}"))
        # Stay on j until it is invalid or another admissible column is strictly nearer.
        seg_q = q[k + 1 :]
        seg_prev = q[k:-1, j]
        d_all = np.where(valid[k + 1 :], distance(seg_q, seg_prev[:, None, :]), np.inf)
        leave = ~valid[k + 1 :, j] | (d_all.min(axis=1) < d_all[:, j])
        end = k + 1 + int(np.argmax(leave)) if leave.any() else n_t
        out[k:end] = q[k:end, j]
        col[k:end] = j
        prev, prev_label = out[end - 1], label
        k = end
    names = labels if len(labels) > 1 else labels * max(1, q.shape[1])
    branch: list[str] = []
    last = ""
    for c in col:
        last = names[c] if c >= 0 else last
        branch.append(last)
    return out, unreachable, branch, events
