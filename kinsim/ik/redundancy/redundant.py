"""7-joint arms as families of closed forms: one joint parameterises the self-motion.

Fixing the last joint (``q7``) or the first (``q1``) of a 7-joint arm leaves a 6-joint
chain whose axis lines do not move with the fixed value: only the target does. Where that
chain has a closed form (:func:`kinsim.ik.closed_form.geometric.bind`, read from its base or
from its
tool), every value of the parameter gives every branch in one compiled call. The Panda is
such an arm with ``q7`` fixed (axes 1-3 meet: a spherical shoulder, and 5 meets 6), as in
the published analytic Panda solutions.

With ``T = exp(xi_1 q_1) ... exp(xi_7 q_7) M``:

* parameter ``q7 = v``: ``exp(xi_1 q_1) ... exp(xi_6 q_6) = T M^-1 E_7(v)^-1``;
* parameter ``q1 = v``: ``exp(xi_2 q_2) ... exp(xi_7 q_7) = E_1(v)^-1 T M^-1``;

``E_j(v)`` the motion of joint ``j`` by ``v`` about (or along) its line. Every candidate
is then checked by the arm's own DH forward kinematics (:func:`kinsim.ik.numeric.lm.pose_errors`)
against ``T`` to 1e-9 m / 1e-9 rad, and its 2 pi representatives chosen within the joint
ranges as for every other closed form.
"""

from __future__ import annotations

import math
import weakref
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from kinsim.errors import ParameterError, ShapeError, TargetError
from kinsim.ik.closed_form import six_dof
from kinsim.ik.closed_form.geometric import Binding, bind
from kinsim.ik.closed_form.poe import Axes, axes_of
from kinsim.ik.closed_form.subproblems import mat, mm, rot_cs, transpose
from kinsim.ik.numeric import lm
from kinsim.ik.numeric.solver import kernel_chain
from kinsim.ik.rules import POSITION_TOL, ROTATION_TOL
from kinsim.ik.solution import built
from kinsim.model.chain import SerialChain
from kinsim.model.jit import njit
from kinsim.model.transforms import RIGID_TOLERANCE, FloatArray, inverse, rigid_problem


@dataclass(frozen=True)
class Redundancy:
    """How a 7-joint arm's solutions are parameterised, and the closed form of the rest."""

    joint: int
    """Index of the parameter joint (0: ``q1``, 6: ``q7``)."""
    name: str
    """Its joint name."""
    binding: Binding
    """The closed form of the other six joints (tool at the identity)."""
    line: tuple[FloatArray, FloatArray, bool]
    """The parameter joint's direction, a point of it (world, at zero), prismatic."""
    zero_inv: FloatArray
    """``M^-1``: the inverse of the arm's tool pose at zero."""
    method: str
    """``"closed-form:<family>|q7"`` (or ``|q1``)."""


@dataclass(frozen=True)
class SelfMotion:
    """Solutions of one target over values of the parameter joint, one row per value."""

    values: FloatArray
    """``(V,)`` values of the parameter joint [rad or m]."""
    q: FloatArray
    """``(V, 8, 7)`` solutions (0.0 where none is verified)."""
    valid: np.ndarray
    """``(V, 8)`` bool: verified and within the joint limits."""
    exists: np.ndarray
    """``(V, 8)`` bool: verified, limits ignored."""
    branches: tuple[str, ...]
    """The eight branch labels of the six solved joints."""
    singular: np.ndarray
    """``(V,)`` bool: the six-joint problem is singular or on its boundary there."""
    position_error: FloatArray
    """``(V, 8)`` [m] (0.0 where none)."""
    rotation_error: FloatArray
    """``(V, 8)`` [rad] (0.0 where none)."""
    joint: int
    """Index of the parameter joint."""
    method: str


_CACHE: weakref.WeakKeyDictionary[SerialChain, Redundancy | None] = weakref.WeakKeyDictionary()


def redundancy(chain: SerialChain) -> Redundancy | None:
    """The parameterisation of a 7-joint ``chain``, or None (no fixed first or last joint
    leaves a known family)."""
    if chain in _CACHE:
        return _CACHE[chain]
    found = None
    if chain.dof == 7:
        axes = axes_of(chain)
        zero_inv = inverse(axes.tool)
        for joint in (6, 0):
            keep = [i for i in range(7) if i != joint]
            sub = Axes(
                h=np.ascontiguousarray(axes.h[keep]),
                points=np.ascontiguousarray(axes.points[keep]),
                prismatic=axes.prismatic[keep].copy(),
                tool=np.eye(4),
                scale=axes.scale,
            )

            def target_of(q6: FloatArray, j: int = joint) -> FloatArray:
                full = np.insert(q6, j, 0.0)
                return np.asarray(chain.fk(full) @ zero_inv)

            binding = bind(sub, np.asarray(chain.limits)[keep], target_of)
            if binding is not None:
                suffix = "-reversed" if binding.reversed else ""
                found = Redundancy(
                    joint=joint,
                    name=chain.joint_names[joint],
                    binding=binding,
                    line=(axes.h[joint], axes.points[joint], bool(axes.prismatic[joint])),
                    zero_inv=zero_inv,
                    method=f"closed-form:{binding.family}{suffix}|q{joint + 1}",
                )
                break
    _CACHE[chain] = found
    return found


