"""Closed-form IK of 6-joint arms by subproblem decomposition, verified, compiled (numba).

Each family (:func:`kinsim.ik.closed_form.poe.classify`) writes a target's eight candidate branches
into row ``k = 4 a + 2 b + c`` of its output, ``a, b, c`` the root taken by its three
two-root subproblems, in that order:

* ``spherical_wrist_parallel`` (axes 4, 5, 6 meet; 2 parallel to 3: the PUMA 560, most
  six-axis industrial arms): ``q1`` by SP4 (axis 2's component of the wrist centre is
  fixed), ``q3`` by SP3 (the elbow's distance), ``q2`` by SP1;
* ``spherical_wrist_intersecting`` (axes 4, 5, 6 meet; 1 meets 2): ``q3`` by SP3 (the
  shoulder-to-wrist distance), ``(q1, q2)`` by SP2;
* ``spherical_wrist_prismatic`` (RRP + spherical wrist, 1 meets 2: the Stanford arm): the
  boom ``q3`` from a quadratic in the shoulder-to-wrist distance, ``(q1, q2)`` by SP2;
* ``three_parallel`` (axes 2, 3, 4 parallel; 5 meets 6: the UR family): ``q1`` by SP4,
  ``q5`` by SP4 (axis 2's component of axis 6 is fixed), ``q2 + q3 + q4`` and ``q6`` by
  SP1, the planar elbow ``q3`` by SP3 and ``q2`` by SP1.

A spherical wrist's ``(q4, q5)`` come from SP2 and ``q6`` from SP1. Where an angle is free
(the wrist with axes 4 and 6 aligned, a wrist centre on an axis) the representative set
takes it from ``q_ref`` (or shares the free rotation evenly between ``q4`` and ``q6``), and
the pose is flagged singular, as it is at a tangent of any subproblem (the workspace
boundary). A subproblem without an exact root gives its least-squares root: the
verification rejects it, or, near a tangent where round-off hid the root, Newton steps
polish it (:mod:`kinsim.ik.solve`).

Every candidate then goes through the steps of :mod:`kinsim.ik.solve` without leaving
compiled code (:func:`solve_sorted`, :func:`solve_targets`): revolute angles move by multiples of
2 pi into the joint range (the rules of :func:`kinsim.ik.wrap.wrap_into_limits`), the
tool pose is recomputed from the axis lines (product of exponentials, independent of the
subproblems) and compared with the target. The geometry travels as one array
(:func:`pack`), so that a call costs one dispatch.

Output rows ``(8, WIDTH)``: ``q`` (6), position error [m], rotation error [rad], status
(:data:`VERIFIED`, :data:`CLOSE`, :data:`FAILED`), within the limits (1/0).

Past the ~500-line guide on purpose: the candidates and their verification are one
compiled solver (the verification inlines the candidates and shares their row layout,
their packed geometry and the subproblems' arithmetic); split by a line count, as it was,
each half imported the other's internals.
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple

import numpy as np

from kinsim.ik.closed_form.subproblems import (
    EYE,
    Angle,
    Mat,
    Vec,
    add,
    cross,
    dot,
    mat,
    mm,
    mtv,
    mv,
    neg,
    of,
    rot,
    rot_a,
    row,
    scale,
    sp1,
    sp2,
    sp3,
    sp4,
    sub,
    transpose,
)
from kinsim.ik.rules import POLISH, POSITION_TOL, ROTATION_TOL, TWO_PI, is_duplicate
from kinsim.ik.wrap import LIMIT_SNAP
from kinsim.model.bounds import MAX_JOINT_VALUE, MAX_POSITION
from kinsim.model.jit import njit, prange
from kinsim.model.transforms import RIGID_TOLERANCE, FloatArray

FAMILIES = (
    "spherical_wrist_parallel",
    "spherical_wrist_intersecting",
    "spherical_wrist_prismatic",
    "three_parallel",
)
WIDTH = 10
"""Columns of an output row: ``q`` (6), position error, rotation error, status, within."""
VERIFIED, CLOSE, FAILED = 1.0, 2.0, 3.0
"""Status of a row: verified (position and rotation within :data:`kinsim.ik.rules.POSITION_TOL`
and :data:`~kinsim.ik.rules.ROTATION_TOL`); close (within :data:`~kinsim.ik.rules.POLISH`:
worth Newton steps); failed."""
# Rows of the packed geometry (pack): axes, offsets, tool rotation at zero, limits, the
# output column of each branch.
ROW_H, ROW_P, ROW_RT, ROW_LO, ROW_HI, ROW_COL = 0, 6, 13, 16, 18, 20
ROWS = 23
# Rows of the chain's own DH walk, when packed (:class:`Walk`): three a joint (cos alpha,
# sin alpha, a; d, theta, prismatic; cos and sin of a prismatic joint's theta), the base
# and the tool (rotation rows, then the position), whether the tool is the identity.
ROW_DH, ROW_BASE, ROW_TOOL, ROW_TOOL_IDENTITY = 23, 41, 45, 49
ROWS_DH = 50


class Walk(NamedTuple):
    """A chain's modified-DH walk as :class:`kinsim.model.fastfk.Tables` holds it: the
    verification's forward kinematics, when the solver reads the chain from its base."""

    links: FloatArray
    """``(6, 6)`` rows ``[cos alpha, sin alpha, a, d, theta, prismatic]``."""
    fixed: FloatArray
    """``(6, 2)`` cos and sin of each prismatic joint's constant theta."""
    base: FloatArray
    """``(4, 4)`` world_T_frame0."""
    tool: FloatArray
    """``(4, 4)`` frame6_T_tool."""
    tool_identity: bool


