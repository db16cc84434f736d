"""The workspace map of a serial arm: joint configurations drawn uniformly within the
limits, their tool positions by batched FK, binned into voxels.

Samples are streamed in chunks of :data:`CHUNK` configurations, so memory holds the grid
and one chunk whatever the sample count. Per chunk: uniform joint values (one seeded
generator, drawn in order: the map does not depend on the chunk size), tool positions and
Yoshikawa's manipulability (the compiled kernel of :mod:`kinsim.model.fastfk`, else the
numpy kernel and an SVD), the closed-form branch of each sample
(:mod:`kinsim.workspace.branches`), then per voxel: the sample count, the branches seen
and the best manipulability.

The grid is the box ``frame0 +- reach`` (:attr:`SerialChain.reach`, an upper bound, so
no sample falls outside it); an axis along which a pilot of :data:`PILOT` samples does not
move at all is flat (a planar arm's plane).

:class:`SerialMapper` is the serial kind's workspace side (:mod:`kinsim.workspace.kinds`):
this map, the orientation-aware one of :mod:`kinsim.workspace.oriented`, and the arm at
home as a picture draws it.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from kinsim.ik.closed import closed_form
from kinsim.ik.robot import Robot
from kinsim.model import fastfk
from kinsim.model.chain import SerialChain
from kinsim.model.transforms import FloatArray, rpy_to_matrix
from kinsim.workspace.branches import classifier
from kinsim.workspace.grid import Grid, auto_voxel, grid_for
from kinsim.workspace.map import Oriented, WorkspaceMap
from kinsim.workspace.oriented import oriented_serial, plane_turns, random_rotations

CHUNK = 1 << 17
"""Configurations per chunk (a few MB of working arrays)."""
PILOT = 4096
"""Samples that decide which axes are flat (a planar arm's)."""
FLAT_TOL = 1e-9
"""An axis whose pilot positions spread less than this (times 1 + reach) is flat [-]."""
SAMPLES_PER_VOXEL = 20
"""An automatic voxel gives this many samples per voxel of the box, on average."""
DEFAULT_SAMPLES = 4_000_000
"""Joint-space samples of an arm's map by default."""
SCENARIO_SAMPLES = 1_000_000
"""Samples of the map a scenario run measures an arm's path against."""
MEASURE_NAME = "Yoshikawa manipulability (product of the Jacobian's singular values)"

Progress = Callable[[int, int], None]
"""``progress(done, total)``, called after each chunk."""


def frame0(chain: SerialChain) -> FloatArray:
    """World position of DH frame 0 (the base) [m]."""
    out: FloatArray = chain.fk_all(np.zeros(chain.dof))[0, :3, 3]
    return out


def serial_box(chain: SerialChain, seed: int) -> tuple[FloatArray, FloatArray, np.ndarray]:
    """The box ``(lower, upper)`` [m] every tool position lies in, and its flat axes."""
    origin = frame0(chain)
    reach = max(chain.reach, 1e-3)
    rng = np.random.default_rng([seed, 1])
    pilot = chain.fk(chain.random_q(PILOT, rng))[:, :3, 3]
    spread = pilot.max(axis=0) - pilot.min(axis=0)
    flat = spread <= FLAT_TOL * (1.0 + reach)
    mid = pilot.mean(axis=0)
    lower = np.where(flat, mid, origin - reach)
    upper = np.where(flat, mid, origin + reach)
    return lower, upper, flat


def serial_grid(chain: SerialChain, samples: int, seed: int, voxel: float | None) -> Grid:
    """The grid of a map of ``samples`` configurations (automatic voxel when None)."""
    lower, upper, flat = serial_box(chain, seed)
    if voxel is None:
        voxel = auto_voxel(lower, upper, flat, max(1, samples // SAMPLES_PER_VOXEL))
    return grid_for(lower, upper, voxel, flat)


def serial_map(
    chain: SerialChain,
    samples: int,
    seed: int,
    grid: Grid,
    progress: Progress | None = None,
) -> WorkspaceMap:
    """Sample ``samples`` configurations (seeded) into ``grid``; see the module docstring."""
    start = time.perf_counter()
    origin = frame0(chain)
    hits = np.zeros(grid.size, dtype=np.int64)
    best = np.full(grid.size, -np.inf)
    branches = classifier(chain)
    mask = np.zeros(grid.size, dtype=np.uint16) if branches is not None else None
    compiled = fastfk.kernels()
    lo, span = chain.limits[:, 0], chain.limits[:, 1] - chain.limits[:, 0]
    rng = np.random.default_rng(seed)
    buf = np.empty((min(CHUNK, samples), chain.dof))
    ones = np.ones(buf.shape[0], dtype=np.int64)
    far, near, escaped = 0.0, math.inf, 0
    origin_cell = np.array(grid.origin)
    done = 0
    while done < samples:
        m = min(CHUNK, samples - done)
        q = buf[:m]
        rng.random(out=q)
        np.multiply(q, span, out=q)
        np.add(q, lo, out=q)
        if compiled is not None:
            cell, manip, dist = fastfk.cells_manipulability(
                compiled, chain.kernel_tables, q, origin_cell, grid.voxel, grid.shape, origin
            )
        else:
            pos = chain.fk(q)[:, :3, 3]
            manip = chain.manipulability(q)
            ijk, inside = grid.cells(pos)
            cell = np.where(inside, grid.flat_index(ijk), -1)
            dx, dy, dz = (pos - origin).T  # the compiled kernel's order of operations
            dist = np.sqrt(dx * dx + dy * dy + dz * dz)
        inside = cell >= 0
        escaped += int(m - np.count_nonzero(inside))
        idx = cell[inside] if escaped else cell
        np.add.at(hits, idx, ones[: idx.size])
        np.maximum.at(best, idx, manip[inside] if escaped else manip)
        if mask is not None and branches is not None:
            kind = branches.classify(q[inside] if escaped else q)
            np.bitwise_or.at(mask, idx, np.left_shift(1, kind).astype(np.uint16))
        far, near = max(far, float(dist.max())), min(near, float(dist.min()))
        done += m
        if progress is not None:
            progress(done, samples)
    best[hits == 0] = np.nan
    return WorkspaceMap(
        robot=chain.name,
        kind="serial",
        grid=grid,
        method="joint-space sampling",
        samples=samples,
        seed=seed,
        frame0=origin,
        hits=hits.reshape(grid.shape),
        branch_labels=() if branches is None else branches.labels,
        branch_method="" if branches is None else branches.method,
        branch_mask=None if mask is None else mask.reshape(grid.shape),
        manipulability=best.reshape(grid.shape),
        measure_name=MEASURE_NAME,
        max_reach=far,
        min_reach=near,
        escaped=escaped,
        seconds=time.perf_counter() - start,
    )


@dataclass(frozen=True)
class SerialMapper:
    """The workspace side of a serial arm (see the module docstring)."""

    mechanism: Robot
    scenario_samples = SCENARIO_SAMPLES
    orientation_size = 3
    """An orientation is a tool's roll, pitch, yaw [rad]."""

    def orientation_problem(self) -> str:
        """An arm whose IK is numeric has no orientation-aware map (a numeric solver that
        finds nothing proves nothing); ``""`` for a closed form."""
        if closed_form(self.mechanism) is None:
            return (
                "an orientation-aware map needs a closed-form IK, "
                f"and {self.mechanism.name}'s is numeric"
            )
        return ""

    def check_sizes(self, samples: int | None, voxel: float | None) -> None:
        """Nothing to refuse: the samples are drawn, the voxel bins them."""

    def grid(self, samples: int | None, seed: int, voxel: float | None) -> Grid:
        """:func:`serial_grid` of ``samples`` (default :data:`DEFAULT_SAMPLES`)."""
        n = DEFAULT_SAMPLES if samples is None else samples
        return serial_grid(self.mechanism, n, seed, voxel)

    def reach(
        self, grid: Grid, samples: int | None, seed: int, progress: Progress | None
    ) -> WorkspaceMap:
        """:func:`serial_map` of ``samples`` (default :data:`DEFAULT_SAMPLES`)."""
        n = DEFAULT_SAMPLES if samples is None else samples
        return serial_map(self.mechanism, n, seed, grid, progress)

    def oriented(
        self, wmap: WorkspaceMap, angles: FloatArray | None, count: int, seed: int
    ) -> Oriented:
        """Closed-form IK with the tool orientation ``angles`` (roll, pitch, yaw [rad]), or
        with each of ``count`` orientations (:func:`oriented_serial`): a planar arm's turns
        about its plane's normal, else seeded random rotations."""
        robot = self.mechanism
        if angles is not None:
            return oriented_serial(robot, wmap, rpy_to_matrix(angles)[None], "given")
        if any(wmap.grid.flat):
            home = robot.fk(robot.home_config())[:3, :3]
            return oriented_serial(robot, wmap, plane_turns(wmap, home, count), "dexterous")
        return oriented_serial(robot, wmap, random_rotations(count, seed), "dexterous")

    def counts_branches(self) -> bool:
        """Whether the map counts IK branches (a closed form has a branch classifier)."""
        return classifier(self.mechanism) is not None

    def skeleton(self) -> list[FloatArray]:
        """One line strip ``(dof + 2, 3)`` [m]: the DH frame origins at home, then the tool
        point."""
        robot = self.mechanism
        home = robot.home_config()
        frames = robot.fk_all(home)[:, :3, 3]
        return [np.vstack([frames, robot.fk(home)[:3, 3]])]
