"""The orientation-aware map of a serial arm: IK at voxel centres with given orientations.

Sampling joint space never hits one exact tool orientation, so the orientation-aware map
asks the closed-form IK (verified by FK, wrapped, filtered by the limits:
:func:`kinsim.ik.solve.solve_batch`) at the centre of every voxel the position map reached
and of their face neighbours (a centre reachable with some orientation is reachable, so
nothing farther can be). Two modes:

* ``"given"``: one tool orientation; per voxel, whether IK reaches the centre with it and
  with which branches (the lecture's picture of where the elbow can flip);
* ``"dexterous"``: a set of orientations, all of which must be reached: the dexterous
  workspace. For a planar arm the set is evenly spaced turns about the plane's normal
  (its only rotations); otherwise seeded uniform random rotations.

Arms without a closed form are refused: a numeric solver that finds nothing proves
nothing.
"""

from __future__ import annotations

import math

import numpy as np

from kinsim.errors import ParameterError
from kinsim.ik.closed import closed_form
from kinsim.ik.robot import Robot
from kinsim.model.bounds import MAX_IK_SOLVES
from kinsim.model.transforms import FloatArray, rotation_exp
from kinsim.workspace.map import Oriented, WorkspaceMap

CHUNK = 1 << 14
"""IK targets solved at a time."""


def tried_voxels(wmap: WorkspaceMap) -> np.ndarray:
    """Flat indices of the reachable voxels and their face neighbours."""
    inside = wmap.reachable
    grown = inside.copy()
    for axis in range(3):
        if wmap.grid.flat[axis]:
            continue
        for step in (1, -1):
            grown |= np.roll(inside, step, axis=axis) & _not_wrapped(inside.shape, axis, step)
    return np.flatnonzero(grown.ravel())


def _not_wrapped(shape: tuple[int, ...], axis: int, step: int) -> np.ndarray:
    """Mask that drops the layer ``np.roll`` wrapped around."""
    keep = np.ones(shape, dtype=bool)
    edge = [slice(None)] * 3
    edge[axis] = slice(0, 1) if step > 0 else slice(-1, None)
    keep[tuple(edge)] = False
    return keep


def plane_turns(wmap: WorkspaceMap, home: FloatArray, count: int) -> FloatArray:
    """``count`` rotations ``(K, 3, 3)``: the home tool orientation turned evenly about the
    plane's normal (a planar map's flat axis)."""
    normal = np.array(wmap.grid.flat, dtype=float)
    angles = 2.0 * math.pi * np.arange(count) / count
    turns = rotation_exp(angles[:, None] * normal)
    out: FloatArray = turns @ home
    return out


def random_rotations(count: int, seed: int) -> FloatArray:
    """``count`` rotations ``(K, 3, 3)`` uniform on SO(3) (normalised Gaussian quaternions)."""
    rng = np.random.default_rng([seed, 2])
    quat = rng.normal(size=(count, 4))
    quat /= np.linalg.norm(quat, axis=1, keepdims=True)
    w, x, y, z = quat.T
    return np.stack(
        [
            np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], -1),
            np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], -1),
            np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], -1),
        ],
        axis=1,
    )


def check_solves(voxels: int, orientations: int) -> None:
    """Refuse more than :data:`MAX_IK_SOLVES` IK solves (voxels times orientations)."""
    if voxels * orientations > MAX_IK_SOLVES:
        raise ParameterError(
            "orientations",
            f"{voxels:,} voxels x {orientations:,} orientations = "
            f"{voxels * orientations:,} IK solves, more than the {MAX_IK_SOLVES:,} allowed: "
            "use fewer orientations or a larger voxel",
        )


def oriented_serial(robot: Robot, wmap: WorkspaceMap, rotations: FloatArray, mode: str) -> Oriented:
    """IK at the tried voxel centres with each of ``rotations`` ``(K, 3, 3)`` (see the module
    docstring).

    Raises:
        ParameterError: the arm has no closed-form IK, or the solves are too many.
    """
    form = closed_form(robot)
    if form is None:
        raise ParameterError(
            "orientation",
            f"an orientation-aware map needs a closed-form IK, and {robot.name}'s is numeric",
        )
    idx = tried_voxels(wmap)
    check_solves(idx.size, rotations.shape[0])
    reached = np.zeros(wmap.grid.size, dtype=np.uint16)
    mask = np.zeros(wmap.grid.size, dtype=np.uint16) if mode == "given" else None
    bits = (1 << np.arange(len(form.branches))).astype(np.uint16)
    targets = np.zeros((CHUNK, 4, 4))
    targets[:, 3, 3] = 1.0
    for s in range(0, idx.size, CHUNK):
        part = idx[s : s + CHUNK]
        t = targets[: part.size]
        t[:, :3, 3] = wmap.grid.centres(part)
        for rot in rotations:
            t[:, :3, :3] = rot
            valid = robot.ik_batch(t).valid
            reached[part] += valid.any(axis=1).astype(np.uint16)
            if mask is not None:
                mask[part] |= (valid * bits).sum(axis=1, dtype=np.uint16)
    shape = wmap.grid.shape
    return Oriented(
        mode=mode,
        rotations=rotations,
        reached=reached.reshape(shape),
        branch_mask=None if mask is None else mask.reshape(shape),
        method=form.method,
    )
