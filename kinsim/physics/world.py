"""The world around a robot: clearance of its collision geometry from the floor, the
pedestal, the obstacles and its own links, by MuJoCo's collision detection.

:class:`World` holds the collision variant of a simulation's model (every collision
capsule meets every other geom it may touch; see
:meth:`kinsim.physics.harness.Simulation.collisions`) and the pairs of geoms MuJoCo's own
filter lets meet there: not on one welded body, not parent and child, not excluded. The
floor and the pedestal, drawn but never colliding in the dynamics (no result of the
servos depends on them), collide in this variant; the pedestal is excluded against the
arm's first moving link, which stands on it.

:meth:`World.clearance` gives, for every sample of a path, the smallest signed distance
over those pairs [m] (negative: penetration, its depth) and the pair, from
``mujoco.mj_geomDistance``. It is exact at every sample that can matter, and evaluates
few of them: the distances are evaluated at every :data:`STRIDE`-th sample, and a sample
after one of them is evaluated too unless a bound proves it cannot be below the limit the
caller judges against (:class:`ClearanceStream`). So a verdict is exact; the smallest
distance found is that of the evaluated samples, and the bound gives a proven floor under
the smallest distance of every sample. The bound: no
point of the robot moves farther between two samples than ``sum_j L_j |dq_j|`` summed
over the samples between them, ``L_j`` the longest lever of joint ``j`` (the lengths of
every link beyond it, plus the capsule radius; 1 for a slide), so a pair's distance
changes at most by twice that (both geoms move).
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from kinsim.model.transforms import FloatArray
from kinsim.physics.engine import mujoco

STRIDE = 32
"""Samples between two evaluated ones before the bound's refinement."""
DIST_MAX = 1.0
"""[m] distances beyond this are reported as this (nothing is judged that far apart)."""


@dataclass(frozen=True)
class Clearance:
    """The smallest distance of each sample of a piece of a path."""

    distance: FloatArray
    """``(T,)`` [m] the smallest signed distance over the pairs (negative: penetration);
    at samples proven clear without an evaluation, a lower bound (see :attr:`exact`)."""
    exact: np.ndarray
    """``(T,)`` bool: the distance was evaluated (True wherever it can matter)."""
    pair: np.ndarray
    """``(T,)`` int: index into :attr:`World.pairs` of the closest pair (-1 where not
    evaluated)."""


class World:
    """The robot's collision geometry against the world and itself (see module doc).

    Attributes:
        model: The collision variant (``mujoco.MjModel``).
        pairs: ``(P, 2)`` geom ids of the pairs judged.
        pair_names: ``(P,)`` ``"<body or geom> / <body or geom>"`` of each pair.
        levers: ``(njoint,)`` ``L_j`` of the bound [m] (1 for a slide).
    """

    def __init__(self, model: Any, qpos_adr: np.ndarray, levers: FloatArray) -> None:
        self.model = model
        self._data = mujoco.MjData(model)
        self._qadr = np.asarray(qpos_adr, dtype=int)
        self.levers = np.asarray(levers, dtype=float)
        self.pairs = candidate_pairs(model)
        self.pair_names = tuple(
            f"{part_name(model, int(a))} / {part_name(model, int(b))}" for a, b in self.pairs
        )
        self._pair_list = [(int(a), int(b)) for a, b in self.pairs]

    def copy(self) -> World:
        """The same world with its own ``MjData``, for another thread."""
        return World(self.model, self._qadr, self.levers)

    def steps(self, q: FloatArray) -> FloatArray:
        """``(T - 1,)`` [m] how far any point of the judged geometry may move between
        consecutive samples of ``q`` ``(T, njoint)``, twice (both geoms of a pair move):
        ``2 sum_j L_j |dq_j|``, summed joint by joint, row by row (the same bits whatever
        the rows beside it)."""
        return 2.0 * (np.abs(np.diff(q, axis=0)) * self.levers).sum(1)

    def distances(self, q: FloatArray) -> FloatArray:
        """``(N, P)`` [m] the signed distance of every pair at joint vectors ``(N, njoint)``
        (at most :data:`DIST_MAX`)."""
        m, d = self.model, self._data
        q = np.atleast_2d(np.asarray(q, dtype=float))
        out = np.empty((len(q), len(self.pairs)))
        dist, kinematics = mujoco.mj_geomDistance, mujoco.mj_kinematics
        qpos, adr = d.qpos, self._qadr
        pairs = self._pair_list
        for i, row in enumerate(q):
            qpos[adr] = row
            kinematics(m, d)
            # No fromto asked for: the same distance, without converting an output array
            # on each of the P calls (~40% of the time here).
            out[i] = [dist(m, d, a, b, DIST_MAX, None) for a, b in pairs]
        return out

    def clearance(self, q: FloatArray, limit: float = 0.0, stride: int = STRIDE) -> Clearance:
        """The smallest distance at every sample of ``q`` ``(T, njoint)``, one path on its
        own (see :class:`ClearanceStream`, of which this is one piece)."""
        return ClearanceStream(self, limit, stride)(q)

    def stream(self, limit: float = 0.0, stride: int = STRIDE) -> ClearanceStream:
        """The clearance of one path taken in consecutive pieces."""
        return ClearanceStream(self, limit, stride)


