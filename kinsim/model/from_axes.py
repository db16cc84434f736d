"""A DH table from joint-axis lines: what a URDF or MJCF says, as Denavit-Hartenberg rows.

A serial chain at its zero configuration is its joint axes, each a directed line in the
chain's world frame (the base link), and the pose of its tip. :func:`dh_from_axes` turns
them into a :class:`~kinsim.model.dh.DHTable` whose joint vector is the file's own (the
file's zero is the DH zero: the offsets go into ``theta`` of a revolute row and ``d`` of a
prismatic one), with a base transform ``world_T_frame0`` and a tool transform
``frameN_T_tool``. The construction is Craig's (modified DH): frame *i* has ``z`` along
axis *i*, ``x`` along the common normal from axis *i* to axis *i* + 1, its origin where
that normal meets axis *i*. Where the common normal is not unique the rule is:

* **skew axes**: the unique common normal (``a > 0``);
* **intersecting axes**: ``a = 0``, ``x = z_i x z_{i+1}`` (so the twist lies in (0, 180)
  deg), the origin at the intersection;
* **parallel axes** (same or opposite direction): the normal through the point where the
  previous normal meets axis *i* (so ``d_i = 0``), twist 0 or 180 deg;
* **coincident axes**: ``a = 0``, twist 0 or 180 deg, ``x`` kept from the previous frame
  (so the next ``theta`` offset is 0), ``d_i = 0``;
* **frame 0**: ``z`` along axis 1, its origin the point of axis 1 nearest the world
  origin, ``x`` the world ``x`` (else ``y``) projected onto the plane normal to axis 1;
  ``alpha_0 = a_0 = 0``, so an arm whose first axis is the world ``z`` axis has an identity
  base;
* **frame n**: its origin the point of axis *n* nearest the tip, ``x`` the tip's ``x``
  (else ``y``) projected onto the plane normal to axis *n*;
* **prismatic joints**: only a slide's direction matters, so its line is placed to make
  the table short: onto the next axis when that is parallel to it (else the previous
  one), else through the point where the neighbouring axes cross in the plane normal to
  the slide, else through the file's anchor, moved to meet the one neighbouring axis.

Twists and offsets within :data:`ANGLE_SNAP` of a multiple of 90 deg are taken as exact
(URDF files write pi/2 to eleven digits), lengths within :data:`LENGTH_SNAP` of zero as
zero, and base and tool rotations that close to a signed permutation as that
permutation; whoever imports a file proves the result against it (the importer compares
FK at many configurations).

:func:`axis_lines` goes the other way (a table's axis lines at a configuration); with it,
random tables round-trip in the tests.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from kinsim.errors import ParameterError
from kinsim.model.chain import SerialChain
from kinsim.model.dh import Convention, DHRow, DHTable, Frame, JointType
from kinsim.model.transforms import FloatArray

ANGLE_SNAP = 1e-10
"""Angles this close to a multiple of 90 deg are taken as exact [rad]."""
LENGTH_SNAP = 1e-12
"""Lengths this close to zero are taken as zero [m]."""
PARALLEL = 1e-9
"""Two axes whose directions differ by less than this are parallel [rad]."""
MEET = 1e-12
"""Two lines closer than this meet [m]."""


@dataclass(frozen=True)
class AxisLine:
    """One joint at the chain's zero configuration: a directed line in the world frame.

    Attributes:
        joint_type: Revolute (rotation about the line, right-handed) or prismatic (travel
            along it).
        point: A point of the line [m].
        direction: The line's direction (normalised here).
        lower: Lower limit [rad] or stroke [m].
        upper: Upper limit [rad] or stroke [m].
        name: Joint name (``""``: ``joint<i>``).
    """

    joint_type: JointType
    point: tuple[float, float, float]
    direction: tuple[float, float, float]
    lower: float = -math.pi
    upper: float = math.pi
    name: str = ""


def _unit(v: FloatArray) -> FloatArray:
    return np.asarray(v / np.linalg.norm(v), dtype=float)


def _perp(v: FloatArray, z: FloatArray) -> FloatArray:
    """The part of ``v`` normal to the unit vector ``z``."""
    return np.asarray(v - np.dot(v, z) * z, dtype=float)


def _parallel(z1: FloatArray, z2: FloatArray) -> bool:
    return float(np.linalg.norm(np.cross(z1, z2))) < PARALLEL


def _foot(point: FloatArray, p: FloatArray, z: FloatArray) -> FloatArray:
    """The point of the line ``(p, z)`` nearest ``point``."""
    return np.asarray(p + np.dot(point - p, z) * z, dtype=float)


def _x_towards(v: FloatArray, z: FloatArray, fallback: FloatArray) -> FloatArray:
    """``v`` projected normal to ``z`` and normalised, or ``fallback`` so projected when
    ``v`` is (nearly) along ``z``."""
    for w in (v, fallback, np.array([0.0, 0.0, 1.0])):
        u = _perp(np.asarray(w, dtype=float), z)
        if np.linalg.norm(u) > 0.1:
            return _unit(u)
    raise AssertionError("unreachable: three axes cannot all be along z")  # pragma: no cover


def _place_slides(points: list[FloatArray], dirs: list[FloatArray], prismatic: list[bool]) -> None:
    """Move each slide's line to where it makes the table short (see the module)."""
    n = len(points)
    for i in range(n):
        if not prismatic[i]:
            continue
        z = dirs[i]
        neighbours = [j for j in (i + 1, i - 1) if 0 <= j < n and not prismatic[j]]
        along = [j for j in neighbours if _parallel(dirs[j], z)]
        if along:
            points[i] = points[along[0]].copy()
            continue
        # In the plane normal to z the neighbouring axes are lines: meet them both.
        lines = [(_perp(points[j], z), _unit(_perp(dirs[j], z))) for j in neighbours]
        anchor = _perp(points[i], z)
        if len(lines) == 2:
            (p1, u1), (p2, u2) = lines
            if np.linalg.norm(np.cross(u1, u2)) > PARALLEL:
                # p1 + s u1 = p2 + t u2, solved in the plane (least squares is exact here).
                m = np.stack([u1, -u2], axis=1)
                s = np.linalg.lstsq(m, p2 - p1, rcond=None)[0][0]
                points[i] = p1 + s * u1
                continue
        if lines:
            p1, u1 = lines[0]
            points[i] = p1 + np.dot(anchor - p1, u1) * u1
            continue
        points[i] = anchor


