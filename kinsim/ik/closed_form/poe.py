"""An arm's joint-axis lines at the zero configuration, and what they say about its shape.

Whatever DH convention, sign choices and offsets a table is written in, its joints are
lines in space: joint ``k`` turns about (or slides along) the unit vector ``h[k]`` through
the point ``points[k]``, both in the world frame at ``q = 0`` (the product-of-exponentials
form). The kinematics is then

    p_0T = p[0] + R_1 (p[1] + R_2 (p[2] + ... + R_n p[n]))     (prismatic: + q_k h[k])

with ``R_k = rot(h[k], q_k)`` and ``p[k]`` the vector from joint ``k``'s reference point to
joint ``k + 1``'s (``p[n]`` to the tool). Reference points are moved along their axes to
where axes meet, so that ``p`` of intersecting axes is zero. :func:`classify` names the
pairs of axes that are parallel, coincident or intersecting; the closed-form families of
:mod:`kinsim.ik.closed_form.six_dof` are chosen from that, never from how the table is written.
Tolerances are relative to the arm's length scale.
"""

from __future__ import annotations

import weakref
from dataclasses import dataclass

import numpy as np

from kinsim.model.chain import SerialChain
from kinsim.model.fastfk import Tables
from kinsim.model.transforms import FloatArray, exact_cos_sin
from kinsim.model.trig import cos_sin

ANGLE_TOL = 1e-9
"""Two axes are parallel when ``|h_i x h_j|`` is below this [-]."""
LENGTH_TOL = 1e-9
"""Two lines meet when their distance is below this times the arm's length scale [-]."""


@dataclass(frozen=True)
class Axes:
    """The joint-axis lines of an arm at ``q = 0``, in the world frame.

    Attributes:
        h: ``(n, 3)`` unit axis directions (the DH ``z`` axes, so ``q`` keeps its sign).
        points: ``(n, 3)`` a point on each axis [m].
        prismatic: ``(n,)`` bool.
        tool: ``(4, 4)`` ``world_T_tool`` at ``q = 0``.
        scale: The arm's length scale [m].
    """

    h: FloatArray
    points: FloatArray
    prismatic: np.ndarray
    tool: FloatArray
    scale: float

    def parallel(self, i: int, j: int) -> bool:
        """Axes ``i`` and ``j`` are parallel (or anti-parallel)."""
        return bool(np.linalg.norm(_cross(self.h[i], self.h[j])) < ANGLE_TOL)

    def distance(self, i: int, j: int) -> float:
        """Shortest distance between the lines of axes ``i`` and ``j`` [m]."""
        d = self.points[j] - self.points[i]
        n = _cross(self.h[i], self.h[j])
        if np.linalg.norm(n) < ANGLE_TOL:
            return float(np.linalg.norm(d - (d @ self.h[i]) * self.h[i]))
        return float(abs(d @ n) / np.linalg.norm(n))

    def intersect(self, i: int, j: int) -> bool:
        """Axes ``i`` and ``j`` meet in one point (not parallel, zero distance)."""
        return not self.parallel(i, j) and self.distance(i, j) < LENGTH_TOL * self.scale

    def coincident(self, i: int, j: int) -> bool:
        """Axes ``i`` and ``j`` are the same line."""
        return self.parallel(i, j) and self.distance(i, j) < LENGTH_TOL * self.scale

    def meeting_point(self, i: int, j: int) -> FloatArray:
        """The point where intersecting axes ``i`` and ``j`` meet (the midpoint of the
        common perpendicular)."""
        pi, pj, hi, hj = self.points[i], self.points[j], self.h[i], self.h[j]
        w = pi - pj
        b = hi @ hj
        n = _cross(hi, hj)
        denom = float(n @ n)  # 1 - b^2, which rounds to 0 for axes ~1e-9 rad apart
        s = (b * (hj @ w) - (hi @ w)) / denom
        t = ((hj @ w) - b * (hi @ w)) / denom
        return np.asarray(0.5 * ((pi + s * hi) + (pj + t * hj)), dtype=float)


def _cross(a: FloatArray, b: FloatArray) -> FloatArray:
    """``np.cross`` of two 3-vectors, bit for bit (its products and differences, in its
    order), without its axis handling: ~1 us, not ~15 (a 6R arm's first IK makes a dozen)."""
    a0, a1, a2 = a.tolist()
    b0, b1, b2 = b.tolist()
    return np.array([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0])


