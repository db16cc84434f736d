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

:class:`FiveBarMapper` and :class:`QuadrupedMapper` are these kinds' workspace sides
(:mod:`kinsim.workspace.kinds`), each with its box, its measure and its bars at home.
"""

from __future__ import annotations

import math
import time
from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import Generic, TypeVar

import numpy as np

from kinsim.errors import ParameterError
from kinsim.model.fivebar import FiveBar, fivebar_points
from kinsim.model.mechanism import Mechanism, planar_poses
from kinsim.model.quadruped import Quadruped, quadruped_ik
from kinsim.model.transforms import FloatArray
from kinsim.workspace.grid import Grid, auto_voxel, grid_for
from kinsim.workspace.map import Oriented, WorkspaceMap
from kinsim.workspace.oriented import tried_voxels
from kinsim.workspace.serial import Progress

BODY_ANGLES = 72
"""Body angles (every 5 deg) tried per voxel of a quadruped's reachable map."""
CHUNK = 1 << 15
"""Voxel centres solved at a time."""
DEFAULT_SAMPLES = 250_000
"""IK evaluations (voxel centres times body angles) of a closed chain's map by default."""

L = TypeVar("L", bound=Mechanism)


def body_angles(count: int) -> FloatArray:
    """``count`` body angles [rad] evenly spaced over ``[-pi, pi)``."""
    return -math.pi + 2.0 * math.pi * np.arange(count) / count


def _world(mech: Mechanism, xy: FloatArray) -> FloatArray:
    """World points ``(k, 3)`` of task-plane points ``(k, 2)``."""
    frame = mech.task_frame
    p = np.column_stack([xy, np.zeros(len(xy))])
    out: FloatArray = p @ frame[:3, :3].T + frame[:3, 3]
    return out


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


@dataclass(frozen=True)
class LinkageMapper(ABC, Generic[L]):
    """What the closed chains' workspace sides share: IK at every voxel centre of a box in
    their plane (see the module docstring)."""

    mechanism: L
    scenario_samples = None
    """A scenario measures a path against the default map."""

    @property
    @abstractmethod
    def measure_name(self) -> str:
        """What the map's measure is, in words."""

    @abstractmethod
    def task_box(self) -> tuple[FloatArray, FloatArray]:
        """``(lower, upper)`` ``(2,)`` [m]: a box in the plane holding every reachable point."""

    @abstractmethod
    def tried_angles(self) -> list[float | None]:
        """The body angles [rad] tried per voxel of the reachable map (None: the task is a
        point)."""

    @abstractmethod
    def skeleton(self) -> list[FloatArray]:
        """Line strips ``(k, 3)`` [m]: the bars at home, in the world."""

    def orientation_problem(self) -> str:
        """Why the mechanism has no orientation-aware map (``""``: it has one)."""
        return ""

    def oriented(
        self, wmap: WorkspaceMap, angles: FloatArray | None, count: int, seed: int
    ) -> Oriented:
        """The orientation-aware part of the map (the kinds whose task has an orientation)."""
        raise ParameterError("orientation", self.orientation_problem())

    def counts_branches(self) -> bool:
        """A closed chain's working modes are always told apart."""
        return True

    def box(self) -> tuple[FloatArray, FloatArray, np.ndarray]:
        """The world box ``(lower, upper)`` [m] holding every reachable point, and its flat
        axis."""
        lo_t, hi_t = self.task_box()
        frame = self.mechanism.task_frame
        corners = np.array([[x, y, 0.0] for x in (lo_t[0], hi_t[0]) for y in (lo_t[1], hi_t[1])])
        world = corners @ frame[:3, :3].T + frame[:3, 3]
        lower, upper = world.min(axis=0), world.max(axis=0)
        flat = np.abs(frame[:3, :3] @ np.array([0.0, 0.0, 1.0])) > 1.0 - 1e-12
        return lower, upper, flat

    def check_sizes(self, samples: int | None, voxel: float | None) -> None:
        """Refuse both: the samples (IK evaluations) size the grid that the voxel would."""
        if samples is not None and voxel is not None:
            raise ParameterError(
                "samples",
                f"{self.mechanism.name}'s map solves IK at every voxel centre: give the number "
                "of samples or the voxel, not both",
            )

    def grid(self, samples: int | None, seed: int, voxel: float | None) -> Grid:
        """The grid: from ``voxel``, else about ``samples`` IK evaluations in all (default
        :data:`DEFAULT_SAMPLES`)."""
        lower, upper, flat = self.box()
        if voxel is None:
            n = DEFAULT_SAMPLES if samples is None else samples
            cells = max(1, n // len(self.tried_angles()))
            voxel = auto_voxel(lower, upper, flat, cells)
        return grid_for(lower, upper, voxel, flat)

    def reach(
        self, grid: Grid, samples: int | None, seed: int, progress: Progress | None
    ) -> WorkspaceMap:
        """IK at every voxel centre of ``grid``, over :meth:`tried_angles`."""
        start = time.perf_counter()
        mech = self.mechanism
        phis = self.tried_angles()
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
            measure_name=self.measure_name,
            max_reach=far,
            min_reach=near if math.isfinite(near) else math.nan,
            seconds=time.perf_counter() - start,
        )


