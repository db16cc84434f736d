"""A workspace map: which voxels a mechanism reaches, with how many IK branches and how
dexterously; its envelope, its summary, and the distance of any point from its envelope.

A map is built by :func:`kinsim.workspace.build.workspace_map`; this module holds the result
and what is read from it. Arrays are ``Grid.shape`` voxel arrays in C order, read-only.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property
from typing import Any

import numpy as np

from kinsim.model.transforms import FloatArray
from kinsim.workspace.grid import Grid

# Set bits of every uint16 (a branch mask holds at most 16 branches).
_POPCOUNT = np.array([bin(i).count("1") for i in range(1 << 16)], dtype=np.uint8)
_POPCOUNT.setflags(write=False)
SPARSE = 3
"""A reached voxel with fewer samples than this is sparse (its branch count is likely low)."""
BRANCH_COUNTS = (1, 2, 4, 8)
"""Branch counts the summary always states a fraction for (the lecture's 1, 2, 4, 8)."""


def popcount(mask: np.ndarray) -> np.ndarray:
    """Number of set bits of each element of a uint16 array (branches in a mask)."""
    out: np.ndarray = _POPCOUNT[np.asarray(mask, dtype=np.uint16)]
    return out


def _readonly(a: np.ndarray) -> np.ndarray:
    a.setflags(write=False)
    return a


@dataclass(frozen=True, eq=False)
class Oriented:
    """The orientation-aware part of a map: IK at voxel centres with given orientations.

    Attributes:
        mode: ``"given"`` (one tool orientation) or ``"dexterous"`` (every orientation of a
            sampled set).
        rotations: ``(K, 3, 3)`` world tool orientations tried (planar mechanisms: about the
            plane's normal).
        reached: Voxel array (uint16): how many of the ``K`` orientations IK reaches at the
            voxel's centre within the limits (0 where the centre was not tried).
        branch_mask: Voxel array (uint16): the branches that reach the centre with the given
            orientation (``"given"`` mode with a closed form), else None.
        method: How IK was solved (e.g. ``"closed-form:spherical_wrist_parallel"``).
    """

    mode: str
    rotations: FloatArray
    reached: np.ndarray
    branch_mask: np.ndarray | None
    method: str

    def __post_init__(self) -> None:
        for a in (self.rotations, self.reached, self.branch_mask):
            if a is not None:
                _readonly(a)

    def shown(self) -> np.ndarray:
        """Voxel array a picture shows: the branches reaching the centre with the given
        orientation (``"given"`` with a closed form), else the orientations reached."""
        if self.mode == "given" and self.branch_mask is not None:
            return popcount(self.branch_mask)
        return self.reached

    @property
    def complete(self) -> np.ndarray:
        """Voxel mask: every orientation tried is reached (the given one, or all of the set)."""
        out: np.ndarray = self.reached == self.rotations.shape[0]
        return out


@dataclass(frozen=True, eq=False)
class WorkspaceMap:
    """Where a mechanism reaches (see the module docstring).

    Attributes:
        robot: Mechanism name.
        kind: ``"serial"``, ``"fivebar"`` or ``"quadruped"``.
        grid: The voxel grid (world frame).
        method: ``"joint-space sampling"`` (serial arms) or ``"IK at every voxel centre"``.
        samples: Joint configurations drawn (or IK evaluations made).
        seed: Random seed of the samples.
        frame0: ``(3,)`` world position distances are measured from (a serial arm's frame
            0, a linkage's origin) [m].
        hits: Voxel array (int64): samples (or reaching evaluations) per voxel.
        branch_labels: Labels of the IK branches counted (empty when IK is numeric).
        branch_method: Where the branches come from (``""`` when they are not counted).
        branch_mask: Voxel array (uint16): the branches seen in each voxel, or None.
        manipulability: Voxel array: the best measure found in each voxel (NaN where not
            reached).
        measure_name: What ``manipulability`` measures.
        max_reach: Largest distance from ``frame0`` of any reached point [m].
        min_reach: Smallest such distance [m].
        escaped: Samples that fell outside the grid (0 unless the reach bound is wrong).
        oriented: The orientation-aware part, or None.
        seconds: Wall time spent building the map [s].
    """

    robot: str
    kind: str
    grid: Grid
    method: str
    samples: int
    seed: int
    frame0: FloatArray
    hits: np.ndarray
    branch_labels: tuple[str, ...]
    branch_method: str
    branch_mask: np.ndarray | None
    manipulability: FloatArray
    measure_name: str
    max_reach: float
    min_reach: float
    escaped: int = 0
    oriented: Oriented | None = None
    seconds: float = 0.0

    def __post_init__(self) -> None:
        for name in ("frame0", "hits", "branch_mask", "manipulability"):
            value = getattr(self, name)
            if value is not None:
                _readonly(value)

    # Derived voxel arrays, computed once (cached_property writes the instance's __dict__,
    # which a frozen dataclass allows) and read-only like the rest.

    @cached_property
    def reachable(self) -> np.ndarray:
        """Voxel mask: reached by at least one sample (or its centre by IK)."""
        return _readonly(self.hits > 0)

    @cached_property
    def branch_count(self) -> np.ndarray | None:
        """Voxel array (uint8): distinct IK branches reaching each voxel, or None."""
        return None if self.branch_mask is None else _readonly(popcount(self.branch_mask))

    @cached_property
    def envelope(self) -> np.ndarray:
        """Voxel mask: reachable voxels with an unreachable face neighbour (or on the box)."""
        inside = self.reachable
        border = np.zeros_like(inside)
        for axis in range(3):
            if not self.grid.flat[axis]:
                border |= face_missing(inside, axis, 1) | face_missing(inside, axis, -1)
        return _readonly(inside & border)

    @property
    def measure(self) -> float:
        """Reachable volume [m^3] (area [m^2] for a planar map): voxels reached times the
        voxel's volume, so boundary voxels count whole (an upper estimate)."""
        return int(self.reachable.sum()) * self.grid.cell_measure

    def pinholes(self) -> int:
        """Unreached voxels whose every face neighbour is reached: most likely voxels the
        samples missed (more samples fill them), not holes of the workspace."""
        inside = self.reachable
        surrounded = ~inside
        for axis in range(3):
            if self.grid.flat[axis]:
                continue
            surrounded &= ~face_missing(inside, axis, 1) & ~face_missing(inside, axis, -1)
        return int(surrounded.sum())

    def summary(self) -> dict[str, Any]:
        """The figures of the map (SI units), JSON-ready."""
        g = self.grid
        reach = self.reachable
        n_reach = int(reach.sum())
        unit = "m^3" if g.dimension == 3 else "m^2"
        out: dict[str, Any] = {
            "robot": self.robot,
            "kind": self.kind,
            "method": self.method,
            "samples": self.samples,
            "seed": self.seed,
            "dimension": g.dimension,
            "voxel_m": g.voxel,
            "grid": list(g.shape),
            "reachable_voxels": n_reach,
            "measure_unit": unit,
            ("volume_m3" if g.dimension == 3 else "area_m2"): self.measure,
            "max_reach_m": self.max_reach,
            "min_reach_m": self.min_reach,
            "frame0_m": [float(v) for v in self.frame0],
            "envelope_voxels": int(self.envelope.sum()),
            "pinholes": self.pinholes(),
            "median_hits": float(np.median(self.hits[reach])) if n_reach else 0.0,
            "sparse_fraction": float((self.hits[reach] < SPARSE).mean()) if n_reach else 0.0,
            "escaped_samples": self.escaped,
            "measure_name": self.measure_name,
            "best_measure": _finite_max(self.manipulability),
            "branch_method": self.branch_method,
            "branch_labels": list(self.branch_labels),
            "branch_fractions": None,
            "seconds": self.seconds,
        }
        counts = self.branch_count
        if counts is not None and n_reach:
            out["branch_fractions"] = fractions(counts[reach], len(self.branch_labels))
        if self.oriented is not None:
            out["oriented"] = self._oriented_summary(self.oriented, n_reach)
        return out

    def _oriented_summary(self, o: Oriented, n_reach: int) -> dict[str, Any]:
        complete = o.complete & (o.reached > 0)
        n = int(complete.sum())
        part: dict[str, Any] = {
            "mode": o.mode,
            "orientations": int(o.rotations.shape[0]),
            "method": o.method,
            "voxels": n,
            ("volume_m3" if self.grid.dimension == 3 else "area_m2"): n * self.grid.cell_measure,
            "fraction_of_reachable": n / n_reach if n_reach else 0.0,
            "branch_fractions": None,
        }
        if o.branch_mask is not None and n:
            counts = popcount(o.branch_mask)[complete]
            part["branch_fractions"] = fractions(counts, len(self.branch_labels))
        return part


def fractions(counts: np.ndarray, k: int) -> dict[str, float]:
    """Fraction of voxels with each branch count 1..k (always 1, 2, 4, 8 up to k)."""
    total = max(int(counts.size), 1)
    hist = np.bincount(counts.astype(np.int64), minlength=k + 1)
    shown = sorted({c for c in BRANCH_COUNTS if c <= k} | {c for c in range(1, k + 1) if hist[c]})
    return {str(c): float(hist[c]) / total for c in shown}


def _finite_max(a: FloatArray) -> float:
    finite = a[np.isfinite(a)]
    return float(finite.max()) if finite.size else math.nan


def face_missing(inside: np.ndarray, axis: int, step: int) -> np.ndarray:
    """Mask of voxels whose neighbour at ``step`` along ``axis`` is not inside (or beyond
    the box)."""
    out = np.ones_like(inside)
    src = [slice(None)] * 3
    dst = [slice(None)] * 3
    if step > 0:
        dst[axis], src[axis] = slice(0, -1), slice(1, None)
    else:
        dst[axis], src[axis] = slice(1, None), slice(0, -1)
    out[tuple(dst)] = ~inside[tuple(src)]
    return out
