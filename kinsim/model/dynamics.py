"""The mass of a link: its mass, centre of mass and inertia tensor, in one DH frame.

Frame contract: inside kinsim, a :class:`LinkInertia` of row *k* of a
:class:`~kinsim.model.dh.DHTable` (whatever the table's convention) is expressed in the
**modified-DH frame k**, the frame of the link after joint *k* whose origin lies on joint
axis *k* and whose z axis is that axis (the MuJoCo body ``link<k>`` built from
:meth:`~kinsim.model.dh.DHTable.to_modified`). That frame is fixed to the link and does not
move when a table is converted between conventions, so conversions leave the inertias as
they are. Makers who publish in the standard convention (UR, Corke) give theirs in the
standard frame *k*, at the link's distal end: ``std_frame_k = mod_frame_k Dx(a_k) Rx(alpha_k)``
with ``a_k, alpha_k`` of standard row *k*; :func:`standard_to_modified` and
:func:`modified_to_standard` move an inertia between the two.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from kinsim.errors import ParameterError
from kinsim.model.bounds import MAX_LENGTH, MAX_MASS
from kinsim.model.transforms import FloatArray, exact_cos_sin

MAX_INERTIA = MAX_MASS * MAX_LENGTH**2
"""Largest magnitude of an inertia entry [kg m^2]."""


def _rx(alpha: float) -> FloatArray:
    c, s = exact_cos_sin(alpha)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def inertia_matrix(inertia: Any) -> FloatArray:
    """The symmetric 3x3 matrix of ``(ixx, iyy, izz, ixy, ixz, iyz)`` [kg m^2]."""
    ixx, iyy, izz, ixy, ixz, iyz = (float(v) for v in inertia)
    return np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])


def inertia_tuple(matrix: Any) -> tuple[float, float, float, float, float, float]:
    """``(ixx, iyy, izz, ixy, ixz, iyz)`` of a 3x3 matrix (its symmetric part) [kg m^2]."""
    m = np.asarray(matrix, dtype=float)
    m = 0.5 * (m + m.T)
    return (
        float(m[0, 0]),
        float(m[1, 1]),
        float(m[2, 2]),
        float(m[0, 1]),
        float(m[0, 2]),
        float(m[1, 2]),
    )


def inertia_problem(inertia: Any) -> str:
    """Why ``(ixx, iyy, izz, ixy, ixz, iyz)`` [kg m^2] is not an inertia about a centre of
    mass, or ``""`` when it is: finite, within :data:`MAX_INERTIA`, positive definite.

    The triangle inequality (``ixx + iyy >= izz`` ...) is not required: several vendor
    files break it by a little, and MuJoCo's ``balanceinertia`` repairs them
    (:func:`satisfies_triangle_inequality` says whether it holds).
    """
    values = tuple(inertia)
    if len(values) != 6:
        return f"expected 6 numbers (ixx, iyy, izz, ixy, ixz, iyz), got {len(values)}"
    if not all(isinstance(v, int | float) and math.isfinite(v) for v in values):
        return f"expected finite numbers, got {values!r}"
    if max(abs(v) for v in values) > MAX_INERTIA:
        return f"expected magnitudes of at most {MAX_INERTIA:.6g} kg m^2, got {values!r}"
    smallest = float(np.linalg.eigvalsh(inertia_matrix(values))[0])
    if not smallest > 0.0:
        return (
            "expected a positive definite inertia matrix, got one whose smallest principal "
            f"moment is {smallest:.6g} kg m^2"
        )
    return ""


def satisfies_triangle_inequality(inertia: Any, tolerance: float = 1e-12) -> bool:
    """True when the principal moments ``A, B, C`` of ``inertia`` satisfy ``A + B >= C``
    (each pair against the third), as every rigid body's do; ``tolerance`` is relative."""
    moments = np.sort(np.linalg.eigvalsh(inertia_matrix(inertia)))
    return bool(moments[0] + moments[1] >= moments[2] * (1.0 - tolerance))


