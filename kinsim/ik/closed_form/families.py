"""What the closed-form families share: their result types and geometry tests.

:mod:`kinsim.ik.closed_form.planar` (numpy) offers ``match(table) -> ClosedForm | None`` whose
``solve`` maps a batch of targets ``world_T_tool`` ``(M, 4, 4)`` to candidate joint
vectors ``(M, K, dof)``; :mod:`kinsim.ik.closed_form.geometric` (compiled, 6-joint arms) offers
``match(chain)`` whose ``verified`` also wraps and verifies them. Either way column ``k``
is the same branch for every target. :mod:`kinsim.ik.closed` tries them in turn.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np

from kinsim.model.dh import DHTable
from kinsim.model.transforms import FloatArray, dh_link, inverse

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
class Verified:
    """Compiled closed-form output, already wrapped into the limits and verified."""

    q: FloatArray
    """``(M, K, dof)`` joint vectors, one candidate per branch."""
    verified: np.ndarray
    """``(M, K)`` bool: FK of ``q`` within the verification tolerance of the target."""
    close: np.ndarray
    """``(M, K)`` bool: not verified, but close enough to polish by Newton steps."""
    position_error: FloatArray
    """``(M, K)`` [m]."""
    rotation_error: FloatArray
    """``(M, K)`` [rad]."""
    within: np.ndarray
    """``(M, K)`` bool: ``q`` within the joint limits."""
    singular: np.ndarray
    """``(M,)`` bool: boundary or singular pose."""
    rigid: np.ndarray
    """``(M,)`` bool: the target is a rigid transform (else it was not solved)."""


VerifiedFn = Callable[[FloatArray, FloatArray | None], Verified]


OneFn = Callable[[FloatArray, FloatArray | None], "tuple[int, bool, int, int, FloatArray]"]
"""A single-target solver ``(target (4, 4), ref (dof,) | None) -> (code, singular, count,
within, out)``, both arrays C-contiguous float64: ``out[:count]`` the sorted solutions;
code 0 done, else the general path must answer."""


class OneKernel(NamedTuple):
    """A compiled single-target solver bound to one arm:
    ``entry(family, geometry, target (4, 4), ref (dof,), has_ref, out (rows, WIDTH)) ->
    (code, singular, count, within)``, or with a ``scratch`` ``entry(family, geometry,
    target, ref, has_ref, block (slots, 2, rows, WIDTH), slot, scratch)`` writing into
    ``block[slot]`` and answering one int (minus the code, else
    :func:`kinsim.ik.solution.packed`;
    :func:`kinsim.ik.closed_form.six_dof.solve_sorted`); the
    compiled entry point (no type dispatch), ``target`` and ``ref`` C-contiguous float64;
    code 0 done, else the general path must answer."""

    entry: Callable[..., Any]
    """The 4-tuple answer without a scratch, the packed int with one."""
    family: int
    geometry: FloatArray
    rows: int
    """Rows of ``out`` (the sorted solutions first, then the kernel's scratch), or of a
    block's ``[slot, 0]`` and ``[slot, 1]``."""
    scratch: FloatArray | None = None
    """The kernel's work space, kept with the arm and passed last (None: it takes none).
    Compiled code holds the GIL: two threads never share it at once."""


@dataclass(frozen=True)
class DeferredOne:
    """A single-target solver made on its first use (:func:`kinsim.ik.solve_one.one_pose`):
    finding a compiled kernel's entry point compiles it, seconds on an empty cache, which
    a run that never solves one pose on its own should not pay."""

    make: Callable[[], OneKernel | None]


@dataclass(frozen=True)
class ClosedForm:
    """A closed-form solver bound to one table: ``solve`` (numpy, candidates only) or the
    compiled ``verified`` (wrapping and verification included) with its single-target
    path ``one``."""

    method: str
    """e.g. ``"closed-form:planar_3r"``."""
    branches: tuple[str, ...]
    """Label of each candidate column."""
    solve: SolveFn | None
    """``solve(targets (M, 4, 4), q_ref (M, dof) | None) -> Candidates``."""
    verified: VerifiedFn | None = None
    """``verified(targets, q_ref) -> Verified``."""
    one: OneKernel | OneFn | DeferredOne | None = None
    """The single-target solver (a compiled kernel called directly, or a function; or one
    made on first use), whose ``out[:count]`` are sorted as :func:`kinsim.ik.solve.solve`
    returns them (see :func:`kinsim.ik.solve_one.one_pose`)."""
    singular_check: bool = False
    """The solver does not flag singular targets: the Jacobian of each solution is
    tested instead (as for numeric results)."""


def length_scale(table: DHTable) -> float:
    """The arm's length scale [m] (``sum |a| + |d|``, at least 1 mm): tolerances on lengths
    are relative to it, so that a tiny arm and a huge one are judged alike."""
    return max(sum(abs(r.a) + abs(r.d) for r in table.rows), 1e-3)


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
    pre = table.base.matrix @ dh_link(first.alpha, first.a, 0.0, 0.0)
    if not first.is_prismatic:
        pre = pre @ dh_link(0.0, 0.0, 0.0, first.d)
    post = table.tool.matrix
    if not last.is_prismatic:
        post = dh_link(0.0, 0.0, 0.0, last.d) @ post
    return pre, post
