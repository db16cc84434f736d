"""The workspace map of a closed chain: its IK (the lecture's steps) at every voxel centre.

A closed chain's joint space is not a box one can sample (the loop must close), but its IK
is cheap and exact: so its map evaluates IK at the centre of every voxel of its plane, as
parallel-robot workspaces are usually computed. A voxel is reached when some working mode
is admissible at its centre (for the five-bar: in the assembly mode the model is built
in); its branches are those modes, its measure the mechanism's
:meth:`~kinsim.model.mechanism.Mechanism.singularity` (best over the admissible modes).

* **five-bar**: the end point ``E`` in the lecture's plane (world x-z); the box is the disc
  ``|E| <= l1 + l2`` of step 1.
* **quadruped** (the body workspace): the body origin ``(x_B, y_B)`` in the lecture's plane,
  reached when some body angle of a set of :data:`BODY_ANGLES` evenly spaced angles puts
  both hips within reach of their feet; a given body angle (or a set that must all be
  reached) is the orientation-aware map. The box: every hip within ``thigh + shank`` of
  its foot.
"""

from __future__ import annotations

import math
import time

import numpy as np

from kinsim.model.fivebar import FiveBar
from kinsim.model.mechanism import Mechanism, planar_poses
from kinsim.model.quadruped import Quadruped
from kinsim.model.transforms import FloatArray
from kinsim.workspace.grid import Grid, auto_voxel, grid_for
from kinsim.workspace.map import Oriented, WorkspaceMap
from kinsim.workspace.oriented import tried_voxels

BODY_ANGLES = 72
"""Body angles (every 5 deg) tried per voxel of a quadruped's reachable map."""
CHUNK = 1 << 15
"""Voxel centres solved at a time."""


def body_angles(count: int) -> FloatArray:
    """``count`` body angles [rad] evenly spaced over ``[-pi, pi)``."""
    return -math.pi + 2.0 * math.pi * np.arange(count) / count


def linkage_box(mech: Mechanism) -> tuple[FloatArray, FloatArray, np.ndarray]:
    """The world box ``(lower, upper)`` [m] holding every reachable point, and its flat axis."""
    if isinstance(mech, FiveBar):
        r = mech.l1 + mech.l2
        lo_t, hi_t = np.array([-r, -r]), np.array([r, r])
    elif isinstance(mech, Quadruped):
        boxes = []
        for leg in (mech.rear, mech.front):
            r = math.hypot(*leg.hip) + leg.thigh + leg.shank
            boxes.append((np.array(leg.foot) - r, np.array(leg.foot) + r))
        lo_t = np.maximum(boxes[0][0], boxes[1][0])
        hi_t = np.minimum(boxes[0][1], boxes[1][1])
        hi_t = np.maximum(hi_t, lo_t)  # feet too far apart: an empty map on a tiny box
    else:
        raise TypeError(f"no workspace box for {type(mech).__name__}")
    frame = mech.task_frame
    corners = np.array([[x, y, 0.0] for x in (lo_t[0], hi_t[0]) for y in (lo_t[1], hi_t[1])])
    world = corners @ frame[:3, :3].T + frame[:3, 3]
    lower, upper = world.min(axis=0), world.max(axis=0)
    flat = np.abs(frame[:3, :3] @ np.array([0.0, 0.0, 1.0])) > 1.0 - 1e-12
    return lower, upper, flat


def angles_per_voxel(mech: Mechanism) -> int:
    """IK evaluations per voxel of the reachable map (the body angles of a quadruped)."""
    return BODY_ANGLES if isinstance(mech, Quadruped) else 1


