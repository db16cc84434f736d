"""The voxel grid of a workspace map: an axis-aligned box of cubic voxels in the world frame.

A map of a planar mechanism has one layer of voxels across its plane (a *flat* axis): its
measure is an area, and its voxels are squares. The grid is sized before any sample is
drawn (from a bound of the reach), checked against :data:`~kinsim.model.bounds.MAX_VOXELS`
and the memory the machine has free, and never grows.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from kinsim.errors import ParameterError
from kinsim.model.bounds import MAX_LENGTH, MAX_VOXELS, MIN_VOXEL
from kinsim.model.memory import available_bytes
from kinsim.model.transforms import FloatArray

BYTES_PER_VOXEL = 40
"""Memory [bytes] a map holds per voxel at its peak: samples, branch mask, best
manipulability, orientation counts, and the temporaries of the envelope."""
MEMORY_SHARE = 0.5
"""A map may plan to use at most this share of the memory available when it starts."""


@dataclass(frozen=True)
class Grid:
    """Voxels ``(i, j, k)`` with centres ``origin + (i + 1/2, j + 1/2, k + 1/2) voxel``.

    Attributes:
        origin: World corner of voxel ``(0, 0, 0)`` [m].
        voxel: Edge of a voxel [m].
        shape: Voxels along world x, y, z.
        flat: Axes across a planar mechanism's plane (one layer; no extent).
    """

    origin: tuple[float, float, float]
    voxel: float
    shape: tuple[int, int, int]
    flat: tuple[bool, bool, bool] = (False, False, False)

    @property
    def size(self) -> int:
        """Number of voxels."""
        return self.shape[0] * self.shape[1] * self.shape[2]

    @property
    def dimension(self) -> int:
        """2 for a planar map, 3 otherwise."""
        return 3 - sum(self.flat)

    @property
    def cell_measure(self) -> float:
        """Volume [m^3] (area [m^2] for a planar map) of one voxel."""
        return float(self.voxel**self.dimension)

    @property
    def half_sizes(self) -> FloatArray:
        """``(3,)`` half extents of a voxel [m]; 0 across a flat axis."""
        return np.where(self.flat, 0.0, 0.5 * self.voxel)

    def lower(self) -> FloatArray:
        """``(3,)`` world corner of the box [m]."""
        return np.array(self.origin)

    def upper(self) -> FloatArray:
        """``(3,)`` opposite world corner of the box [m]."""
        return np.array(self.origin) + self.voxel * np.array(self.shape)

    def cells(self, points: FloatArray) -> tuple[np.ndarray, np.ndarray]:
        """Voxel indices ``(N, 3)`` of world points ``(N, 3)`` and an ``(N,)`` mask of those
        inside the box (indices of the others are clipped)."""
        rel = (np.asarray(points, dtype=float) - self.origin) / self.voxel
        ijk = np.floor(rel).astype(np.int64)
        # A point on the far face of the box (a sample at the exact bound) counts as inside.
        hi = np.array(self.shape) - 1
        edge = (ijk == hi + 1) & (rel <= hi + 1 + 1e-9)
        ijk[edge] = np.broadcast_to(hi, ijk.shape)[edge]
        inside = np.all((ijk >= 0) & (ijk <= hi), axis=-1)
        return np.clip(ijk, 0, hi), inside

    def flat_index(self, ijk: np.ndarray) -> np.ndarray:
        """Flat (C-order) indices ``(N,)`` of voxel indices ``(N, 3)``."""
        return np.ravel_multi_index(tuple(np.asarray(ijk).T), self.shape)

    def centres(self, flat: np.ndarray) -> FloatArray:
        """World centres ``(N, 3)`` [m] of flat voxel indices ``(N,)``."""
        ijk = np.stack(np.unravel_index(np.asarray(flat), self.shape), axis=-1)
        return np.array(self.origin) + (ijk + 0.5) * self.voxel


def available_voxels() -> int:
    """Most voxels a map may allocate now: :data:`MAX_VOXELS`, or fewer when memory is short."""
    free = available_bytes() * MEMORY_SHARE / BYTES_PER_VOXEL
    return int(min(MAX_VOXELS, free))


def grid_for(lower: FloatArray, upper: FloatArray, voxel: float, flat: np.ndarray) -> Grid:
    """The grid covering the box ``[lower, upper]`` [m] with cubic voxels of edge ``voxel``.

    Non-flat axes get ``ceil(extent / voxel)`` voxels centred on the box; a flat axis gets
    one voxel centred on ``lower`` (= ``upper``) there.

    Raises:
        ParameterError: the voxel is out of range, or the grid would hold more voxels than
            :data:`MAX_VOXELS` or than the free memory takes (the message says which voxel
            would fit).
    """
    check_voxel(voxel)
    lo, hi = np.asarray(lower, dtype=float), np.asarray(upper, dtype=float)
    counts = []
    origin = []
    for axis in range(3):
        if flat[axis]:
            counts.append(1)
            origin.append(float(lo[axis]) - 0.5 * voxel)
            continue
        extent = float(hi[axis] - lo[axis])
        n = max(1, math.ceil(extent / voxel - 1e-9))
        counts.append(n)
        origin.append(0.5 * float(lo[axis] + hi[axis]) - 0.5 * n * voxel)
    total = math.prod(counts)
    limit = available_voxels()
    if total > limit:
        extents = [float(hi[a] - lo[a]) for a in range(3) if not flat[a]]
        fits = (math.prod(extents) / limit) ** (1.0 / len(extents)) * 1.01
        shape = " x ".join(str(c) for c in counts)
        why = (
            f"the most is {MAX_VOXELS:,}"
            if limit == MAX_VOXELS
            else f"{limit:,} fit in the memory free now"
        )
        raise ParameterError(
            "voxel",
            f"a voxel of {voxel:g} m gives a grid of {shape} = {total:,} voxels "
            f"(~{total * BYTES_PER_VOXEL / 1e9:.2g} GB), and {why}: use a voxel of at "
            f"least {fits:.3g} m",
        )
    return Grid(
        (origin[0], origin[1], origin[2]),
        float(voxel),
        (counts[0], counts[1], counts[2]),
        (bool(flat[0]), bool(flat[1]), bool(flat[2])),
    )


def check_voxel(voxel: float) -> None:
    """Refuse a voxel edge that is not a finite length in ``[MIN_VOXEL, MAX_LENGTH]`` m."""
    if not (isinstance(voxel, int | float) and math.isfinite(voxel)):
        raise ParameterError("voxel", f"expected a finite length [m], got {voxel!r}")
    if not MIN_VOXEL <= voxel <= MAX_LENGTH:
        raise ParameterError(
            "voxel", f"expected a voxel edge in [{MIN_VOXEL:g}, {MAX_LENGTH:g}] m, got {voxel:g}"
        )


def auto_voxel(lower: FloatArray, upper: FloatArray, flat: np.ndarray, points: int) -> float:
    """A voxel edge [m] giving about ``points`` voxels over the box (at least
    :data:`MIN_VOXEL`, and within :data:`MAX_VOXELS`)."""
    extents = [float(upper[a] - lower[a]) for a in range(3) if not flat[a]]
    if not extents:
        return MIN_VOXEL
    measure = math.prod(max(e, MIN_VOXEL) for e in extents)
    wanted = min(max(points, 1), int(0.9 * available_voxels()))
    voxel = (measure / wanted) ** (1.0 / len(extents))
    # Round up to 3 significant digits so the printed voxel is the one used.
    digits = 2 - math.floor(math.log10(voxel))
    voxel = math.ceil(voxel * 10**digits) / 10**digits
    return max(voxel, MIN_VOXEL)