class ClearanceStream:
    """The clearance of one path, piece by piece: the same samples evaluated and the same
    figures whatever the cuts.

    Every sample whose index (from the path's start) is a multiple of ``stride`` (default
    :data:`STRIDE`) is evaluated. A sample after grid sample ``G`` is evaluated too unless
    its bound, the distance at ``G`` less twice the motion bound since ``G``, exceeds the
    limit. So every
    sample that may be below ``limit`` is evaluated (the verdict is exact); elsewhere the
    bound is a proven floor under the sample's distance.
    """

    def __init__(self, world: World, limit: float, stride: int = STRIDE) -> None:
        self.world, self.limit, self.stride = world, limit, max(1, int(stride))
        self._k = 0
        self._last_q: FloatArray | None = None
        self._grid_c = math.inf  # distance at the last grid sample
        self._since = 0.0  # motion bound from the last grid sample to the last sample

    def __call__(self, q: FloatArray) -> Clearance:
        """The next piece of the path: joint vectors ``(T, njoint)``."""
        q = np.asarray(q, dtype=float)
        n = len(q)
        world = self.world
        distance = np.full(n, DIST_MAX)
        exact = np.zeros(n, dtype=bool)
        pair = np.full(n, -1, dtype=int)
        if not n:
            return Clearance(distance, exact, pair)
        if not len(world.pairs):
            self._k += n
            return Clearance(distance, np.ones(n, dtype=bool), pair)

        def evaluate(idx: np.ndarray) -> None:
            if not len(idx):
                return
            dists = world.distances(q[idx])
            k = np.argmin(dists, axis=1)
            distance[idx] = dists[np.arange(len(idx)), k]
            pair[idx] = k
            exact[idx] = True

        grid = (self._k + np.arange(n)) % self.stride == 0
        evaluate(np.flatnonzero(grid))
        # The motion bound of each step, from the previous piece's last sample on.
        prev_q = q[:1] if self._last_q is None else self._last_q[None]
        step = world.steps(np.concatenate([prev_q, q]))
        # The bound since the last grid sample, summed in order from it (the same bits
        # whatever the cuts), and that grid sample's distance: one row a grid interval,
        # summed along the row (numpy's cumsum is sequential), the first row starting
        # from what the previous piece carried.
        index = self._k + np.arange(n)
        r0 = int(index[0] % self.stride)
        rows = (r0 + n + self.stride - 1) // self.stride
        table = np.zeros(rows * self.stride)
        table[r0 : r0 + n] = np.where(grid, 0.0, step)
        if r0:
            table[r0 - 1] = self._since
        since = np.cumsum(table.reshape(rows, self.stride), axis=1).ravel()[r0 : r0 + n]
        row_c = np.full(rows, self._grid_c)
        starts = np.flatnonzero(grid)
        row_c[(r0 + starts) // self.stride] = distance[starts]
        grid_c = np.repeat(row_c, self.stride)[r0 : r0 + n]
        carry, c0 = float(since[-1]), float(grid_c[-1])
        bound = grid_c - since
        evaluate(np.flatnonzero(~grid & (bound <= self.limit)))
        distance = np.where(exact, distance, bound)
        # What the next piece needs.
        self._grid_c, self._since = c0, carry
        self._last_q = q[-1].copy()
        self._k += n
        return Clearance(distance, exact, pair)


def candidate_pairs(model: Any) -> np.ndarray:
    """``(P, 2)`` the geom pairs MuJoCo's collision filter lets meet: contype/conaffinity
    compatible, on different welded bodies, not parent and child (the world excepted, as
    MuJoCo does), not excluded by ``<contact><exclude>``."""
    m = model
    geoms = [g for g in range(m.ngeom) if m.geom_contype[g] or m.geom_conaffinity[g]]
    weld = m.body_weldid
    parent = m.body_parentid
    excluded = {int(s) for s in np.asarray(m.exclude_signature).ravel()}
    out = []
    for a, b in itertools.combinations(geoms, 2):
        if not (
            (m.geom_contype[a] & m.geom_conaffinity[b])
            or (m.geom_contype[b] & m.geom_conaffinity[a])
        ):
            continue
        w1, w2 = int(weld[m.geom_bodyid[a]]), int(weld[m.geom_bodyid[b]])
        if w1 == w2:
            continue
        p1, p2 = int(weld[parent[w1]]), int(weld[parent[w2]])
        if w1 and w2 and (w1 == p2 or w2 == p1):
            continue
        b1, b2 = sorted((int(m.geom_bodyid[a]), int(m.geom_bodyid[b])))
        if (b1 << 16) + b2 in excluded:
            continue
        out.append((a, b))
    return np.array(out, dtype=int).reshape(-1, 2)


def part_name(model: Any, geom: int) -> str:
    """A geom's body name, or the geom's own name for a world geom (``floor``)."""
    body = int(model.geom_bodyid[geom])
    if body == 0:
        return mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_GEOM, geom) or f"geom {geom}"
    name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, body) or f"body {body}"
    if name == "base":
        return "pedestal"
    return name


def levers(offsets: FloatArray, prismatic: np.ndarray, radius: float) -> FloatArray:
    """``L_j`` of the bound: the longest lever of each joint [m] (1 for a slide).

    Args:
        offsets: ``(n,)`` [m] how far joint ``j + 1``'s origin can lie from joint ``j``'s
            (``|a| + |d|`` of the next row, a slide's stroke included); the last, how far
            the tool lies from the last joint.
        prismatic: ``(n,)`` bool.
        radius: The largest collision radius [m].
    """
    beyond = np.cumsum(np.asarray(offsets, dtype=float)[::-1])[::-1]
    return np.where(prismatic, 1.0, beyond + radius)
