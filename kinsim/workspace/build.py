"""Build the workspace map of any mechanism: every argument checked, then the right engine.

Serial arms are mapped by joint-space sampling (:mod:`kinsim.workspace.serial`), closed
chains by IK at every voxel centre (:mod:`kinsim.workspace.linkage`); the
orientation-aware part is added by IK at voxel centres (:mod:`kinsim.workspace.oriented`).
"""

from __future__ import annotations

import time
import weakref
from collections.abc import Sequence
from dataclasses import replace

import numpy as np

from kinsim.errors import ParameterError
from kinsim.ik.closed import closed_form
from kinsim.ik.robot import Robot
from kinsim.model.bounds import MAX_ORIENTATIONS, MAX_SEED, MAX_TWIST, MAX_WORKSPACE_SAMPLES
from kinsim.model.fivebar import FiveBar
from kinsim.model.mechanism import Mechanism
from kinsim.model.quadruped import Quadruped
from kinsim.model.transforms import FloatArray, rpy_to_matrix
from kinsim.workspace.grid import Grid, check_voxel
from kinsim.workspace.linkage import body_angles, linkage_grid, linkage_map, oriented_linkage
from kinsim.workspace.map import WorkspaceMap
from kinsim.workspace.oriented import oriented_serial, plane_turns, random_rotations
from kinsim.workspace.serial import Progress, serial_grid, serial_map

DEFAULT_SAMPLES = 4_000_000
"""Joint-space samples of a serial arm's map by default."""
DEFAULT_LINKAGE_SAMPLES = 250_000
"""IK evaluations (voxel centres times body angles) of a closed chain's map by default."""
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
            :data:`DEFAULT_SAMPLES`), or IK evaluations, voxel centres times body angles,
            that size the grid (closed chains; default :data:`DEFAULT_LINKAGE_SAMPLES`;
            give this or ``voxel``).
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
    if isinstance(mech, FiveBar) and (orientation is not None or orientations is not None):
        raise ParameterError(
            "orientation", f"{mech.name} moves a point (its end point E): it has no orientation"
        )
    angles = None
    if orientation is not None:
        angles = _angles(orientation, 1 if isinstance(mech, Quadruped) else 3, "orientation")
    oriented = angles is not None or orientations is not None
    if isinstance(mech, Robot) and oriented and closed_form(mech) is None:
        raise ParameterError(
            "orientation",
            f"an orientation-aware map needs a closed-form IK, and {mech.name}'s is numeric",
        )
    if isinstance(mech, Robot):
        n = DEFAULT_SAMPLES if samples is None else samples
        wmap = serial_map(mech, n, seed, serial_grid(mech, n, seed, voxel), progress)
        if angles is not None or orientations is not None:
            rot, mode = _serial_rotations(mech, wmap, angles, orientations, seed)
            wmap = replace(wmap, oriented=oriented_serial(mech, wmap, rot, mode))
    elif isinstance(mech, FiveBar | Quadruped):
        if samples is not None and voxel is not None:
            raise ParameterError(
                "samples",
                f"{mech.name}'s map solves IK at every voxel centre: give the number of "
                "samples or the voxel, not both",
            )
        grid = linkage_grid(mech, DEFAULT_LINKAGE_SAMPLES if samples is None else samples, voxel)
        wmap = linkage_map(mech, grid)
        if isinstance(mech, Quadruped) and (angles is not None or orientations is not None):
            if angles is not None:
                phis, mode = angles, "given"
            else:
                phis, mode = body_angles(orientations or DEFAULT_ORIENTATIONS), "dexterous"
            wmap = replace(wmap, oriented=oriented_linkage(mech, wmap, phis, mode))
    else:
        raise ParameterError("mechanism", f"no workspace map for a {type(mech).__name__}")
    return replace(wmap, seconds=time.perf_counter() - start)


def planned_grid(
    mech: Mechanism, samples: int | None = None, seed: int = 0, voxel: float | None = None
) -> Grid:
    """The grid :func:`workspace_map` would fill with these arguments (no sampling; for
    checks before the work, such as whether a section's plane cuts it)."""
    if isinstance(mech, Robot):
        n = DEFAULT_SAMPLES if samples is None else samples
        return serial_grid(mech, n, seed, voxel)
    return linkage_grid(mech, DEFAULT_LINKAGE_SAMPLES if samples is None else samples, voxel)


def _serial_rotations(
    robot: Robot,
    wmap: WorkspaceMap,
    rpy: FloatArray | None,
    orientations: int | None,
    seed: int,
) -> tuple[FloatArray, str]:
    if rpy is not None:
        return rpy_to_matrix(rpy)[None], "given"
    count = orientations or DEFAULT_ORIENTATIONS
    if any(wmap.grid.flat):
        home = robot.fk(robot.home_config())[:3, :3]
        return plane_turns(wmap, home, count), "dexterous"
    return random_rotations(count, seed), "dexterous"


_CACHE: weakref.WeakKeyDictionary[object, WorkspaceMap] = weakref.WeakKeyDictionary()
SCENARIO_SAMPLES = 1_000_000
"""Samples of the map a scenario run measures a serial arm's path against."""


def default_map(mech: Mechanism) -> WorkspaceMap:
    """The map of ``mech`` with seed 0 and :data:`SCENARIO_SAMPLES` (a closed chain: its
    default), built once per mechanism object (what scenario runs compare paths with)."""
    if mech not in _CACHE:
        samples = SCENARIO_SAMPLES if isinstance(mech, Robot) else None
        _CACHE[mech] = workspace_map(mech, samples=samples, seed=0)
    return _CACHE[mech]