def axes_of(chain: SerialChain) -> Axes:
    """The joint-axis lines of ``chain`` at ``q = 0`` (kept per chain, arrays read-only:
    the closed forms and the general 6R solver each ask for them on an arm's first IK)."""
    got = _AXES.get(chain)
    if got is None:
        got = _axes_of(chain)
        for a in (got.h, got.points, got.prismatic, got.tool):
            a.setflags(write=False)
        _AXES[chain] = got
    return got


_AXES: weakref.WeakKeyDictionary[SerialChain, Axes] = weakref.WeakKeyDictionary()


def _axes_of(chain: SerialChain) -> Axes:
    frames, tool = _walk_at_zero(chain.kernel_tables)
    return Axes(
        h=np.ascontiguousarray(frames[1:, :3, 2]),
        points=np.ascontiguousarray(frames[1:, :3, 3]),
        prismatic=np.array(chain.prismatic),
        tool=tool,
        scale=max(chain.reach, 1e-3),
    )


class _Exact(float):
    """A value that :meth:`kinsim.model.chain.SerialChain._chain` still holds as a Python
    float, an exact constant, with its shortcuts (0 absorbs, 1 and -1 pass through); a
    plain float is one it holds as an array over the batch (a joint's cosine and all it
    touches): plain arithmetic. Arithmetic on this subclass gives plain floats, so only
    a result of two constants is marked again."""

    __slots__ = ()


_ZERO = _Exact(0.0)


def _neg(a: float) -> float:
    return _Exact(-a) if type(a) is _Exact else -a


def _mul(a: float, b: float) -> float:
    exact_a, exact_b = type(a) is _Exact, type(b) is _Exact
    if exact_a:
        if a == 0.0:
            return _ZERO
        if a == 1.0:
            return b
        if a == -1.0:
            return _neg(b)
    if exact_b:
        if b == 0.0:
            return _ZERO
        if b == 1.0:
            return a
        if b == -1.0:
            return _neg(a)
    return _Exact(a * b) if exact_a and exact_b else a * b


def _add(a: float, b: float) -> float:
    exact_a, exact_b = type(a) is _Exact, type(b) is _Exact
    if exact_a and a == 0.0:
        return b
    if exact_b and b == 0.0:
        return a
    return _Exact(a + b) if exact_a and exact_b else a + b


def _sub(a: float, b: float) -> float:
    exact_a, exact_b = type(a) is _Exact, type(b) is _Exact
    if exact_b and b == 0.0:
        return a
    if exact_a and a == 0.0:
        return _neg(b)
    return _Exact(a - b) if exact_a and exact_b else a - b


def _walk_at_zero(tables: Tables) -> tuple[FloatArray, FloatArray]:
    """Every frame ``(n + 1, 4, 4)`` of the chain's modified table and the tool pose
    ``(4, 4)`` at ``q = 0``, bit for bit (signs of zero included) those of
    :meth:`~kinsim.model.chain.SerialChain.fk_all` of that table and of
    :meth:`~kinsim.model.chain.SerialChain.fk`: their walk's operations in their order, on
    Python floats, with the walk's shortcuts where it keeps an exact constant
    (:class:`_Exact`). Those two walks over one-element arrays cost an arm's first IK
    ~1 ms; this ~0.1-0.15 ms."""
    links: list[list[float]] = [[_Exact(v) for v in row] for row in tables.links.tolist()]
    angles = [0.0 + row[4] if row[4] != 0.0 else 0.0 for row in links]
    cos_q, sin_q = cos_sin(np.array(angles))
    b = tables.base
    frame: list[list[float]] = [[_Exact(b[r, c]) for r in range(3)] for c in range(4)]
    frames = [frame]
    for i, (ca, sa, a, d, theta, prismatic) in enumerate(links):
        x, y, z, p = frame
        if a != 0.0:
            p = [_add(p[k], _mul(x[k], a)) for k in range(3)]
        u = [_add(_mul(y[k], ca), _mul(z[k], sa)) for k in range(3)]
        w = [_add(_mul(y[k], _neg(sa)), _mul(z[k], ca)) for k in range(3)]
        if prismatic:
            fixed = exact_cos_sin(theta)
            ct: float = _Exact(fixed[0])
            st: float = _Exact(fixed[1])
            dd = float(0.0 + d)
        else:
            ct, st = float(cos_q[i]), float(sin_q[i])
            dd = d
        nx = [_add(_mul(x[k], ct), _mul(u[k], st)) for k in range(3)]
        ny = [_sub(_mul(u[k], ct), _mul(x[k], st)) for k in range(3)]
        if prismatic or dd != 0.0:
            p = [_add(p[k], _mul(w[k], dd)) for k in range(3)]
        frame = [nx, ny, w, p]
        frames.append(frame)
    tip = frame
    if not tables.tool_identity:
        m: list[list[float]] = [[_Exact(v) for v in row] for row in tables.tool.tolist()]
        tip = []
        for c in range(4):
            col = []
            for k in range(3):
                acc: float = _ZERO
                for j in range(3):
                    acc = _add(acc, _mul(frame[j][k], m[j][c]))
                col.append(acc)
            tip.append(col)
        tip[3] = [_add(frame[3][k], tip[3][k]) for k in range(3)]
    out = np.zeros((len(frames) + 1, 4, 4))
    for k, f in enumerate([*frames, tip]):
        out[k, :3] = np.array(f).T
        out[k, 3, 3] = 1.0
    return out[:-1], out[-1]


