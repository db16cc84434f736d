"""What calibration identifies: every DH parameter of a table, the base and tool
transforms, and a Hayati parameter where consecutive axes are nearly parallel.

Internally every table is in the modified convention (the chain's own walk, exact for a
standard table: :meth:`~kinsim.model.dh.DHTable.to_modified`). Row ``r`` of the walk is

    ``Rx(alpha) Dx(a) Ry(beta) Rz(theta [+ q]) Dz(d [+ q])``

where ``beta`` (Hayati 1983) is present only where axes ``r - 1`` and ``r`` are nearly
parallel (``|sin alpha| < sin`` :data:`PARALLEL_TWIST`). There the common normal, and so
``d`` of row ``r - 1`` that places it along axis ``r - 1``, is ill-defined: a tilt of
axis ``r`` about the normal's perpendicular moves it metres away. That ``d`` is held at
its nominal value and ``beta``, a rotation about the perpendicular, takes its place: a
well-conditioned description of the same lines (a PUMA 560's axes 2 and 3, a UR's 2, 3,
4). A DH table cannot hold ``beta``: the written table drops it (see
:func:`kinsim.calibration.identify.calibrate`).

The base is ``world_T_frame0 = base_nominal Dxyz(x, y, z) Rx(rx) Ry(ry) Rz(rz)`` and the
tool ``frameN_T_tool = tool_nominal Dxyz(x, y, z) Rx(rx) Ry(ry) Rz(rz)``: translations
along the nominal frame's own axes [m], rotations about its (moving) axes [rad]; exact,
not linearised, and far from any gimbal lock for the small changes calibration makes.
The tool's rotation moves no point of the tool (it turns about the tool point), so with
position-only measurements its three angles have no effect at all.

Parameters are named as the user reads the table: ``<joint>.<field>`` in the table's own
convention (a standard table's ``alpha``, ``a`` of row ``k`` are the walk's row
``k + 1``), ``base.x`` ... ``base.rz``, ``tool.x`` ... ``tool.rz``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from enum import Enum

import numpy as np

from kinsim.model.dh import Convention, DHTable, Frame
from kinsim.model.transforms import FloatArray, inverse, x_screw

PARALLEL_TWIST = math.radians(5.0)
"""Consecutive axes whose twist is within this of 0 or 180 deg are nearly parallel [rad]:
``beta`` replaces the ill-conditioned ``d``."""

FRAME_FIELDS = ("x", "y", "z", "rx", "ry", "rz")
"""The six parameters of the base and of the tool, in order."""


class Kind(str, Enum):
    """What a parameter measures."""

    LENGTH = "length"
    ANGLE = "angle"


@dataclass(frozen=True)
class Parameter:
    """One candidate parameter of the identification.

    Attributes:
        name: ``joint2.d``, ``joint3.beta``, ``base.x``, ``tool.rz``.
        kind: Length [m] or angle [rad].
        group: ``"base"``, ``"joint"`` or ``"tool"``.
        row: The walk's (modified) row, 0-based; -1 for the base and the tool.
        field: ``alpha``, ``a``, ``beta``, ``theta``, ``d`` or one of :data:`FRAME_FIELDS`.
        nominal: The table's value [m | rad]; 0 for ``beta`` and the frames' changes.
    """

    name: str
    kind: Kind
    group: str
    row: int
    field: str
    nominal: float


@dataclass(frozen=True)
class Held:
    """A parameter held at its nominal value by construction (not by the data).

    Attributes:
        name: The parameter, named as in :class:`Parameter`.
        reason: Why, in words.
    """

    name: str
    reason: str


_ROW_FIELDS = ("alpha", "a", "beta", "theta", "d")


class ParameterSpace:
    """The candidate parameters of one table and the map from their values to a table.

    Values are a vector ``x`` of changes from the nominal, one per
    :attr:`parameters` entry, in SI units. Parameters are in priority order: where the
    measurements cannot tell two apart, the later one is held
    (:mod:`kinsim.calibration.identifiability`): the base first, then the joints base to
    tip, then the tool. So a base ``z`` and a ``d1`` that move the tool alike keep the
    base's, and the tool's ``z`` gives way to the last joint's ``d``.

    Attributes:
        table: The nominal table, as written.
        parameters: Every candidate, in priority order.
        held: Parameters of the table that are not candidates (Hayati's ``d``; a standard
            table's first twist and length, which are the base's).
        hayati: ``(n,)`` bool: row ``r`` of the walk carries ``beta``.
        alpha, a, theta, d: ``(n,)`` the walk's nominal values [rad, m].
        prismatic: ``(n,)`` bool.
        base: ``world_T_frame0`` nominal (4x4).
        tool: ``frameN_T_tool`` nominal of the walk (4x4): for a standard table it
            includes the last row's ``Dx(a_n) Rx(alpha_n)``.
    """

    def __init__(self, table: DHTable, hayati: bool = True) -> None:
        self.table = table
        modified = table.to_modified()
        rows = modified.rows
        n = len(rows)
        standard = table.convention is Convention.STANDARD
        self.alpha = np.array([r.alpha for r in rows])
        self.a = np.array([r.a for r in rows])
        self.theta = np.array([r.theta for r in rows])
        self.d = np.array([r.d for r in rows])
        self.prismatic = np.array([r.is_prismatic for r in rows])
        self.base = modified.base.matrix
        self.tool = modified.tool.matrix
        for arr in (self.alpha, self.a, self.theta, self.d, self.prismatic, self.base, self.tool):
            arr.setflags(write=False)
        names = table.joint_names
        parallel = np.abs(np.sin(self.alpha)) < math.sin(PARALLEL_TWIST)
        parallel[0] = False
        self.hayati = parallel & hayati
        self.hayati.setflags(write=False)
        params: list[Parameter] = [
            Parameter(f"base.{f}", Kind.LENGTH if i < 3 else Kind.ANGLE, "base", -1, f, 0.0)
            for i, f in enumerate(FRAME_FIELDS)
        ]
        held: list[Held] = []
        for r in range(n):
            for f in _ROW_FIELDS:
                if f == "beta" and not self.hayati[r]:
                    continue
                # The walk's twist and length of row r are link r - 1's in a standard table.
                if f in ("alpha", "a", "beta") and standard:
                    if r == 0:
                        continue  # zero, and the base's
                    label = f"{names[r - 1]}.{f}"
                else:
                    label = f"{names[r]}.{f}"
                if f == "d" and r + 1 < n and self.hayati[r + 1]:
                    nxt = f"{names[r] if standard else names[r + 1]}.beta"
                    held.append(
                        Held(
                            label,
                            f"axes {r + 1} and {r + 2} are nearly parallel: the common "
                            f"normal's place is ill-conditioned; {nxt} (Hayati) instead",
                        )
                    )
                    continue
                nominal = 0.0 if f == "beta" else float(getattr(self, f)[r])
                kind = Kind.LENGTH if f in ("a", "d") else Kind.ANGLE
                params.append(Parameter(label, kind, "joint", r, f, nominal))
        params += [
            Parameter(f"tool.{f}", Kind.LENGTH if i < 3 else Kind.ANGLE, "tool", -1, f, 0.0)
            for i, f in enumerate(FRAME_FIELDS)
        ]
        self.parameters = tuple(params)
        self.held = tuple(held)
        self.dof = n
        self._index = {(p.group, p.row, p.field): k for k, p in enumerate(params)}
        # A standard table's last row keeps its own twist and length: they are part of
        # the walk's tool (identified there), written back into the table's tool.
        last = table.rows[-1]
        self._std_tail = x_screw(last.alpha, last.a) if standard else None

    @property
    def size(self) -> int:
        """Number of candidate parameters."""
        return len(self.parameters)

    @property
    def names(self) -> tuple[str, ...]:
        """Every candidate's name, in order."""
        return tuple(p.name for p in self.parameters)

    def index(self, group: str, row: int, field: str) -> int | None:
        """Position of a parameter in the vector, or None where it is not a candidate."""
        return self._index.get((group, row, field))

    def row_values(self, x: FloatArray) -> tuple[FloatArray, ...]:
        """The walk's ``alpha, a, beta, theta, d`` ``(n,)`` each at changes ``x``."""
        out = []
        for f in _ROW_FIELDS:
            nominal = np.zeros(self.dof) if f == "beta" else np.array(getattr(self, f), float)
            for r in range(self.dof):
                k = self.index("joint", r, f)
                if k is not None:
                    nominal[r] += x[k]
            out.append(nominal)
        return tuple(out)

    def frame_values(self, x: FloatArray, group: str) -> FloatArray:
        """``(6,)`` the base's or the tool's changes ``x, y, z, rx, ry, rz`` in ``x``."""
        k = self.index(group, -1, "x")
        assert k is not None
        return np.asarray(x[k : k + 6], dtype=float)

    def base_matrix(self, x: FloatArray) -> FloatArray:
        """``world_T_frame0`` at changes ``x``."""
        return self.base @ frame_change(self.frame_values(x, "base"))

    def tool_matrix(self, x: FloatArray) -> FloatArray:
        """The walk's ``frameN_T_tool`` at changes ``x``."""
        return self.tool @ frame_change(self.frame_values(x, "tool"))

    def table_at(self, x: FloatArray, name: str) -> DHTable:
        """The DH table at changes ``x`` (``beta`` must be zero: a table cannot hold it),
        in the nominal table's convention, its joints' names, limits and dynamics kept.

        Raises:
            ValueError: a ``beta`` is not zero.
        """
        alpha, a, beta, theta, d = self.row_values(x)
        if np.any(beta != 0.0):
            raise ValueError("a DH table cannot hold a Hayati beta; fix beta at zero first")
        rows = list(self.table.rows)
        standard = self.table.convention is Convention.STANDARD
        for r in range(self.dof):
            rows[r] = replace(rows[r], theta=float(theta[r]), d=float(d[r]))
            if standard:
                if r >= 1:
                    rows[r - 1] = replace(rows[r - 1], alpha=float(alpha[r]), a=float(a[r]))
            else:
                rows[r] = replace(rows[r], alpha=float(alpha[r]), a=float(a[r]))
        tool = self.tool_matrix(x)
        if self._std_tail is not None:
            tool = inverse(self._std_tail) @ tool
        return replace(
            self.table,
            name=name,
            rows=tuple(rows),
            base=Frame.from_matrix(self.base_matrix(x)),
            tool=Frame.from_matrix(tool),
        )


def _rot(axis: int, angle: float) -> FloatArray:
    c, s = math.cos(angle), math.sin(angle)
    i, j = [(1, 2), (2, 0), (0, 1)][axis]
    m = np.eye(4)
    m[i, i], m[i, j], m[j, i], m[j, j] = c, -s, s, c
    return m


def frame_change(v: FloatArray) -> FloatArray:
    """``Dxyz(v[0:3]) Rx(v[3]) Ry(v[4]) Rz(v[5])`` (4x4)."""
    m = _rot(0, float(v[3])) @ _rot(1, float(v[4])) @ _rot(2, float(v[5]))
    m[:3, 3] = v[:3]
    return m