@dataclass(frozen=True)
class LinkInertia:
    """The mass of one link, in the modified-DH frame of the link (see the module).

    Attributes:
        mass: Mass [kg], positive.
        com: Centre of mass [m], in modified-DH frame *k*.
        inertia: ``(ixx, iyy, izz, ixy, ixz, iyz)`` about the centre of mass, axes of
            modified-DH frame *k* [kg m^2]; positive definite.
        source: Where the figures come from (free text).
    """

    mass: float
    com: tuple[float, float, float]
    inertia: tuple[float, float, float, float, float, float]
    source: str = ""

    def __post_init__(self) -> None:
        mass = self.mass
        if isinstance(mass, bool) or not isinstance(mass, int | float):
            raise ParameterError("LinkInertia.mass", f"expected a number of kg, got {mass!r}")
        if not (math.isfinite(mass) and 0.0 < mass <= MAX_MASS):
            raise ParameterError(
                "LinkInertia.mass",
                f"expected a positive finite number of kg, at most {MAX_MASS:.6g}, got {mass!r}",
            )
        object.__setattr__(self, "mass", float(mass))
        com = tuple(self.com)
        if len(com) != 3 or not all(
            isinstance(v, int | float) and math.isfinite(v) and abs(v) <= MAX_LENGTH for v in com
        ):
            raise ParameterError(
                "LinkInertia.com", f"expected 3 finite numbers within {MAX_LENGTH:g} m, got {com!r}"
            )
        object.__setattr__(self, "com", tuple(float(v) for v in com))
        problem = inertia_problem(self.inertia)
        if problem:
            raise ParameterError("LinkInertia.inertia", problem)
        object.__setattr__(self, "inertia", tuple(float(v) for v in self.inertia))
        if not isinstance(self.source, str):
            raise ParameterError("LinkInertia.source", f"expected text, got {self.source!r}")

    @property
    def matrix(self) -> FloatArray:
        """The 3x3 inertia matrix about the centre of mass [kg m^2] (a new array)."""
        return inertia_matrix(self.inertia)

    @property
    def satisfies_triangle_inequality(self) -> bool:
        """True when the principal moments satisfy ``A + B >= C`` (MuJoCo refuses the
        inertia otherwise unless ``balanceinertia`` is on)."""
        return satisfies_triangle_inequality(self.inertia)

    def moved(self, rotation: Any, translation: Any = (0.0, 0.0, 0.0)) -> LinkInertia:
        """The same link seen from another frame: ``p' = R p + t`` and ``I' = R I R^T``.

        Args:
            rotation: This frame's axes in the new frame (3x3).
            translation: This frame's origin in the new frame [m].
        """
        r = np.asarray(rotation, dtype=float)
        com = r @ np.asarray(self.com) + np.asarray(translation, dtype=float)
        return LinkInertia(
            self.mass,
            (float(com[0]), float(com[1]), float(com[2])),
            inertia_tuple(r @ self.matrix @ r.T),
            self.source,
        )


def standard_to_modified(link: LinkInertia, alpha: float, a: float) -> LinkInertia:
    """A link's inertia given in standard-DH frame *k* moved to modified-DH frame *k*.

    ``com_mod = Dx(a_k) Rx(alpha_k) com_std`` and ``I_mod = R I_std R^T``, ``R = Rx(alpha_k)``,
    with ``alpha_k`` [rad] and ``a_k`` [m] of the same standard row.
    """
    return link.moved(_rx(alpha), (a, 0.0, 0.0))


def modified_to_standard(link: LinkInertia, alpha: float, a: float) -> LinkInertia:
    """The inverse of :func:`standard_to_modified` (``alpha_k`` [rad], ``a_k`` [m] of
    standard row *k*)."""
    r = _rx(alpha).T
    return link.moved(r, -(r @ np.array([a, 0.0, 0.0])))