def pack(
    h: FloatArray,
    p: FloatArray,
    r_tool0: FloatArray,
    limits: FloatArray,
    columns: tuple[int, ...] = tuple(range(8)),
    walk: Walk | None = None,
) -> FloatArray:
    """The geometry of one arm as a ``(23, 3)`` array: axes ``h (6, 3)``, offsets
    ``p (7, 3)``, the tool's rotation at ``q = 0``, lower then upper limits ``(6, 2)``,
    and the output column of branch ``k = 4 a + 2 b + c``; with the chain's DH ``walk``
    ``(50, 3)`` (candidates are then verified by the chain's own forward kinematics, a
    third cheaper a joint than the product of exponentials)."""
    g = np.zeros((ROWS if walk is None else ROWS_DH, 3))
    g[ROW_COL:ROWS].reshape(-1)[:8] = columns
    g[ROW_H : ROW_H + 6] = h
    g[ROW_P : ROW_P + 7] = p
    g[ROW_RT : ROW_RT + 3] = r_tool0
    g[ROW_LO : ROW_LO + 2] = limits[:, 0].reshape(2, 3)
    g[ROW_HI : ROW_HI + 2] = limits[:, 1].reshape(2, 3)
    if walk is not None:
        dh = g[ROW_DH:ROW_BASE].reshape(6, 9)
        dh[:, :6] = walk.links
        dh[:, 6:8] = walk.fixed
        g[ROW_BASE : ROW_BASE + 3] = walk.base[:3, :3]
        g[ROW_BASE + 3] = walk.base[:3, 3]
        g[ROW_TOOL : ROW_TOOL + 3] = walk.tool[:3, :3]
        g[ROW_TOOL + 3] = walk.tool[:3, 3]
        g[ROW_TOOL_IDENTITY, 0] = 1.0 if walk.tool_identity else 0.0
    return g


