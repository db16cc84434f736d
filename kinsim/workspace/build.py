"""Build the workspace map of any mechanism: every argument checked, then its kind's mapper.

Serial arms are mapped by joint-space sampling (:mod:`kinsim.workspace.serial`), closed
chains by IK at every voxel centre (:mod:`kinsim.workspace.linkage`); the
orientation-aware part is added by IK at voxel centres (:mod:`kinsim.workspace.oriented`).
Which is which, :func:`kinsim.workspace.kinds.mapper_for` says.
"""

from __future__ import annotations

import time
import weakref
from collections.abc import Sequence
from dataclasses import replace

import numpy as np

from kinsim.errors import ParameterError
from kinsim.model.bounds import MAX_ORIENTATIONS, MAX_SEED, MAX_TWIST, MAX_WORKSPACE_SAMPLES
from kinsim.model.mechanism import Mechanism
from kinsim.model.transforms import FloatArray
from kinsim.workspace.grid import Grid, check_voxel
from kinsim.workspace.kinds import mapper_for
from kinsim.workspace.map import WorkspaceMap
from kinsim.workspace.serial import Progress
from kinsim.workspace.stored import map_file, stored_map

DEFAULT_ORIENTATIONS = 24
"""Orientations of a dexterous map by default."""

Orientation = float | Sequence[float]
"""A tool orientation: roll, pitch, yaw [rad] (serial arms), or a body angle [rad] (a
quadruped)."""


def _count(value: object, what: str, lo: int, hi: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int | np.integer):
        raise ParameterError(what, f"expected an integer in [{lo:,}, {hi:,}], got {value!r}")
    if not lo <= int(value) <= hi:
        raise ParameterError(what, f"expected an integer in [{lo:,}, {hi:,}], got {int(value):,}")
    return int(value)


def _angles(value: Orientation, n: int, what: str) -> FloatArray:
    a = np.atleast_1d(np.asarray(value, dtype=float))
    if a.shape != (n,):
        kind = "one body angle" if n == 1 else "roll, pitch, yaw"
        raise ParameterError(what, f"expected {kind} [rad], got shape {a.shape}")
    if not np.all(np.isfinite(a)) or np.any(np.abs(a) > MAX_TWIST):
        raise ParameterError(what, f"expected finite angles within +-{MAX_TWIST:.6g} rad")
    return a


def workspace_map(
    mech: Mechanism,
    *,
    samples: int | None = None,
    seed: int = 0,
    voxel: float | None = None,
    orientation: Orientation | None = None,
    orientations: int | None = None,
    progress: Progress | None = None,
) -> WorkspaceMap:
    """The workspace map of ``mech`` (see :mod:`kinsim.workspace`).

    Args:
        mech: A serial robot or a closed chain.
        samples: Joint configurations drawn (serial arms; default
            :data:`kinsim.workspace.serial.DEFAULT_SAMPLES`), or IK evaluations, voxel
            centres times body angles, that size the grid (closed chains; default
            :data:`kinsim.workspace.linkage.DEFAULT_SAMPLES`; give this or ``voxel``).
        seed: Random seed of the samples.
        voxel: Voxel edge [m]; default: about 20 samples per voxel of the box (serial), or
            from ``samples`` (closed chains).
        orientation: Also map the voxels reachable with this tool orientation (roll,
            pitch, yaw [rad]; a quadruped's body angle [rad]), with their branches.
        orientations: Also map the dexterous workspace: voxels reachable with every one of
            this many orientations.
        progress: Called with ``(done, total)`` samples after each chunk (serial arms).

    Raises:
        ParameterError: an argument is out of range or does not apply to the mechanism.
    """
    start = time.perf_counter()
    seed = _count(seed, "seed", 0, MAX_SEED)
    if samples is not None:
        samples = _count(samples, "samples", 1, MAX_WORKSPACE_SAMPLES)
    if voxel is not None:
        check_voxel(voxel)
    if orientation is not None and orientations is not None:
        raise ParameterError("orientation", "give one orientation or a number of them, not both")
    if orientations is not None:
        orientations = _count(orientations, "orientations", 1, MAX_ORIENTATIONS)
    mapper = mapper_for(mech)
    oriented = orientation is not None or orientations is not None
    if oriented and mapper.orientation_size == 0:
        raise ParameterError("orientation", mapper.orientation_problem())
    angles = None
    if orientation is not None:
        angles = _angles(orientation, mapper.orientation_size, "orientation")
    if oriented and (problem := mapper.orientation_problem()):
        raise ParameterError("orientation", problem)
    mapper.check_sizes(samples, voxel)
    wmap = mapper.reach(mapper.grid(samples, seed, voxel), samples, seed, progress)
    if oriented:
        count = orientations or DEFAULT_ORIENTATIONS
        wmap = replace(wmap, oriented=mapper.oriented(wmap, angles, count, seed))
    return replace(wmap, seconds=time.perf_counter() - start)


def planned_grid(
    mech: Mechanism, samples: int | None = None, seed: int = 0, voxel: float | None = None
) -> Grid:
    """The grid :func:`workspace_map` would fill with these arguments (no sampling; for
    checks before the work, such as whether a section's plane cuts it)."""
    return mapper_for(mech).grid(samples, seed, voxel)


_CACHE: weakref.WeakKeyDictionary[object, WorkspaceMap] = weakref.WeakKeyDictionary()


def default_map(mech: Mechanism) -> WorkspaceMap:
    """The map of ``mech`` with seed 0 and its kind's scenario samples (a serial arm:
    :data:`kinsim.workspace.serial.SCENARIO_SAMPLES`; a closed chain: its default), built
    once per mechanism object (what scenario runs compare paths with), and kept on disk
    for the next process (:mod:`kinsim.workspace.stored`)."""
    if mech not in _CACHE:
        samples, seed = _default_sampling(mech)
        _CACHE[mech] = stored_map(
            mech, samples, seed, lambda: workspace_map(mech, samples=samples, seed=seed)
        )
    return _CACHE[mech]


def default_map_kept(mech: Mechanism) -> bool:
    """Whether :func:`default_map` of ``mech`` would be read, not built: made in this
    process already, or kept on disk."""
    if mech in _CACHE:
        return True
    path = map_file(mech, *_default_sampling(mech))
    return path is not None and path.is_file()


def _default_sampling(mech: Mechanism) -> tuple[int | None, int]:
    """The samples and seed of :func:`default_map` of ``mech``."""
    return mapper_for(mech).scenario_samples, 0