def linkage_grid(mech: Mechanism, samples: int | None, voxel: float | None) -> Grid:
    """The grid: from ``voxel``, else about ``samples`` IK evaluations in all."""
    lower, upper, flat = linkage_box(mech)
    if voxel is None:
        cells = max(1, (samples or 1) // angles_per_voxel(mech))
        voxel = auto_voxel(lower, upper, flat, cells)
    return grid_for(lower, upper, voxel, flat)


def _solve(
    mech: Mechanism, centres: FloatArray, phi: float | None
) -> tuple[np.ndarray, FloatArray, np.ndarray]:
    """Admissible modes ``(M, K)``, best measure ``(M,)`` (NaN: none), task points ``(M, 2)``."""
    task = (centres - mech.task_frame[:3, 3]) @ mech.task_frame[:3, :3]
    xy = task[:, :2]
    poses = planar_poses(xy, None if phi is None else np.full(len(xy), phi))
    sol = mech.solve_path(poses, mech.home_config())
    measure = np.full(sol.valid.shape, np.nan)
    mi, ki = np.nonzero(sol.valid)
    if mi.size:
        measure[mi, ki] = mech.singularity(sol.q[mi, ki])
    best = np.fmax.reduce(measure, axis=1)  # NaN where no mode is admissible
    return sol.valid, best, xy


def linkage_map(mech: Mechanism, grid: Grid, angles: FloatArray | None = None) -> WorkspaceMap:
    """IK at every voxel centre of ``grid`` (quadruped: over the body ``angles`` [rad],
    default :data:`BODY_ANGLES` evenly spaced)."""
    start = time.perf_counter()
    quad = isinstance(mech, Quadruped)
    phis: list[float | None] = (
        [float(a) for a in (body_angles(BODY_ANGLES) if angles is None else angles)]
        if quad
        else [None]
    )
    labels = tuple(mech.branch_labels)
    hits = np.zeros(grid.size, dtype=np.int64)
    mask = np.zeros(grid.size, dtype=np.uint16)
    best = np.full(grid.size, np.nan)
    bits = (1 << np.arange(len(labels))).astype(np.uint16)
    far, near = 0.0, math.inf
    origin = mech.task_frame[:3, 3]
    for s in range(0, grid.size, CHUNK):
        idx = np.arange(s, min(grid.size, s + CHUNK))
        centres = grid.centres(idx)
        for phi in phis:
            valid, measure, _ = _solve(mech, centres, phi)
            reached = valid.any(axis=1)
            hits[idx] += reached
            mask[idx] |= (valid * bits).sum(axis=1, dtype=np.uint16)
            best[idx] = np.fmax(best[idx], measure)
        dist = np.linalg.norm(centres - origin, axis=1)[hits[idx] > 0]
        if dist.size:
            far, near = max(far, float(dist.max())), min(near, float(dist.min()))
    return WorkspaceMap(
        robot=mech.name,
        kind=mech.kind,
        grid=grid,
        method="IK at every voxel centre",
        samples=grid.size * len(phis),
        seed=0,
        frame0=np.array(origin, dtype=float),
        hits=hits.reshape(grid.shape),
        branch_labels=labels,
        branch_method=f"{mech.kind} working modes",
        branch_mask=mask.reshape(grid.shape),
        manipulability=best.reshape(grid.shape),
        measure_name=_measure_name(mech),
        max_reach=far,
        min_reach=near if math.isfinite(near) else math.nan,
        seconds=time.perf_counter() - start,
    )


def _measure_name(mech: Mechanism) -> str:
    if isinstance(mech, FiveBar):
        return "|sin(t4 - t2)|: the couplers' transmission at A"
    return "|sin(theta_2) sin(theta_4)|: 0 with a leg straight"


def body_orientations(mech: Quadruped, phis: FloatArray) -> FloatArray:
    """World rotations ``(K, 3, 3)`` of body angles ``phis`` [rad] (about the plane's normal)."""
    local = planar_poses(np.zeros((len(phis), 2)), phis)[:, :3, :3]
    out: FloatArray = mech.task_frame[:3, :3] @ local
    return out


def oriented_linkage(mech: Quadruped, wmap: WorkspaceMap, phis: FloatArray, mode: str) -> Oriented:
    """How many of the body angles ``phis`` [rad] reach each tried voxel's centre (the
    reachable voxels and their face neighbours), and with which knee branches (one angle)."""
    idx = tried_voxels(wmap)
    reached = np.zeros(wmap.grid.size, dtype=np.uint16)
    mask = np.zeros(wmap.grid.size, dtype=np.uint16) if mode == "given" else None
    bits = (1 << np.arange(len(wmap.branch_labels))).astype(np.uint16)
    for s in range(0, idx.size, CHUNK):
        part = idx[s : s + CHUNK]
        centres = wmap.grid.centres(part)
        for phi in phis:
            valid, _, _ = _solve(mech, centres, float(phi))
            reached[part] += valid.any(axis=1).astype(np.uint16)
            if mask is not None:
                mask[part] |= (valid * bits).sum(axis=1, dtype=np.uint16)
    shape = wmap.grid.shape
    return Oriented(
        mode=mode,
        rotations=body_orientations(mech, phis),
        reached=reached.reshape(shape),
        branch_mask=None if mask is None else mask.reshape(shape),
        method="quadruped IK (the lecture's steps)",
    )