@njit(cache=True, error_model="numpy")
def joint_limit(g: FloatArray, base: int, j: int) -> float:
    return float(g[base + j // 3, j % 3])


@njit(cache=True, error_model="numpy")
def is_prismatic(family: int, j: int) -> bool:
    return family == 2 and j == 2


# -- the families ------------------------------------------------------------------------


# Inlined in numba's IR (inline="always"), as are wrap_joint and is_rigid: the same
# operations (no fast-math), optimised with their caller's; together ~0.4 us of a PUMA's
# ~4.5 us single-pose kernel. Inlining the verification or the candidates measured slower.
@njit(cache=True, error_model="numpy", inline="always")
def _wrist_one(
    r36: Mat, h4: Vec, h5: Vec, h6: Vec, t1: Angle, t2: Angle, share: bool
) -> tuple[Angle, Angle, Angle]:
    q4, q5 = neg(t1), t2
    r45 = mm(rot_a(h4, q4), rot_a(h5, q5))
    q6, _ = sp1(h5, mtv(r45, mv(r36, h5)), h6, 0.0)
    if share:
        # q4 and q6 turn about one line: share the turn evenly (|q4| = |q6|).
        s = 1.0 if dot(h4, mv(rot_a(h5, q5), h6)) > 0 else -1.0
        total = q4[0] + s * q6[0]
        q4, q6 = of(0.5 * total), of(0.5 * total * s)
    return q4, q5, q6


@njit(cache=True, error_model="numpy", inline="always")
def _wrist(
    r36: Mat, h4: Vec, h5: Vec, h6: Vec, q4_ref: float, has_ref: bool
) -> tuple[tuple[Angle, Angle, Angle], tuple[Angle, Angle, Angle], bool]:
    """Both wrist solutions ``(q4, q5, q6)`` of ``rot(h4, q4) rot(h5, q5) rot(h6, q6) =
    r36``, and whether ``q4`` was free (axes 4 and 6 aligned: it then follows ``q4_ref``,
    or without a reference ``q4`` and ``q6`` share the turn)."""
    t1a, t2a, t1b, t2b, _, free = sp2(mv(r36, h6), h6, h4, h5, -q4_ref if has_ref else 0.0)
    share = free and not has_ref
    wa = _wrist_one(r36, h4, h5, h6, t1a, t2a, share)
    wb = _wrist_one(r36, h4, h5, h6, t1b, t2b, share)
    return wa, wb, free


@njit(cache=True, error_model="numpy")
def _put(out: FloatArray, g: FloatArray, m: int, k: int, q: tuple[float, ...]) -> None:
    col = int(g[ROW_COL + k // 3, k % 3])
    for j in range(6):
        out[m, col, j] = q[j]
    # A branch without an exact root is still verified: at a tangent round-off may hide
    # the root, and the least-squares candidate then polishes onto it.
    out[m, col, 8] = FAILED


@njit(cache=True, error_model="numpy")
def candidates(
    family: int,
    g: FloatArray,
    targets: FloatArray,
    refs: FloatArray,
    has_ref: bool,
    m: int,
    out: FloatArray,
) -> bool:
    """The eight candidates of target ``targets[m]`` into ``out[m, :, :6]`` (status
    :data:`FAILED`: to be verified; least squares where a subproblem has no exact root).
    True at a singular or boundary pose (a representative set: a subproblem at a
    tangent, or an angle free)."""
    h0, h1, h2 = row(g, ROW_H), row(g, ROW_H + 1), row(g, ROW_H + 2)
    h3, h4, h5 = row(g, ROW_H + 3), row(g, ROW_H + 4), row(g, ROW_H + 5)
    p0, p1, p2 = row(g, ROW_P), row(g, ROW_P + 1), row(g, ROW_P + 2)
    p3, p4, p6 = row(g, ROW_P + 3), row(g, ROW_P + 4), row(g, ROW_P + 6)
    rt = (row(g, ROW_RT), row(g, ROW_RT + 1), row(g, ROW_RT + 2))
    t = (
        (targets[m, 0, 0], targets[m, 0, 1], targets[m, 0, 2]),
        (targets[m, 1, 0], targets[m, 1, 1], targets[m, 1, 2]),
        (targets[m, 2, 0], targets[m, 2, 1], targets[m, 2, 2]),
    )
    r06 = mm(t, transpose(rt))
    w = sub((targets[m, 0, 3], targets[m, 1, 3], targets[m, 2, 3]), mv(r06, p6))
    wv = sub(w, p0)
    ref = (refs[m, 0], refs[m, 1], refs[m, 2], refs[m, 3], refs[m, 4], refs[m, 5])
    if not has_ref:
        ref = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    minus_p2 = scale(-1.0, p2)
    singular = False
    if family == 0:
        d = dot(h1, add(add(p1, p2), p3))
        a1, a2, na = sp4(wv, h1, h0, d)
        singular = na == 1
        for a in range(2):
            q1 = a1 if a == 0 else a2
            r1 = rot_a(h0, q1)
            v = sub(mtv(r1, wv), p1)
            b1, b2, nb = sp3(p3, minus_p2, h2, math.sqrt(dot(v, v)))
            singular = singular or nb == 1
            for b in range(2):
                q3 = b1 if b == 0 else b2
                r3 = rot_a(h2, q3)
                q2, ok = sp1(add(p2, mv(r3, p3)), v, h1, ref[1])
                singular = singular or not ok
                r03 = mm(mm(r1, rot_a(h1, q2)), r3)
                wa, wb, free = _wrist(mm(transpose(r03), r06), h3, h4, h5, ref[3], has_ref)
                singular = singular or free
                k = 4 * a + 2 * b
                _put(out, g, m, k, (q1[0], q2[0], q3[0], wa[0][0], wa[1][0], wa[2][0]))
                _put(out, g, m, k + 1, (q1[0], q2[0], q3[0], wb[0][0], wb[1][0], wb[2][0]))
    elif family == 1 or family == 2:
        r2 = dot(wv, wv)
        if family == 1:
            e1, e2, na = sp3(p3, minus_p2, h2, math.sqrt(r2))
            s1, s2 = e1[0], e2[0]
        else:
            c0 = add(p2, p3)
            ch = dot(c0, h2)
            disc = ch * ch - dot(c0, c0) + r2
            tol = 1e-24 * max(r2, 1e-300)
            na = 2 if disc > tol else (1 if disc > -tol else 0)
            root = math.sqrt(max(disc, 0.0))
            s1, s2 = -ch + root, -ch - root
            e1 = e2 = of(0.0)
        singular = na == 1
        for a in range(2):
            if family == 1:
                e3 = e1 if a == 0 else e2
                r3 = rot_a(h2, e3)
                u = add(p2, mv(r3, p3))
            else:
                r3 = EYE
                u = add(c0, scale(s1 if a == 0 else s2, h2))
            t1a, t2a, t1b, t2b, nb, free = sp2(wv, u, h0, h1, -ref[0])
            singular = singular or nb == 1 or free
            for b in range(2):
                q1, q2 = (neg(t1a), t2a) if b == 0 else (neg(t1b), t2b)
                r03 = mm(mm(rot_a(h0, q1), rot_a(h1, q2)), r3)
                wa, wb, wfree = _wrist(mm(transpose(r03), r06), h3, h4, h5, ref[3], has_ref)
                singular = singular or wfree
                x3 = s1 if a == 0 else s2
                k = 4 * a + 2 * b
                _put(out, g, m, k, (q1[0], q2[0], x3, wa[0][0], wa[1][0], wa[2][0]))
                _put(out, g, m, k + 1, (q1[0], q2[0], x3, wb[0][0], wb[1][0], wb[2][0]))
    else:
        d = dot(h1, add(add(add(p1, p2), p3), p4))
        a1, a2, na = sp4(wv, h1, h0, d)
        singular = na == 1
        s3 = 1.0 if dot(h2, h1) > 0 else -1.0
        s4 = 1.0 if dot(h3, h1) > 0 else -1.0
        for a in range(2):
            q1 = a1 if a == 0 else a2
            r1t = transpose(rot_a(h0, q1))
            mr = mm(r1t, r06)
            mh5 = mv(mr, h5)
            b1, b2, nb = sp4(h1, h5, h4, dot(h1, mh5))
            singular = singular or nb == 1
            for b in range(2):
                q5 = b1 if b == 0 else b2
                r5 = rot_a(h4, q5)
                fallback = ref[1] + s3 * ref[2] + s4 * ref[3]
                theta, ok = sp1(mv(r5, h5), mh5, h1, fallback)
                singular = singular or not ok
                rt1 = rot_a(h1, theta)
                z = mtv(r5, mtv(rt1, mv(mr, h4)))
                q6, ok6 = sp1(h4, z, h5, ref[5])
                singular = singular or not ok6
                v = sub(sub(mv(r1t, wv), p1), mv(rt1, p4))
                c1, c2, nc = sp3(p3, minus_p2, h2, math.sqrt(dot(v, v)))
                singular = singular or nc == 1
                for c in range(2):
                    q3 = c1 if c == 0 else c2
                    q2, ok2 = sp1(add(p2, mv(rot_a(h2, q3), p3)), v, h1, ref[1])
                    singular = singular or not ok2
                    q4 = s4 * (theta[0] - q2[0] - s3 * q3[0])
                    q = (q1[0], q2[0], q3[0], q4, q5[0], q6[0])
                    _put(out, g, m, 4 * a + 2 * b + c, q)
    return singular


@njit(cache=True, error_model="numpy")
def _nearest_in_range(b: float, lo: float, hi: float) -> float:
    """The ``b + 2 pi k`` in ``[lo, hi]`` nearest to ``b``, else the representative next
    to the range with the smaller violation (:func:`kinsim.ik.wrap._nearest_in_range`)."""
    if lo <= b <= hi:
        return b
    below = b < lo
    gap = (lo - b) if below else (b - hi)
    # Within a turn (the common case) the quotient lies in (0, 1]: its ceiling is 1,
    # without the division.
    k = 1 if 1e-300 < gap <= TWO_PI else math.ceil(gap / TWO_PI)
    near = b + TWO_PI * k if below else b - TWO_PI * k
    if lo <= near <= hi:
        return near
    back = near - TWO_PI if below else near + TWO_PI
    viol_near = near - hi if below else lo - near
    viol_back = lo - back if below else back - hi
    return near if viol_near <= viol_back else back


@njit(cache=True, error_model="numpy")
def _violation(x: float, lo: float, hi: float) -> float:
    return max(lo - x, 0.0) + max(x - hi, 0.0)


@njit(cache=True, error_model="numpy")
def _fit(b: float, centre: float, lo: float, hi: float) -> float:
    """In-range neighbour ``b +- 2 pi`` nearest to ``centre``, else the least violation
    (:func:`kinsim.ik.wrap._fit`)."""
    if lo <= b <= hi:
        return b
    up, dn = b + TWO_PI, b - TWO_PI
    in_up, in_dn = lo <= up <= hi, lo <= dn <= hi
    if in_up or in_dn:
        nearer_up = abs(up - centre) <= abs(dn - centre)
        return up if in_up and (nearer_up or not in_dn) else dn
    v_b, v_up, v_dn = _violation(b, lo, hi), _violation(up, lo, hi), _violation(dn, lo, hi)
    least = up if v_up < v_b else b
    return dn if v_dn < min(v_b, v_up) else least


def _least(above: float, strict: bool) -> float:
    """The least double ``g > 0`` whose quotient ``g / TWO_PI`` (rounded, as compiled code
    rounds it) exceeds ``above`` (or reaches it, not ``strict``): the quotient is monotonic
    in ``g``, and odd."""
    g = above * TWO_PI
    while (g / TWO_PI > above) if strict else (g / TWO_PI >= above):
        g = math.nextafter(g, 0.0)
    while not ((g / TWO_PI > above) if strict else (g / TWO_PI >= above)):
        g = math.nextafter(g, math.inf)
    return g


ONE_TURN = _least(0.5, True)
"""From here ``round(gap / TWO_PI)`` is 1 (0.5 rounds to even: 0)."""
TWO_TURNS = _least(1.5, False)
"""From here ``round(gap / TWO_PI)`` is 2 (1.5 rounds to even: 2)."""


@njit(cache=True, error_model="numpy", inline="always")
def wrap_joint(x: float, lo: float, hi: float, revolute: bool, ref: float, has_ref: bool) -> float:
    """One joint value through :func:`kinsim.ik.wrap.wrap_into_limits`'s rules (a
    reference outside the range is clipped into it first: the same choice)."""
    if has_ref:
        ref = min(max(ref, lo), hi)
    if revolute and has_ref:
        gap = ref - x
        size = abs(gap)
        if size < TWO_TURNS:
            # round(gap / TWO_PI) is 0 below ONE_TURN, else +-1: the same sum (+0.0,
            # +-TWO_PI) without the division and its branch. NaN takes the long way.
            x = x + (0.0 if size < ONE_TURN else math.copysign(TWO_PI, gap))
        else:
            x = x + float(round(gap / TWO_PI)) * TWO_PI
    if lo <= x <= hi:
        return x
    if revolute:
        lo_s, hi_s = lo - LIMIT_SNAP, hi + LIMIT_SNAP
        x = _fit(x, ref, lo_s, hi_s) if has_ref else _nearest_in_range(x, lo_s, hi_s)
    if lo - LIMIT_SNAP <= x <= hi + LIMIT_SNAP:
        x = min(max(x, lo), hi)
    return x


@njit(cache=True, error_model="numpy")
def _joint(family: int, g: FloatArray, j: int, x: float, r: Mat, pos: Vec) -> tuple[Mat, Vec]:
    """Joint ``j`` at value ``x`` and the offset after it, applied to ``(r, pos)``."""
    h = row(g, ROW_H + j)
    if is_prismatic(family, j):
        pos = add(pos, mv(r, scale(x, h)))
    else:
        r = mm(r, rot(h, x))
    return r, add(pos, mv(r, row(g, ROW_P + j + 1)))


@njit(cache=True, error_model="numpy")
def fk(family: int, g: FloatArray, q: FloatArray) -> tuple[Mat, Vec]:
    """``world_T_tool`` of ``q (6,)`` as ``(R, p)`` from the axis lines (product of
    exponentials: ``p = p0 + R1 (p1 + R2 (p2 + ... + R6 p6))``)."""
    r, pos = EYE, row(g, ROW_P)
    for j in range(6):
        r, pos = _joint(family, g, j, q[j], r, pos)
    return mm(r, (row(g, ROW_RT), row(g, ROW_RT + 1), row(g, ROW_RT + 2))), pos


@njit(cache=True, error_model="numpy")
def _rotation_angle(a: Mat, b: Mat) -> float:
    """Angle of ``a^T b`` (:func:`kinsim.model.transforms.rotation_angle`)."""
    at = transpose(a)
    bt = transpose(b)
    d00, d11, d22 = dot(at[0], bt[0]), dot(at[1], bt[1]), dot(at[2], bt[2])
    sx = dot(at[2], bt[1]) - dot(at[1], bt[2])
    sy = dot(at[0], bt[2]) - dot(at[2], bt[0])
    sz = dot(at[1], bt[0]) - dot(at[0], bt[1])
    s, c = math.sqrt(sx * sx + sy * sy + sz * sz), d00 + d11 + d22 - 1.0
    if c > 0.0 and s < 1e-8 * c:
        # atan(x) = x (1 - x^2 / 3 + ...): x itself within an ulp below 1e-8, where a
        # verified candidate lies; the C library's atan2 costs more than the rest here.
        return s / c
    return math.atan2(s, c)


Frame = tuple[Vec, Vec, Vec, Vec]
"""A frame as its three axes (the rotation's columns) and its origin."""


@njit(cache=True, error_model="numpy")
def _dh_joint(g: FloatArray, j: int, q: float, x: Vec, y: Vec, z: Vec, p: Vec) -> Frame:
    """The frame after joint ``j`` at ``q`` of the chain's modified-DH walk: the
    operations of :func:`kinsim.model.fk_kernels._walk`, in its order (the C library's
    trig)."""
    b = ROW_DH + 3 * j
    ca, sa, a = g[b, 0], g[b, 1], g[b, 2]
    d, theta, prismatic = g[b + 1, 0], g[b + 1, 1], g[b + 1, 2]
    if a != 0.0:
        p = (p[0] + x[0] * a, p[1] + x[1] * a, p[2] + x[2] * a)
    u = (y[0] * ca + z[0] * sa, y[1] * ca + z[1] * sa, y[2] * ca + z[2] * sa)
    w = (y[0] * -sa + z[0] * ca, y[1] * -sa + z[1] * ca, y[2] * -sa + z[2] * ca)
    if prismatic != 0.0:
        ct, st = g[b + 2, 0], g[b + 2, 1]
        dd = q + d
    else:
        ct, st = math.cos(q + theta), math.sin(q + theta)
        dd = d
    x, y = (
        (x[0] * ct + u[0] * st, x[1] * ct + u[1] * st, x[2] * ct + u[2] * st),
        (u[0] * ct - x[0] * st, u[1] * ct - x[1] * st, u[2] * ct - x[2] * st),
    )
    if prismatic != 0.0 or dd != 0.0:
        p = (p[0] + w[0] * dd, p[1] + w[1] * dd, p[2] + w[2] * dd)
    return x, y, w, p


@njit(cache=True, error_model="numpy")
def _dh_tool(g: FloatArray, x: Vec, y: Vec, z: Vec, p: Vec) -> Frame:
    """The tool frame after the last joint's frame (:func:`kinsim.model.fk_kernels._tool`'s
    operations)."""
    if g[ROW_TOOL_IDENTITY, 0] != 0.0:
        return x, y, z, p
    t = ROW_TOOL
    r0, r1, r2, d = row(g, t), row(g, t + 1), row(g, t + 2), row(g, t + 3)
    # Column k of R t: (x_i t0k + y_i t1k) + z_i t2k, row i; the position's the same with
    # the tool's translation d.
    return (
        (
            (x[0] * r0[0] + y[0] * r1[0]) + z[0] * r2[0],
            (x[1] * r0[0] + y[1] * r1[0]) + z[1] * r2[0],
            (x[2] * r0[0] + y[2] * r1[0]) + z[2] * r2[0],
        ),
        (
            (x[0] * r0[1] + y[0] * r1[1]) + z[0] * r2[1],
            (x[1] * r0[1] + y[1] * r1[1]) + z[1] * r2[1],
            (x[2] * r0[1] + y[2] * r1[1]) + z[2] * r2[1],
        ),
        (
            (x[0] * r0[2] + y[0] * r1[2]) + z[0] * r2[2],
            (x[1] * r0[2] + y[1] * r1[2]) + z[1] * r2[2],
            (x[2] * r0[2] + y[2] * r1[2]) + z[2] * r2[2],
        ),
        (
            p[0] + ((x[0] * d[0] + y[0] * d[1]) + z[0] * d[2]),
            p[1] + ((x[1] * d[0] + y[1] * d[1]) + z[1] * d[2]),
            p[2] + ((x[2] * d[0] + y[2] * d[1]) + z[2] * d[2]),
        ),
    )


@njit(cache=True, error_model="numpy")
def _poe_frame(r: Mat, pos: Vec) -> Frame:
    return (
        (r[0][0], r[1][0], r[2][0]),
        (r[0][1], r[1][1], r[2][1]),
        (r[0][2], r[1][2], r[2][2]),
        pos,
    )


@njit(cache=True, error_model="numpy")
def _store(cache: FloatArray, j: int, f: Frame) -> None:
    for i in range(4):
        cache[j, 3 * i], cache[j, 3 * i + 1], cache[j, 3 * i + 2] = f[i]


@njit(cache=True, error_model="numpy")
def _load(cache: FloatArray, j: int) -> Frame:
    c = cache[j]
    return (c[0], c[1], c[2]), (c[3], c[4], c[5]), (c[6], c[7], c[8]), (c[9], c[10], c[11])


CACHE_ROWS = 8
"""Rows of :func:`verify`'s scratch ``(8, 12)``: the frame after each joint, the joint
values it was computed for, the previous candidate's values before and after the wrap."""


@njit(cache=True, error_model="numpy")
def verify(
    family: int,
    g: FloatArray,
    targets: FloatArray,
    refs: FloatArray,
    has_ref: bool,
    m: int,
    out: FloatArray,
    cache: FloatArray,
) -> None:
    """The candidates in ``out[m] (8, WIDTH)`` wrapped into the limits and verified.

    The FK of each candidate is the chain's DH walk where ``g`` holds it (:func:`pack`'s
    ``walk``), else the product of the joint motions about the axis lines; where a
    candidate's leading joint values equal the previous one's (branches share ``q1``,
    often ``q2, q3``) the frames after those joints are reused, not recomputed
    (``cache (CACHE_ROWS, 12)``: work space; nothing of it is read before this call writes
    it, so one serves every target).
    """
    rt = (
        (targets[m, 0, 0], targets[m, 0, 1], targets[m, 0, 2]),
        (targets[m, 1, 0], targets[m, 1, 1], targets[m, 1, 2]),
        (targets[m, 2, 0], targets[m, 2, 1], targets[m, 2, 2]),
    )
    pt = (targets[m, 0, 3], targets[m, 1, 3], targets[m, 2, 3])
    dh = g.shape[0] >= ROWS_DH
    prev = cache[6]
    # Row 7: each joint's value as the previous candidate had it, then wrapped: branches
    # share q1 (often q2, q3), and the same bits wrap to the same value.
    seen = cache[7]
    have = 0
    for k in range(8):
        within = True
        for j in range(6):
            lo, hi = joint_limit(g, ROW_LO, j), joint_limit(g, ROW_HI, j)
            raw = out[m, k, j]
            last = seen[j]
            if (
                k > 0
                and raw == last
                and (raw != 0.0 or math.copysign(1.0, raw) == math.copysign(1.0, last))
            ):
                x = seen[6 + j]
            else:
                ref = refs[m, j] if has_ref else 0.0
                x = wrap_joint(raw, lo, hi, not is_prismatic(family, j), ref, has_ref)
                seen[j], seen[6 + j] = raw, x
            out[m, k, j] = x
            within = within and lo <= x <= hi
        start = 0
        while start < have and out[m, k, start] == prev[start]:
            start += 1
        if start > 0:
            f = _load(cache, start - 1)
        elif dh:
            f = (row(g, ROW_BASE), row(g, ROW_BASE + 1), row(g, ROW_BASE + 2), row(g, ROW_BASE + 3))
            f = (
                (f[0][0], f[1][0], f[2][0]),
                (f[0][1], f[1][1], f[2][1]),
                (f[0][2], f[1][2], f[2][2]),
                f[3],
            )
        else:
            f = _poe_frame(EYE, row(g, ROW_P))
        for j in range(start, 6):
            if dh:
                f = _dh_joint(g, j, out[m, k, j], f[0], f[1], f[2], f[3])
            else:
                r = (
                    (f[0][0], f[1][0], f[2][0]),
                    (f[0][1], f[1][1], f[2][1]),
                    (f[0][2], f[1][2], f[2][2]),
                )
                r, pos = _joint(family, g, j, out[m, k, j], r, f[3])
                f = _poe_frame(r, pos)
            _store(cache, j, f)
            prev[j] = out[m, k, j]
        have = 6
        if dh:
            x_, y_, z_, pos = _dh_tool(g, f[0], f[1], f[2], f[3])
            r = ((x_[0], y_[0], z_[0]), (x_[1], y_[1], z_[1]), (x_[2], y_[2], z_[2]))
            angle = _rotation_angle(r, rt)
        else:
            r = (
                (f[0][0], f[1][0], f[2][0]),
                (f[0][1], f[1][1], f[2][1]),
                (f[0][2], f[1][2], f[2][2]),
            )
            tool = (row(g, ROW_RT), row(g, ROW_RT + 1), row(g, ROW_RT + 2))
            pos = f[3]
            angle = _rotation_angle(mm(r, tool), rt)
        d = sub(pos, pt)
        err = math.sqrt(dot(d, d))
        out[m, k, 6], out[m, k, 7], out[m, k, 9] = err, angle, 1.0 if within else 0.0
        if err <= POSITION_TOL and angle <= ROTATION_TOL:
            out[m, k, 8] = VERIFIED
        elif err <= POLISH and angle <= POLISH:
            out[m, k, 8] = CLOSE
        else:
            out[m, k, 8] = FAILED


@njit(cache=True, error_model="numpy")
def solve_target(
    family: int,
    g: FloatArray,
    targets: FloatArray,
    refs: FloatArray,
    has_ref: bool,
    m: int,
    out: FloatArray,
) -> bool:
    """Candidates of ``targets[m]``, wrapped and verified (:func:`verify`), into ``out[m]
    (8, WIDTH)``; True at a singular or boundary pose."""
    singular = candidates(family, g, targets, refs, has_ref, m, out)
    verify(family, g, targets, refs, has_ref, m, out, np.empty((CACHE_ROWS, 12)))
    return singular


@njit(cache=True, error_model="numpy", inline="always")
def is_rigid(t: FloatArray, tol: float) -> bool:
    """``t`` is a rigid transform (:func:`kinsim.model.transforms.rigid_problem`)."""
    for i in range(4):
        for j in range(4):
            if not math.isfinite(t[i, j]):
                return False
    if t[3, 0] != 0.0 or t[3, 1] != 0.0 or t[3, 2] != 0.0 or t[3, 3] != 1.0:
        return False
    r = mat(t)
    rt = transpose(r)
    for i in range(3):
        for j in range(3):
            if abs(dot(rt[i], rt[j]) - (1.0 if i == j else 0.0)) > tol:
                return False
    return dot(r[0], cross(r[1], r[2])) > 0.0


SCRATCH_ROWS = CACHE_ROWS + 3
"""Rows of :func:`solve_sorted`'s scratch ``(SCRATCH_ROWS, 12)``: :func:`verify`'s, then
the sort's key, order and side of the limits."""


@njit(cache=True, error_model="numpy")
def solve_sorted(
    family: int,
    g: FloatArray,
    target: FloatArray,
    ref: FloatArray,
    has_ref: bool,
    block: FloatArray,
    slot: int,
    scratch: FloatArray,
) -> int:
    """One target ``target (4, 4)`` (``ref (6,)``), all the way to
    :class:`kinsim.ik.solve.IKSolution`'s rows, in one call from Python.

    ``block[slot] (2, 8, WIDTH)`` of a block of results: rows ``[0]`` receive the
    distinct verified solutions, within the limits first, then by distance to ``ref``
    (branch order without one); column 8 holds each row's branch index instead of its
    status. Rows ``[1]`` receive the candidates. ``scratch (SCRATCH_ROWS, 12)`` is work
    space (nothing is allocated: the caller keeps one per arm). Returns the rows, within
    the limits ``<< 5``, singular ``<< 10`` and each row's branch index (3 bits a row)
    ``<< 11`` in one int (a tuple costs a Python object a call;
    :func:`kinsim.ik.solution.packed`), or minus the code: 1 the target or ``ref`` is not
    valid input, 2 a candidate needs Newton polish, or a singular target has no verified
    branch (the caller takes the general path). The block may be flagged read-only (its
    views are then read-only at no cost): compiled code writes it all the same.

    ``target`` and ``ref`` may come with any shape and strides (their type, dtype and
    number of dimensions are the caller's to check): they are tested here before any
    element is read, ~0.1 us cheaper than in Python.
    """
    if target.shape[0] != 4 or target.shape[1] != 4 or ref.shape[0] != 6:
        return -1
    if target.strides[0] != 32 or target.strides[1] != 8 or ref.strides[0] != 8:
        return -1
    if not is_rigid(target, RIGID_TOLERANCE):
        return -1
    for i in range(3):
        if not abs(target[i, 3]) <= MAX_POSITION:  # the general path names the bound
            return -1
    for j in range(6):
        if not abs(ref[j]) <= MAX_JOINT_VALUE:  # NaN too: the general path names it
            return -1
    out, buffer = block[slot, 0], block[slot, 1:2]
    # np.int64(0), not 0: a literal index would compile candidates and verify once more
    # for it (numba specialises on literals), seconds of CPU on an empty cache.
    first: Any = np.int64(0)
    # [None], not reshape: the same C-contiguous views without a helper call (~50 ns each).
    targets, refs = target[None], ref[None]
    singular = candidates(family, g, targets, refs, has_ref, first, buffer)
    verify(family, g, targets, refs, has_ref, first, buffer, scratch)  # its first CACHE_ROWS
    # Verified rows, within the limits first, then nearest to ref (an insertion sort on
    # the key, stable: ties keep the branch order). The key, order and side of the limits
    # are scratch rows c, c + 1 and c + 2, indexed in place (a view a row costs reference
    # counting).
    c = CACHE_ROWS
    n = 0
    for k in range(8):
        status = buffer[0, k, 8]
        if status == CLOSE:
            return -2
        if status != VERIFIED:
            continue
        dist = 0.0
        if has_ref:
            for j in range(6):
                dist += (buffer[0, k, j] - ref[j]) ** 2
        kk, ko = math.sqrt(dist), 1.0 if buffer[0, k, 9] == 0.0 else 0.0
        i = n
        while i > 0 and (
            scratch[c + 2, i - 1] > ko or (scratch[c + 2, i - 1] == ko and scratch[c, i - 1] > kk)
        ):
            scratch[c, i] = scratch[c, i - 1]
            scratch[c + 1, i] = scratch[c + 1, i - 1]
            scratch[c + 2, i] = scratch[c + 2, i - 1]
            i -= 1
        scratch[c, i], scratch[c + 1, i], scratch[c + 2, i] = kk, k, ko
        n += 1
    if n == 0 and singular:
        return -2
    rows = 0
    inside = 0
    prismatic = -1  # the family's prismatic joint, if it has one
    for j in range(6):
        if is_prismatic(family, j):
            prismatic = j
    raw = buffer[0]
    order = 0  # each row's branch, 3 bits a row: the labels read without numpy
    for i in range(n):
        k = int(scratch[c + 1, i])
        if is_duplicate(raw[k], out, rows, 6, prismatic):
            continue
        for j in range(WIDTH):
            out[rows, j] = raw[k, j]
        out[rows, 8] = k
        order |= k << 3 * rows
        inside += 1 if raw[k, 9] > 0 else 0
        rows += 1
    return rows | inside << 5 | (1024 if singular else 0) | order << 11


@njit(cache=True, error_model="numpy")
def solve_targets(
    family: int,
    g: FloatArray,
    targets: FloatArray,
    refs: FloatArray,
    has_ref: bool,
    out: FloatArray,
    singular: np.ndarray,
    rigid: np.ndarray,
) -> None:
    """:func:`solve_target` for ``targets (M, 4, 4)``, ``refs (M, 6)`` into ``out (M, 8,
    WIDTH)`` and ``singular (M,)``, one core; ``rigid (M,)`` False where a target is not a
    rigid transform (its rows are then left unsolved)."""
    cache = np.empty((CACHE_ROWS, 12))  # one scratch for all: verify reads none of its old content
    for m in range(targets.shape[0]):
        rigid[m] = is_rigid(targets[m], RIGID_TOLERANCE)
        if rigid[m]:
            singular[m] = candidates(family, g, targets, refs, has_ref, m, out)
            verify(family, g, targets, refs, has_ref, m, out, cache)


PARALLEL_CHUNK = 64
"""Targets a task of :func:`solve_targets_parallel` (each allocates its scratch once)."""


@njit(cache=True, error_model="numpy", parallel=True)
def solve_targets_parallel(
    family: int,
    g: FloatArray,
    targets: FloatArray,
    refs: FloatArray,
    has_ref: bool,
    out: FloatArray,
    singular: np.ndarray,
    rigid: np.ndarray,
) -> None:
    """:func:`solve_targets` on every core."""
    n = targets.shape[0]
    for c in prange((n + PARALLEL_CHUNK - 1) // PARALLEL_CHUNK):
        # prange's index is a uint64: from an int64, solve_targets' compiled candidates and
        # verify serve here too (not a second compile of them). One scratch a chunk.
        first = np.int64(c) * PARALLEL_CHUNK
        cache = np.empty((CACHE_ROWS, 12))
        for m in range(first, min(n, first + PARALLEL_CHUNK)):
            rigid[m] = is_rigid(targets[m], RIGID_TOLERANCE)
            if rigid[m]:
                singular[m] = candidates(family, g, targets, refs, has_ref, m, out)
                verify(family, g, targets, refs, has_ref, m, out, cache)
