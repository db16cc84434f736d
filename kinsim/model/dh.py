"""Denavit-Hartenberg tables: rows, tables, both conventions, model-file loading.

Two conventions are supported:

* ``modified`` (Craig): row *i* holds ``alpha_{i-1}, a_{i-1}, d_i, theta_i`` and the link
  transform is ``Rx(alpha) Dx(a) Rz(theta) Dz(d)``, as in the seed lecture;
* ``standard``: row *i* holds ``theta_i, d_i, a_i, alpha_i`` and the link transform is
  ``Rz(theta) Dz(d) Dx(a) Rx(alpha)``.

A revolute joint adds its variable to ``theta``; a prismatic joint adds it to ``d``.
Everything stored here is in SI units (m, rad); units are converted once, at loading
(:mod:`kinsim.model.modelfile`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from enum import Enum
from typing import Any

import numpy as np

from kinsim.errors import ParameterError
from kinsim.model.bounds import (
    MAX_JOINT_ANGLE,
    MAX_JOINT_EFFORT,
    MAX_JOINT_RATES,
    MAX_JOINTS,
    MAX_LENGTH,
    name_problem,
)
from kinsim.model.dynamics import LinkInertia
from kinsim.model.transforms import FloatArray, matrix_to_rpy, rpy_to_matrix, x_screw


class Convention(str, Enum):
    """DH convention of a table."""

    MODIFIED = "modified"
    STANDARD = "standard"


class JointType(str, Enum):
    """Joint type: revolute (sigma = 0) or prismatic (sigma = 1)."""

    REVOLUTE = "R"
    PRISMATIC = "P"


@dataclass(frozen=True)
class Frame:
    """A fixed rigid transform, stored as plain floats (row-major rotation, translation [m])."""

    rotation: tuple[float, ...] = (1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0)
    translation: tuple[float, float, float] = (0.0, 0.0, 0.0)

    @classmethod
    def from_xyz_rpy(cls, xyz: Any, rpy: Any) -> Frame:
        """Frame from position [m] and fixed-axis X-Y-Z roll, pitch, yaw [rad]."""
        r = rpy_to_matrix(np.asarray(rpy, dtype=float))
        return cls(tuple(float(v) for v in r.ravel()), tuple(float(v) for v in xyz))  # type: ignore[arg-type]

    @classmethod
    def from_matrix(cls, matrix: Any) -> Frame:
        """Frame from a 4x4 homogeneous transform."""
        m = np.asarray(matrix, dtype=float)
        return cls(tuple(float(v) for v in m[:3, :3].ravel()), tuple(float(v) for v in m[:3, 3]))  # type: ignore[arg-type]

    @property
    def matrix(self) -> FloatArray:
        """The 4x4 homogeneous transform (a new array)."""
        m = np.eye(4)
        m[:3, :3] = np.reshape(self.rotation, (3, 3))
        m[:3, 3] = self.translation
        return m

    @property
    def rpy(self) -> tuple[float, float, float]:
        """Fixed-axis X-Y-Z roll, pitch, yaw [rad]."""
        r = matrix_to_rpy(np.reshape(self.rotation, (3, 3)))
        return (float(r[0]), float(r[1]), float(r[2]))

    @property
    def is_identity(self) -> bool:
        """True when the transform is exactly the identity."""
        return self == Frame()

    def __matmul__(self, other: Frame) -> Frame:
        return Frame.from_matrix(self.matrix @ other.matrix)


@dataclass(frozen=True)
class DHRow:
    """One joint of a DH table, in SI units.

    In the modified convention ``alpha`` and ``a`` are those of the previous link
    (``alpha_{i-1}``, ``a_{i-1}``); in the standard convention they are link *i*'s own.
    """

    joint_type: JointType
    alpha: float
    """Link twist [rad]."""
    a: float
    """Link length [m]."""
    d: float
    """Link offset [m]; constant for R, added to the variable for P."""
    theta: float
    """Joint angle [rad]; constant for P, added to the variable for R."""
    lower: float = -math.pi
    """Lower joint limit [rad] (R) or stroke [m] (P)."""
    upper: float = math.pi
    """Upper joint limit [rad] (R) or stroke [m] (P)."""
    name: str = ""
    """Joint name; ``""`` means ``joint<i>`` (1-based)."""
    velocity: float = math.inf
    """Largest joint speed [rad/s | m/s]; ``inf`` where none is published."""
    acceleration: float = math.inf
    """Largest joint acceleration [rad/s^2 | m/s^2]; ``inf`` where none is published."""
    jerk: float = math.inf
    """Largest joint jerk [rad/s^3 | m/s^3]; ``inf`` where none is published."""
    torque: float = math.inf
    """The motor's joint torque limit [N m] (force [N] for P); ``inf`` where none is
    published."""
    armature: float | None = None
    """Rotor inertia reflected to the joint [kg m^2] (P: [kg]), ``J_m G^2``; ``None``: kinsim's
    default."""
    damping: float = 0.0
    """Viscous joint friction [N m s/rad] (P: [N s/m])."""
    friction: float = 0.0
    """Coulomb (dry) joint friction [N m] (P: [N])."""
    link: LinkInertia | None = None
    """The link after this joint: mass, centre of mass and inertia in modified-DH frame *k*
    (:mod:`kinsim.model.dynamics`), the same whatever the table's convention; ``None`` where
    none is given."""

    def __post_init__(self) -> None:
        try:
            object.__setattr__(self, "joint_type", JointType(self.joint_type))
        except ValueError:
            raise ParameterError(
                "DHRow.joint_type", f"expected 'R' or 'P', got {self.joint_type!r}"
            ) from None
        limit = MAX_LENGTH if self.is_prismatic else MAX_JOINT_ANGLE
        bounds = {"alpha": MAX_JOINT_ANGLE, "a": MAX_LENGTH, "d": MAX_LENGTH}
        bounds |= {"theta": MAX_JOINT_ANGLE, "lower": limit, "upper": limit}
        for key, bound in zip(("velocity", "acceleration", "jerk"), MAX_JOINT_RATES, strict=True):
            value = getattr(self, key)
            if not (value > 0.0 and (value <= bound or value == math.inf)):
                raise ParameterError(
                    f"DHRow.{key}",
                    f"expected a positive number of at most {bound:.6g} (or inf: none), "
                    f"got {value!r}",
                )
        for key, bound in bounds.items():
            value = getattr(self, key)
            if not math.isfinite(value):
                raise ParameterError(f"DHRow.{key}", f"expected a finite number, got {value!r}")
            if abs(value) > bound:
                raise ParameterError(
                    f"DHRow.{key}", f"expected a magnitude of at most {bound:.6g}, got {value!r}"
                )
        self._check_dynamics()
        if self.name and name_problem(self.name):
            raise ParameterError("DHRow.name", name_problem(self.name))
        if self.lower > self.upper:
            raise ParameterError(
                "DHRow.lower", f"expected lower <= upper, got {self.lower} > {self.upper}"
            )

    def _check_dynamics(self) -> None:
        bound = MAX_JOINT_EFFORT
        torque = self.torque
        if not (torque > 0.0 and (torque <= bound or torque == math.inf)):
            raise ParameterError(
                "DHRow.torque",
                f"expected a positive number of at most {bound:.6g} (or inf: none), got {torque!r}",
            )
        keys = ("damping", "friction") + (() if self.armature is None else ("armature",))
        for key in keys:
            value = getattr(self, key)
            if not (math.isfinite(value) and 0.0 <= value <= bound):
                raise ParameterError(
                    f"DHRow.{key}",
                    f"expected a finite number in [0, {bound:.6g}], got {value!r}",
                )
        if self.link is not None and not isinstance(self.link, LinkInertia):
            raise ParameterError(
                "DHRow.link", f"expected a LinkInertia or None, got {type(self.link).__name__}"
            )

    @property
    def is_prismatic(self) -> bool:
        """True for a prismatic joint."""
        return self.joint_type is JointType.PRISMATIC


@dataclass(frozen=True)
class DHTable:
    """A robot as a DH table: joints base to tip, and fixed base and tool frames.

    ``base`` is ``world_T_frame0``; ``tool`` is ``frameN_T_tool``. ``ready`` is a
    recognisable ready pose [rad, m] for pictures (the MuJoCo model's ``home`` keyframe);
    empty when the file gives none. It is not the IK's reference (that is the zero pose).
    """

    name: str
    convention: Convention
    rows: tuple[DHRow, ...]
    base: Frame = field(default_factory=Frame)
    tool: Frame = field(default_factory=Frame)
    description: str = ""
    ready: tuple[float, ...] = ()

    def __post_init__(self) -> None:
        try:
            object.__setattr__(self, "convention", Convention(self.convention))
        except ValueError:
            raise ParameterError(
                "DHTable.convention", f"expected 'modified' or 'standard', got {self.convention!r}"
            ) from None
        object.__setattr__(self, "rows", tuple(self.rows))
        object.__setattr__(self, "ready", tuple(float(v) for v in self.ready))
        if not self.rows:
            raise ParameterError("DHTable.rows", "expected at least one joint")
        # ``ready`` is checked against the joints where a file gives it (a mistake there is
        # the user's); a table derived from another (new limits, fewer rows) may leave it
        # stale: the MuJoCo model then falls back to zero (serial_model.home_q).
        if not all(math.isfinite(v) for v in self.ready):
            raise ParameterError("DHTable.ready", "expected finite numbers")
        if len(self.rows) > MAX_JOINTS:
            raise ParameterError(
                "DHTable.rows", f"expected at most {MAX_JOINTS} joints, got {len(self.rows)}"
            )
        if name_problem(self.name):
            raise ParameterError("DHTable.name", name_problem(self.name))
        for key in ("base", "tool"):
            frame = getattr(self, key)
            values = (*frame.rotation, *frame.translation)
            if (
                not all(math.isfinite(v) for v in values)
                or max(abs(v) for v in frame.translation) > MAX_LENGTH
            ):
                raise ParameterError(
                    f"DHTable.{key}", f"expected a finite frame within {MAX_LENGTH:g} m"
                )

    @property
    def dof(self) -> int:
        """Number of joints."""
        return len(self.rows)

    @property
    def joint_types(self) -> str:
        """Joint types base to tip, e.g. ``"RRPRRR"``."""
        return "".join(r.joint_type.value for r in self.rows)

    @property
    def torque_limits(self) -> FloatArray:
        """``(dof,)`` joint torque limits [N m] (force [N] for P); ``inf`` where none."""
        return np.array([r.torque for r in self.rows], dtype=float)

    @property
    def has_dynamics(self) -> bool:
        """True when every row has a link inertia (:attr:`DHRow.link`)."""
        return all(r.link is not None for r in self.rows)

    @property
    def links(self) -> tuple[LinkInertia | None, ...]:
        """Each row's link inertia, in modified-DH frame *k* (``None`` where none)."""
        return tuple(r.link for r in self.rows)

    @property
    def moving_mass(self) -> float:
        """Sum of the link masses [kg] (the links that move: every row's ``link``)."""
        return float(sum(r.link.mass for r in self.rows if r.link is not None))

    @property
    def joint_names(self) -> tuple[str, ...]:
        """Joint names, ``joint1`` ... where the file gives none."""
        return tuple(r.name or f"joint{i + 1}" for i, r in enumerate(self.rows))

    def to_modified(self) -> DHTable:
        """The same robot in the modified convention; the tool pose is unchanged.

        Link inertias are kept as they are: they are stored in modified-DH frame *k*, which
        both conventions share.

        ``Rz Dz Dx Rx`` products regroup into ``Rx Dx Rz Dz`` products shifted by one row;
        the last link's ``Dx(a_n) Rx(alpha_n)`` moves into the tool frame.
        """
        if self.convention is Convention.MODIFIED:
            return self
        rows = []
        prev_alpha, prev_a = 0.0, 0.0
        for r in self.rows:
            rows.append(replace(r, alpha=prev_alpha, a=prev_a))
            prev_alpha, prev_a = r.alpha, r.a
        tool = Frame.from_matrix(x_screw(prev_alpha, prev_a) @ self.tool.matrix)
        return replace(self, convention=Convention.MODIFIED, rows=tuple(rows), tool=tool)

    def to_standard(self) -> DHTable:
        """The same robot in the standard convention; the tool pose is unchanged (link
        inertias too: see :meth:`to_modified`).

        The first row's ``Rx(alpha_0) Dx(a_0)`` moves into the base frame.
        """
        if self.convention is Convention.STANDARD:
            return self
        rows = []
        for i, r in enumerate(self.rows):
            nxt = self.rows[i + 1] if i + 1 < len(self.rows) else None
            rows.append(replace(r, alpha=nxt.alpha if nxt else 0.0, a=nxt.a if nxt else 0.0))
        first = self.rows[0]
        base = Frame.from_matrix(self.base.matrix @ x_screw(first.alpha, first.a))
        return replace(self, convention=Convention.STANDARD, rows=tuple(rows), base=base)
