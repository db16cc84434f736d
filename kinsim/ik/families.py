"""Robot families with a closed-form IK, recognised from the geometry of the DH table.

A family is recognised from the twists, lengths and offsets of the table brought to the
modified convention, never from the robot's name, so a user's own arm of the same shape
(a PUMA-like arm with other lengths, say) gets the same closed form.

Each family module (:mod:`kinsim.ik.planar`, :mod:`kinsim.ik.puma`,
:mod:`kinsim.ik.stanford`) offers ``match(table) -> ClosedForm | None``. A closed form
maps a batch of targets ``world_T_tool`` ``(M, 4, 4)`` to candidate joint vectors
``(M, K, dof)``: column ``k`` is the same branch for every target.
"""

from __future__ import annotations

import math
import weakref
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from kinsim.dh import DHTable, _cos_sin
from kinsim.transforms import FloatArray, inverse

if TYPE_CHECKING:
    from kinsim.robot import Robot

# Tolerance on a twist or a length being exactly the value a family needs [rad], [m].
GEOMETRY_TOL = 1e-12


@dataclass(frozen=True)
class Candidates:
    """Raw closed-form output for ``M`` targets and ``K`` branches."""

    q: FloatArray
    """``(M, K, dof)`` joint vectors (finite; 0.0 where ``ok`` is False)."""
    ok: np.ndarray
    """``(M, K)`` bool: the branch's equations have a real solution."""
    singular: np.ndarray
    """``(M,)`` bool: boundary or singular pose (a representative set is returned)."""


SolveFn = Callable[[FloatArray, FloatArray | None], Candidates]


@dataclass(frozen=True)
class ClosedForm:
    """A closed-form solver bound to one table."""

    method: str
    """e.g. ``"closed-form:puma"``."""
    branches: tuple[str, ...]
    """Label of each candidate column."""
    solve: SolveFn
    """``solve(targets (M, 4, 4), q_ref (M, dof) | None) -> Candidates``."""


def link(alpha: float, a: float, theta: float, d: float) -> FloatArray:
    """Modified-DH link transform ``Rx(alpha) Dx(a) Rz(theta) Dz(d)`` (4x4)."""
    ca, sa = _cos_sin(alpha)
    ct, st = _cos_sin(theta)
    return np.array(
        [
            [ct, -st, 0.0, a],
            [st * ca, ct * ca, -sa, -sa * d],
            [st * sa, ct * sa, ca, ca * d],
            [0.0, 0.0, 0.0, 1.0],
        ]
    )


def is_angle(value: float, target_deg: float) -> bool:
    """True when ``value`` [rad] equals ``target_deg`` modulo 360 deg."""
    diff = math.remainder(value - math.radians(target_deg), 2.0 * math.pi)
    return abs(diff) <= GEOMETRY_TOL


def is_zero(value: float) -> bool:
    """True when a length [m] is zero for the purpose of family detection."""
    return abs(value) <= GEOMETRY_TOL


def inner_map(pre: FloatArray, post: FloatArray) -> Callable[[FloatArray], FloatArray]:
    """``targets -> pre^-1 @ targets @ post^-1`` for ``(M, 4, 4)``, skipping identities."""
    pre_inv, post_inv = inverse(pre), inverse(post)
    eye = np.eye(4)
    left = None if np.array_equal(pre_inv, eye) else pre_inv
    right = None if np.array_equal(post_inv, eye) else post_inv

    def apply(targets: FloatArray) -> FloatArray:
        out = targets if left is None else left @ targets
        return out if right is None else out @ right

    return apply


def ends(table: DHTable) -> tuple[FloatArray, FloatArray]:
    """Constant transforms before joint 1 and after the last joint's rotation.

    ``pre = base Rx(alpha_0) Dx(a_0) [Dz(d_1) if joint 1 is revolute]`` and
    ``post = [Dz(d_n) if joint n is revolute] tool``; the chain between them starts and
    ends with a bare ``Rz`` (or ``Dz``) of the first and last joint.
    """
    first, last = table.rows[0], table.rows[-1]
    pre = table.base.matrix @ link(first.alpha, first.a, 0.0, 0.0)
    if not first.is_prismatic:
        pre = pre @ link(0.0, 0.0, 0.0, first.d)
    post = table.tool.matrix
    if not last.is_prismatic:
        post = link(0.0, 0.0, 0.0, last.d) @ post
    return pre, post


_MATCHERS: list[Callable[[DHTable], ClosedForm | None]] = []
_CACHE: weakref.WeakKeyDictionary[Robot, ClosedForm | None] = weakref.WeakKeyDictionary()


def closed_form(robot: Robot) -> ClosedForm | None:
    """The closed form for ``robot``'s geometry, or None (then IK is numeric)."""
    if robot in _CACHE:
        return _CACHE[robot]
    if not _MATCHERS:
        from kinsim.ik import planar, puma, stanford

        _MATCHERS.extend([planar.match, puma.match, stanford.match])
    table = robot.table.to_modified()
    found = None
    for matcher in _MATCHERS:
        found = matcher(table)
        if found is not None:
            break
    _CACHE[robot] = found
    return found