def _frame(origin: FloatArray, x: FloatArray, z: FloatArray) -> FloatArray:
    t = np.eye(4)
    t[:3, 0], t[:3, 1], t[:3, 2], t[:3, 3] = x, np.cross(z, x), z, origin
    return t


def _snap_angle(value: float) -> float:
    quarter = round(value / (math.pi / 2))
    if abs(value - quarter * math.pi / 2) <= ANGLE_SNAP:
        return (quarter % 4 - (4 if quarter % 4 == 3 else 0)) * (math.pi / 2) + 0.0
    return value


def _snap_length(value: float) -> float:
    return 0.0 if abs(value) <= LENGTH_SNAP else value


def _snap_frame(t: FloatArray) -> Frame:
    out = np.array(t, dtype=float)
    r = out[:3, :3]
    near = np.round(r)
    if np.abs(r - near).max() <= ANGLE_SNAP and np.allclose(near @ near.T, np.eye(3)):
        out[:3, :3] = near + 0.0
    out[:3, 3] = [_snap_length(float(v)) for v in out[:3, 3]]
    return Frame.from_matrix(out)


def dh_from_axes(
    name: str,
    axes: Sequence[AxisLine],
    world_T_tip: ArrayLike,
    convention: Convention | str = Convention.MODIFIED,
    description: str = "",
) -> DHTable:
    """The DH table of a chain given by its axis lines and its tip pose at zero.

    Args:
        name: Robot name.
        axes: The joints, base to tip, at the zero configuration (world frame).
        world_T_tip: Pose of the tip at the zero configuration (4x4).
        convention: The table's convention (built modified, then regrouped exactly).
        description: One line about the robot.

    Returns:
        A table whose ``fk(q)`` is the chain's tip pose at joint values ``q`` (the file's).

    Raises:
        ParameterError: no joints, a zero direction, a non-finite number, or a table
            outside kinsim's bounds (:class:`~kinsim.model.dh.DHRow`).
    """
    if not axes:
        raise ParameterError("axes", "expected at least one joint between base and tip")
    tip = np.asarray(world_T_tip, dtype=float)
    values = [*(v for ax in axes for v in (*ax.point, *ax.direction)), *tip.ravel()]
    if not all(math.isfinite(v) for v in values):
        raise ParameterError("axes", "expected finite axis lines and tip pose")
    points = [np.asarray(ax.point, dtype=float) for ax in axes]
    dirs = []
    for k, ax in enumerate(axes):
        d = np.asarray(ax.direction, dtype=float)
        if np.linalg.norm(d) < 1e-12:
            raise ParameterError(f"axes[{k}].direction", "expected a non-zero direction")
        dirs.append(_unit(d))
    prismatic = [JointType(ax.joint_type) is JointType.PRISMATIC for ax in axes]
    _place_slides(points, dirs, prismatic)
    n = len(axes)
    ex, ey = np.array([1.0, 0.0, 0.0]), np.array([0.0, 1.0, 0.0])
    # Frame 0: on axis 1, nearest the world origin.
    frames = [_frame(_foot(np.zeros(3), points[0], dirs[0]), _x_towards(ex, dirs[0], ey), dirs[0])]
    # Where the previous frame's x meets axis i (its common normal's end).
    meet = frames[0][:3, 3]
    for i in range(n):
        z = dirs[i]
        prev_x = frames[-1][:3, 0]
        if i == n - 1:
            origin = _foot(tip[:3, 3], points[i], z)
            x = _x_towards(tip[:3, 0], z, tip[:3, 1])
        elif not _parallel(z, dirs[i + 1]):
            z2, p2 = dirs[i + 1], points[i + 1]
            c = _unit(np.cross(z, z2))
            w = p2 - points[i]
            gap = float(np.dot(w, c))
            # Nearest points: solve (p_i + t z) - (p2 + u z2) normal to both directions.
            # 1 - b^2 = |z x z2|^2, computed from the cross product: for axes just above
            # the parallel threshold (1e-9) 1 - b * b rounds to 0.
            b = float(np.dot(z, z2))
            sin2 = float(np.dot(np.cross(z, z2), np.cross(z, z2)))
            t = (float(np.dot(w, z)) - b * float(np.dot(w, z2))) / sin2
            origin = points[i] + t * z
            x = c if abs(gap) <= MEET else c * math.copysign(1.0, gap)
        else:
            origin = _foot(meet, points[i], z)
            off = _perp(points[i + 1] - origin, z)
            x = _unit(off) if np.linalg.norm(off) > MEET else _x_towards(prev_x, z, ey)
        if i < n - 1 and float(np.dot(x, prev_x)) < -MEET:
            x = -x
        frames.append(_frame(origin, x, z))
        if i + 1 < n:
            meet = origin + float(np.dot(points[i + 1] - origin, x)) * x
    rows = []
    for i, ax in enumerate(axes):
        f0, f1 = frames[i], frames[i + 1]
        x0, z0, o0 = f0[:3, 0], f0[:3, 2], f0[:3, 3]
        x1, z1, o1 = f1[:3, 0], f1[:3, 2], f1[:3, 3]
        alpha = math.atan2(float(np.dot(np.cross(z0, z1), x0)), float(np.dot(z0, z1)))
        length = float(np.dot(o1 - o0, x0))
        offset = float(np.dot(o1 - o0, z1))
        theta = math.atan2(float(np.dot(np.cross(x0, x1), z1)), float(np.dot(x0, x1)))
        rows.append(
            DHRow(
                JointType(ax.joint_type),
                _snap_angle(alpha),
                _snap_length(length),
                _snap_length(offset),
                _snap_angle(theta),
                float(ax.lower),
                float(ax.upper),
                ax.name,
            )
        )
    table = DHTable(
        name=name,
        convention=Convention.MODIFIED,
        rows=tuple(rows),
        base=_snap_frame(frames[0]),
        tool=_snap_frame(np.linalg.inv(frames[-1]) @ tip),
        description=description,
    )
    return table.to_standard() if Convention(convention) is Convention.STANDARD else table


def axis_lines(chain: SerialChain, q: ArrayLike | None = None) -> tuple[list[AxisLine], FloatArray]:
    """The axis lines of a chain at ``q`` (default zero), and its tool pose there.

    Joint *i*'s axis is the ``z`` axis of modified DH frame *i*, through its origin.
    """
    q0 = np.zeros(chain.dof) if q is None else np.asarray(q, dtype=float)
    modified = SerialChain(chain.table.to_modified())
    frames = modified.fk_all(q0)
    out = []
    for i, row in enumerate(chain.table.rows):
        f = frames[i + 1]
        out.append(
            AxisLine(
                row.joint_type,
                (float(f[0, 3]), float(f[1, 3]), float(f[2, 3])),
                (float(f[0, 2]), float(f[1, 2]), float(f[2, 2])),
                row.lower,
                row.upper,
                row.name,
            )
        )
    return out, chain.fk(q0)
