"""How far points lie from a map's envelope: the signed distance, positive outside.

Outside the reached voxels, the distance is to the nearest reached voxel (as a box: the
point's gap to its faces); inside, minus the distance to the nearest voxel that is not
reached (the box beyond the grid counts as not reached). It is exact for the voxel set, so
within about one voxel of the true workspace boundary.
"""

from __future__ import annotations

import numpy as np

from kinsim.model.transforms import FloatArray
from kinsim.workspace.map import WorkspaceMap, face_missing

NEIGHBOURS = 16
"""Nearest voxel centres (by a k-d tree) among which the nearest box is taken."""


def _shell(wmap: WorkspaceMap) -> FloatArray:
    """Centres ``(S, 3)`` of the voxels just outside the reached set (one layer beyond the
    grid included)."""
    g = wmap.grid
    pad = [(0, 0) if g.flat[a] else (1, 1) for a in range(3)]
    inside = np.pad(wmap.reachable, pad)
    near = np.zeros_like(inside)
    for axis in range(3):
        if not g.flat[axis]:
            near |= ~face_missing(inside, axis, 1) | ~face_missing(inside, axis, -1)
    ijk = np.argwhere(near & ~inside) - np.array([p[0] for p in pad])
    return np.asarray(g.origin) + (ijk + 0.5) * g.voxel


def _box_distance(points: FloatArray, centres: FloatArray, half: FloatArray) -> FloatArray:
    """Distance ``(Q,)`` from each point to the nearest of its candidate boxes ``(Q, K, 3)``."""
    gap = np.maximum(np.abs(points[:, None, :] - centres) - half, 0.0)
    out: FloatArray = np.sqrt((gap * gap).sum(axis=-1)).min(axis=1)
    return out


def _nearest_box(points: FloatArray, centres: FloatArray, half: FloatArray) -> FloatArray:
    if not len(centres):
        return np.full(len(points), np.inf)
    # scipy's k-d tree is imported only when distances are asked for.
    from scipy.spatial import cKDTree

    k = min(NEIGHBOURS, len(centres))
    _, near = cKDTree(centres).query(points, k=k)
    near = np.asarray(near).reshape(len(points), k)
    return _box_distance(points, centres[near], half)


def signed_distance(wmap: WorkspaceMap, points: FloatArray) -> FloatArray:
    """Signed distance ``(Q,)`` [m] of world points ``(Q, 3)`` from the map's envelope.

    For a planar map, a point off its plane is outside: its distance combines the gap to
    the plane with the in-plane distance of its projection (0 when that is reached).
    """
    p = np.array(np.atleast_2d(np.asarray(points, dtype=float)))
    g = wmap.grid
    flat = np.array(g.flat)
    plane = g.lower() + 0.5 * g.voxel
    off = np.sqrt((np.where(flat, p - plane, 0.0) ** 2).sum(axis=-1))
    p[:, flat] = plane[flat]
    ijk, inbox = g.cells(p)
    inside = inbox & wmap.reachable.ravel()[g.flat_index(ijk)]
    half = g.half_sizes
    out = np.empty(len(p))
    env = g.centres(np.flatnonzero(wmap.envelope.ravel()))
    if (~inside).any():
        out[~inside] = _nearest_box(p[~inside], env, half)
    if inside.any():
        out[inside] = -_nearest_box(p[inside], _shell(wmap), half)
    away = off > 1e-9
    out[away] = np.hypot(np.maximum(out[away], 0.0), off[away])
    return out