@njit(cache=True, error_model="numpy")
def _sub_targets(
    target: FloatArray,
    h: FloatArray,
    c: FloatArray,
    prismatic: bool,
    values: FloatArray,
    zero_inv: FloatArray,
    last: bool,
    out: FloatArray,
) -> None:
    """``out[v]``: the six-joint target at parameter ``values[v]`` -- ``T M^-1 E(v)^-1``
    (``last``) or ``E(v)^-1 T M^-1`` -- with ``E(v)`` the joint's motion about (along) the
    line ``(h, c)``."""
    tm = target @ zero_inv
    for k in range(values.shape[0]):
        # E(v)^-1 = E(-v): rotation by -v about the line, or a slide by -v.
        x = -values[k]
        e = np.eye(4)
        if prismatic:
            for i in range(3):
                e[i, 3] = x * h[i]
        else:
            cs, sn = math.cos(x), math.sin(x)
            r = rot_cs((h[0], h[1], h[2]), cs, sn)
            for i in range(3):
                for j in range(3):
                    e[i, j] = r[i][j]
                e[i, 3] = c[i] - (r[i][0] * c[0] + r[i][1] * c[1] + r[i][2] * c[2])
        out[k] = tm @ e if last else e @ tm


@njit(cache=True, error_model="numpy")
def _solve_values(
    family: int,
    g: FloatArray,
    rev: bool,
    sub: FloatArray,
    refs: FloatArray,
    has_ref: bool,
    joint: int,
    values: FloatArray,
    params: FloatArray,
    ends: FloatArray,
    target: FloatArray,
    q: FloatArray,
    report: FloatArray,
    singular: np.ndarray,
) -> None:
    """For each value ``v``: the six-joint closed form of ``sub[v]`` (inverted first for a
    reversed binding), the seven joints assembled into ``q[v] (8, 7)``, and each candidate
    checked by the arm's DH FK against ``target``: ``report[v, k]`` = position error,
    rotation error, verified (1/0), six joints within their limits (1/0)."""
    n_v = values.shape[0]
    out = np.zeros((n_v, 8, six_dof.WIDTH))
    jac = np.empty((6, 7))
    axes = np.empty((7, 6))
    rt = mat(target)
    for v in range(n_v):
        if rev:
            r = sub[v, :3, :3].copy()
            p = sub[v, :3, 3].copy()
            for i in range(3):
                for j in range(3):
                    sub[v, i, j] = r[j, i]
                sub[v, i, 3] = -(r[0, i] * p[0] + r[1, i] * p[1] + r[2, i] * p[2])
            refs[v] = refs[v, ::-1].copy()
        singular[v] = six_dof.solve_target(family, g, sub, refs, has_ref, v, out)
        for k in range(8):
            m = 0
            for j in range(7):
                if j == joint:
                    q[v, k, j] = values[v]
                else:
                    q[v, k, j] = out[v, k, 5 - m] if rev else out[v, k, m]
                    m += 1
            s00, s01, s02, s10, s11, s12, s20, s21, s22, px, py, pz = lm.walk(
                params, ends, q[v, k], jac, axes
            )
            dx, dy, dz = px - target[0, 3], py - target[1, 3], pz - target[2, 3]
            d = mm(transpose(((s00, s01, s02), (s10, s11, s12), (s20, s21, s22))), rt)
            sx, sy, sz = d[2][1] - d[1][2], d[0][2] - d[2][0], d[1][0] - d[0][1]
            pos = math.sqrt(dx * dx + dy * dy + dz * dz)
            ang = math.atan2(
                math.sqrt(sx * sx + sy * sy + sz * sz), d[0][0] + d[1][1] + d[2][2] - 1.0
            )
            report[v, k, 0], report[v, k, 1] = pos, ang
            report[v, k, 2] = 1.0 if pos <= POSITION_TOL and ang <= ROTATION_TOL else 0.0
            report[v, k, 3] = out[v, k, 9]


@njit(cache=True, error_model="numpy")
def _all_finite(a: FloatArray) -> bool:
    return bool(np.all(np.isfinite(a)))  # the numpy call from Python costs ~9 us here


