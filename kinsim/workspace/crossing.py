"""Where a path crosses the workspace boundary, measured against a workspace map.

A run's IK says which samples of a path it could not reach; the map says where the
reachable space ends. Each change from reached to unreached (and back) is a crossing,
placed midway between the two samples; its signed distance from the map's envelope says
whether IK and the map agree (within about a voxel), or whether the target is out of
reach for another reason than its position (orientation, or the limits of the branch
followed), when it lies deep inside the envelope.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from kinsim.model.transforms import FloatArray
from kinsim.workspace.distance import signed_distance
from kinsim.workspace.map import WorkspaceMap

MAX_LISTED = 4
"""Crossings described one by one; the rest are counted."""
MAX_MEASURED = 4000
"""Unreached samples whose distance is measured to find the farthest (evenly picked)."""


@dataclass(frozen=True)
class Crossing:
    """The path crossing the workspace boundary.

    Attributes:
        time: Midway between the last sample on one side and the first on the other [s].
        leaves: True when the path leaves the workspace here, False when it comes back.
        point: ``(3,)`` world point midway between the two samples [m].
        distance: Signed distance of ``point`` from the map's envelope [m], + outside.
    """

    time: float
    leaves: bool
    point: tuple[float, float, float]
    distance: float


def crossings(
    wmap: WorkspaceMap, time: FloatArray, points: FloatArray, unreached: np.ndarray
) -> list[Crossing]:
    """Every crossing of a path ``points (T, 3)`` [m] at ``time (T,)`` [s]."""
    flips = np.flatnonzero(np.diff(unreached.astype(np.int8)) != 0) + 1
    where = [(float(time[0]), True, points[0])] if unreached[0] else []
    for i in flips:
        mid = 0.5 * (points[i - 1] + points[i])
        where.append((0.5 * float(time[i - 1] + time[i]), bool(unreached[i]), mid))
    if not where:
        return []
    dist = signed_distance(wmap, np.array([w[2] for w in where]))
    return [
        Crossing(t, leaves, (float(p[0]), float(p[1]), float(p[2])), float(d))
        for (t, leaves, p), d in zip(where, dist, strict=True)
    ]


def farthest(
    wmap: WorkspaceMap, time: FloatArray, points: FloatArray, unreached: np.ndarray
) -> tuple[float, float]:
    """``(time [s], signed distance [m])`` of the unreached sample farthest outside."""
    idx = np.flatnonzero(unreached)
    if len(idx) > MAX_MEASURED:
        idx = idx[np.linspace(0, len(idx) - 1, MAX_MEASURED).astype(np.int64)]
    dist = signed_distance(wmap, points[idx])
    k = int(np.argmax(dist))
    return float(time[idx[k]]), float(dist[k])


def _where(d: float, voxel: float) -> str:
    if d > 0.0:
        return f"{d:.4g} m outside the map's envelope"
    if d >= -voxel:
        return f"{-d:.4g} m inside the map's envelope (within a voxel: on the boundary)"
    return (
        f"{-d:.4g} m inside the map's envelope: the position is reachable there, the target "
        "is not (its orientation, or the limits of the branch followed)"
    )


def crossing_notes(
    wmap: WorkspaceMap, time: FloatArray, points: FloatArray, unreached: np.ndarray
) -> tuple[str, ...]:
    """What a run reports about its unreached samples against ``wmap``, in words."""
    if not unreached.any():
        return ()
    found = crossings(wmap, time, points, unreached)
    v = wmap.grid.voxel
    head = (
        f"workspace map of {wmap.robot} ({wmap.samples:,} samples, seed {wmap.seed}, voxel "
        f"{v:.4g} m): "
    )
    lines = []
    for c in found[:MAX_LISTED]:
        verb = (
            "starts outside the workspace"
            if c.time == float(time[0]) and c.leaves
            else ("leaves the workspace" if c.leaves else "comes back into the workspace")
        )
        p = ", ".join(f"{x:.4f}" for x in c.point)
        lines.append(
            f"{head}the path {verb} at t = {c.time:.4f} s at ({p}) m, {_where(c.distance, v)}"
        )
        head = ""
    if len(found) > MAX_LISTED:
        lines.append(f"and {len(found) - MAX_LISTED} more crossings")
    t_far, d_far = farthest(wmap, time, points, unreached)
    lines.append(f"farthest unreached target: {_where(d_far, v)} (t = {t_far:.4f} s)")
    return tuple(lines)
