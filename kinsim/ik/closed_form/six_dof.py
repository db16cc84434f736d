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
compiled code (:mod:`kinsim.ik.closed_form.six_dof_verify`): revolute angles move by multiples of
2 pi into the joint range (the rules of :func:`kinsim.ik.wrap.wrap_into_limits`), the
tool pose is recomputed from the axis lines (product of exponentials, independent of the
subproblems) and compared with the target. The geometry travels as one array
(:func:`pack`), so that a call costs one dispatch.

Output rows ``(8, WIDTH)``: ``q`` (6), position error [m], rotation error [rad], status
(:data:`VERIFIED`, :data:`CLOSE`, :data:`FAILED`), within the limits (1/0).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from kinsim.ik.closed_form.subproblems import (
    EYE,
    Angle,
    Mat,
    Vec,
    add,
    dot,
    mm,
    mtv,
    mv,
    neg,
    of,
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
from kinsim.model.jit import njit
from kinsim.model.transforms import FloatArray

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


@njit(cache=True, error_model="numpy")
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


@njit(cache=True, error_model="numpy")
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