@njit(cache=True, error_model="numpy")
def _self_motion(
    family: int,
    g: FloatArray,
    rev: bool,
    target: FloatArray,
    line: tuple[FloatArray, FloatArray, bool],
    zero_inv: FloatArray,
    values: FloatArray,
    ref: FloatArray,
    has_ref: bool,
    joint: int,
    params: FloatArray,
    ends: FloatArray,
    bounds: tuple[float, float],
    out: tuple[FloatArray, np.ndarray, np.ndarray, FloatArray, FloatArray, np.ndarray],
) -> None:
    """:func:`solve_at`'s arrays in one compiled call (numpy's small operations cost
    ~5-20 us each on 2 cores, ~7x the closed form itself): the six-joint targets, the
    references of the six joints, every branch verified, then ``out = (q, valid, exists,
    position_error, rotation_error, singular)`` as :class:`SelfMotion` holds them."""
    q, valid, exists, pos, rot, singular = out
    n_v = values.shape[0]
    sub = np.empty((n_v, 4, 4))
    h, c, prismatic = line
    _sub_targets(target, h, c, prismatic, values, zero_inv, joint == 6, sub)
    refs = np.zeros((n_v, 6))
    if has_ref:
        for v in range(n_v):
            m = 0
            for j in range(7):
                if j != joint:
                    refs[v, m] = ref[j]
                    m += 1
    report = np.empty((n_v, 8, 4))
    _solve_values(
        family, g, rev, sub, refs, has_ref, joint, values, params, ends, target, q, report, singular
    )
    lo, hi = bounds
    for v in range(n_v):
        inside = lo <= values[v] <= hi
        for k in range(8):
            e = report[v, k, 2] > 0.0
            exists[v, k] = e
            valid[v, k] = e and inside and report[v, k, 3] > 0.0
            pos[v, k] = report[v, k, 0] if e else 0.0
            rot[v, k] = report[v, k, 1] if e else 0.0
            if not e:
                for j in range(7):
                    q[v, k, j] = 0.0


_NO_REF = np.zeros(7)


def solve_at(
    chain: SerialChain,
    target: ArrayLike,
    values: ArrayLike,
    q_ref: ArrayLike | None = None,
) -> SelfMotion:
    """Every branch of one target ``world_T_tool`` (4x4) at each value of the parameter
    joint (``(V,)`` or a scalar).

    Raises:
        ParameterError: the arm has no such parameterisation, or a value is not finite.
        TargetError: the target is not a rigid transform.
    """
    red = redundancy(chain)
    if red is None:
        raise ParameterError(
            "robot", f"{chain.name} has no closed form with its first or last joint fixed"
        )
    t = np.ascontiguousarray(target, dtype=float)
    if t.shape != (4, 4):
        raise ShapeError("target", "(4, 4)", t.shape)
    if not six_dof.is_rigid(t, RIGID_TOLERANCE):
        problem = rigid_problem(t[None])
        raise TargetError(f"target: {problem[1] if problem else 'expected a rigid transform'}")
    v = np.ascontiguousarray(values, dtype=float)
    if v.ndim == 0:
        v = v.reshape(1)
    if v.ndim != 1 or not _all_finite(v):
        raise ParameterError("values", "expected finite values of the parameter joint")
    ref = _NO_REF
    if q_ref is not None:
        ref = np.ascontiguousarray(q_ref, dtype=float)
        if ref.shape != (7,) or not _all_finite(ref):
            raise ParameterError("q_ref", "expected 7 finite joint values")
    params, ends, limits = kernel_chain(chain)
    n_v = len(v)
    q = np.empty((n_v, 8, 7))
    flags = np.empty((2, n_v, 8), dtype=bool)
    errors = np.empty((2, n_v, 8))
    singular = np.empty(n_v, dtype=bool)
    b = red.binding
    _self_motion(
        b.index,
        b.geometry,
        b.reversed,
        t,
        red.line,
        red.zero_inv,
        v,
        ref,
        q_ref is not None,
        red.joint,
        params,
        ends,
        (float(limits[red.joint, 0]), float(limits[red.joint, 1])),
        (q, flags[0], flags[1], errors[0], errors[1], singular),
    )
    return built(
        SelfMotion,
        values=v,
        q=q,
        valid=flags[0],
        exists=flags[1],
        branches=red.binding.labels,
        singular=singular,
        position_error=errors[0],
        rotation_error=errors[1],
        joint=red.joint,
        method=red.method,
    )


def self_motion(chain: SerialChain, target: ArrayLike, samples: int = 181) -> SelfMotion:
    """The self-motion of one target: :func:`solve_at` over ``samples`` values evenly
    spread over the parameter joint's range (ends included)."""
    red = redundancy(chain)
    if red is None:
        raise ParameterError(
            "robot", f"{chain.name} has no closed form with its first or last joint fixed"
        )
    if samples < 2:
        raise ParameterError("samples", f"expected at least 2, got {samples}")
    lo, hi = chain.limits[red.joint]
    return solve_at(chain, target, np.linspace(lo, hi, samples))