@dataclass(frozen=True)
class FiveBarMapper(LinkageMapper[FiveBar]):
    """The workspace side of a :class:`~kinsim.model.fivebar.FiveBar`: its end point's."""

    orientation_size = 0
    """The end point has no orientation."""
    measure_name = "|sin(t4 - t2)|: the couplers' transmission at A"

    def task_box(self) -> tuple[FloatArray, FloatArray]:
        """The square around the disc ``|E| <= l1 + l2`` (step 1)."""
        r = self.mechanism.l1 + self.mechanism.l2
        return np.array([-r, -r]), np.array([r, r])

    def tried_angles(self) -> list[float | None]:
        """None: the task is a point."""
        return [None]

    def orientation_problem(self) -> str:
        """The five-bar moves a point."""
        return f"{self.mechanism.name} moves a point (its end point E): it has no orientation"

    def skeleton(self) -> list[FloatArray]:
        """``O-B-E`` (the left crank and coupler) and ``D-C-A`` at home."""
        fb = self.mechanism
        pts = fivebar_points(fb, fb.home_angles())
        return [
            _world(fb, np.array([pts["O"], pts["B"], pts["E"]])),
            _world(fb, np.array([pts["D"], pts["C"], pts["A"]])),
        ]


@dataclass(frozen=True)
class QuadrupedMapper(LinkageMapper[Quadruped]):
    """The workspace side of a :class:`~kinsim.model.quadruped.Quadruped`: its body's."""

    orientation_size = 1
    """An orientation is the body angle [rad]."""
    measure_name = "|sin(theta_2) sin(theta_4)|: 0 with a leg straight"

    def task_box(self) -> tuple[FloatArray, FloatArray]:
        """Where every hip is within ``thigh + shank`` of its foot."""
        boxes = []
        for leg in (self.mechanism.rear, self.mechanism.front):
            r = math.hypot(*leg.hip) + leg.thigh + leg.shank
            boxes.append((np.array(leg.foot) - r, np.array(leg.foot) + r))
        lo_t = np.maximum(boxes[0][0], boxes[1][0])
        hi_t = np.minimum(boxes[0][1], boxes[1][1])
        hi_t = np.maximum(hi_t, lo_t)  # feet too far apart: an empty map on a tiny box
        return lo_t, hi_t

    def tried_angles(self) -> list[float | None]:
        """:data:`BODY_ANGLES` evenly spaced body angles."""
        return [float(a) for a in body_angles(BODY_ANGLES)]

    def oriented(
        self, wmap: WorkspaceMap, angles: FloatArray | None, count: int, seed: int
    ) -> Oriented:
        """How many body angles reach each tried voxel's centre (the reachable voxels and
        their face neighbours): the given ``angles`` [rad], with their knee branches, else
        ``count`` evenly spaced ones (dexterous)."""
        if angles is not None:
            phis, mode = angles, "given"
        else:
            phis, mode = body_angles(count), "dexterous"
        idx = tried_voxels(wmap)
        reached = np.zeros(wmap.grid.size, dtype=np.uint16)
        mask = np.zeros(wmap.grid.size, dtype=np.uint16) if mode == "given" else None
        bits = (1 << np.arange(len(wmap.branch_labels))).astype(np.uint16)
        for s in range(0, idx.size, CHUNK):
            part = idx[s : s + CHUNK]
            centres = wmap.grid.centres(part)
            for phi in phis:
                valid, _, _ = _solve(self.mechanism, centres, float(phi))
                reached[part] += valid.any(axis=1).astype(np.uint16)
                if mask is not None:
                    mask[part] |= (valid * bits).sum(axis=1, dtype=np.uint16)
        shape = wmap.grid.shape
        local = planar_poses(np.zeros((len(phis), 2)), phis)[:, :3, :3]
        return Oriented(
            mode=mode,
            rotations=self.mechanism.task_frame[:3, :3] @ local,
            reached=reached.reshape(shape),
            branch_mask=None if mask is None else mask.reshape(shape),
            method="quadruped IK (the lecture's steps)",
        )

    def skeleton(self) -> list[FloatArray]:
        """The body (hip to hip) and each leg (hip, knee, foot) at home."""
        qd = self.mechanism
        sol = quadruped_ik(qd, np.array([qd.home]))
        k = sol.branches.index(f"{qd.rear.knee}/{qd.front.knee}")
        hips, knees = sol.hips[0], sol.knees[0, k]
        feet = np.array([qd.rear.foot, qd.front.foot])
        return [_world(qd, hips)] + [
            _world(qd, np.array([hips[i], knees[i], feet[i]])) for i in range(2)
        ]