def offsets(axes: Axes, points: FloatArray) -> FloatArray:
    """``(n + 1, 3)`` the ``p`` vectors for reference points ``points`` ``(n, 3)``:
    world origin to the first, each to the next, the last to the tool."""
    chain = np.vstack([np.zeros((1, 3)), points, axes.tool[None, :3, 3]])
    return np.ascontiguousarray(np.diff(chain, axis=0))


def reversed_axes(axes: Axes) -> Axes:
    """The chain read from the tool to the base, for the target ``M T^-1`` (``M`` the tool
    pose at zero): the same lines in reverse order, directions reversed (a joint turning
    by ``q`` about ``-h`` is the inverse of one turning by ``q`` about ``h``), tool at the
    identity. Joint ``k`` of the reversed chain is joint ``n - 1 - k``, at the same value."""
    return Axes(
        h=np.ascontiguousarray(-axes.h[::-1]),
        points=np.ascontiguousarray(axes.points[::-1]),
        prismatic=axes.prismatic[::-1].copy(),
        tool=np.eye(4),
        scale=axes.scale,
    )


@dataclass(frozen=True)
class Shape:
    """What :func:`classify` found: the family of a 6-DOF arm, and its reference points."""

    family: str
    """``"spherical_wrist_parallel"``, ``"spherical_wrist_intersecting"``,
    ``"spherical_wrist_prismatic"``, ``"three_parallel"``, or ``""`` (none)."""
    points: FloatArray
    """``(6, 3)`` reference points on the axes, moved to where axes meet."""


def classify(axes: Axes) -> Shape:
    """The closed-form family of a 6-joint arm from its axis lines (``""`` if none)."""
    none = Shape("", axes.points)
    if len(axes.h) != 6:
        return none
    kinds = "".join("P" if p else "R" for p in axes.prismatic)
    pts = axes.points.copy()
    # Axes 4 and 6 may coincide at q = 0 (the wrist is then singular there, as the
    # PUMA's is): a spherical wrist only needs all three lines through one point.
    wrist = (
        kinds[3:] == "RRR"
        and axes.intersect(3, 4)
        and axes.intersect(4, 5)
        and np.linalg.norm(axes.meeting_point(3, 4) - axes.meeting_point(4, 5))
        < LENGTH_TOL * axes.scale
    )
    if wrist:
        w = axes.meeting_point(3, 4)
        pts[3] = pts[4] = pts[5] = w
        if (
            kinds[:3] == "RRR"
            and axes.parallel(1, 2)
            and not axes.coincident(1, 2)
            and not axes.parallel(0, 1)
        ):
            return Shape("spherical_wrist_parallel", pts)
        if kinds[:3] == "RRR" and axes.intersect(0, 1) and not axes.parallel(1, 2):
            pts[0] = pts[1] = axes.meeting_point(0, 1)
            return Shape("spherical_wrist_intersecting", pts)
        if kinds[:3] == "RRP" and axes.intersect(0, 1):
            pts[0] = pts[1] = axes.meeting_point(0, 1)
            return Shape("spherical_wrist_prismatic", pts)
        return none
    three = (
        kinds == "RRRRRR"
        and axes.parallel(1, 2)
        and axes.parallel(2, 3)
        and not axes.coincident(1, 2)
        and not axes.coincident(2, 3)
        and not axes.parallel(0, 1)
        and not axes.parallel(3, 4)
        and axes.intersect(4, 5)
    )
    if three:
        pts[4] = pts[5] = axes.meeting_point(4, 5)
        return Shape("three_parallel", pts)
    return none


def fits(axes: Axes) -> bool:
    """The chain has a closed-form family, read from the base or from the tool."""
    return bool(classify(axes).family or classify(reversed_axes(axes)).family)
