"""Closed-form IK of 6-joint arms, verified: every candidate of
:func:`kinsim.ik.closed_form.six_dof.candidates` moved by 2 pi into the joint range, its tool pose
recomputed from the axis lines (product of exponentials, independent of the
subproblems), compared with the target, polished where it is close, and sorted; the
batched and parallel entry points. The rules are those of :mod:`kinsim.ik.solve` and
:mod:`kinsim.ik.wrap`; the layout of a row is :mod:`kinsim.ik.closed_form.six_dof`'s.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from kinsim.ik.closed_form.six_dof import (
    CLOSE,
    FAILED,
    ROW_BASE,
    ROW_DH,
    ROW_H,
    ROW_HI,
    ROW_LO,
    ROW_P,
    ROW_RT,
    ROW_TOOL,
    ROW_TOOL_IDENTITY,
    ROWS_DH,
    VERIFIED,
    WIDTH,
    candidates,
    is_prismatic,
    joint_limit,
)
from kinsim.ik.closed_form.subproblems import (
    EYE,
    Mat,
    Vec,
    add,
    cross,
    dot,
    mat,
    mm,
    mv,
    rot,
    row,
    scale,
    sub,
    transpose,
)
from kinsim.ik.rules import POLISH, POSITION_TOL, ROTATION_TOL, TWO_PI, is_duplicate
from kinsim.ik.wrap import LIMIT_SNAP
from kinsim.model.bounds import MAX_POSITION
from kinsim.model.jit import njit, prange
from kinsim.model.transforms import RIGID_TOLERANCE, FloatArray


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


@njit(cache=True, error_model="numpy")
def wrap_joint(x: float, lo: float, hi: float, revolute: bool, ref: float, has_ref: bool) -> float:
    """One joint value through :func:`kinsim.ik.wrap.wrap_into_limits`'s rules (a
    reference outside the range is clipped into it first: the same choice)."""
    if has_ref:
        ref = min(max(ref, lo), hi)
    if revolute and has_ref:
        x = x + float(round((ref - x) / TWO_PI)) * TWO_PI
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


CACHE_ROWS = 7
"""Rows of :func:`verify`'s scratch ``(7, 12)``: the frame after each joint, then the
joint values it was computed for."""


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
    (``cache (CACHE_ROWS, 12)``).
    """
    rt = (
        (targets[m, 0, 0], targets[m, 0, 1], targets[m, 0, 2]),
        (targets[m, 1, 0], targets[m, 1, 1], targets[m, 1, 2]),
        (targets[m, 2, 0], targets[m, 2, 1], targets[m, 2, 2]),
    )
    pt = (targets[m, 0, 3], targets[m, 1, 3], targets[m, 2, 3])
    dh = g.shape[0] >= ROWS_DH
    prev = cache[6]
    have = 0
    for k in range(8):
        within = True
        for j in range(6):
            lo, hi = joint_limit(g, ROW_LO, j), joint_limit(g, ROW_HI, j)
            ref = refs[m, j] if has_ref else 0.0
            x = wrap_joint(out[m, k, j], lo, hi, not is_prismatic(family, j), ref, has_ref)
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


@njit(cache=True, error_model="numpy")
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
    the limits ``<< 5`` and singular ``<< 10`` in one int (a tuple costs a Python object a
    call), or minus the code: 1 the target or ``ref`` is not valid input, 2 a candidate
    needs Newton polish, or a singular target has no verified branch (the caller takes
    the general path). :data:`kinsim.ik.solution.COUNT` and the rest decode it.
    """
    if not is_rigid(target, RIGID_TOLERANCE):
        return -1
    for i in range(3):
        if not abs(target[i, 3]) <= MAX_POSITION:  # the general path names the bound
            return -1
    for j in range(6):
        if not math.isfinite(ref[j]):
            return -1
    out, buffer = block[slot, 0], block[slot, 1:2]
    # np.int64(0), not 0: a literal index would compile candidates and verify once more
    # for it (numba specialises on literals), seconds of CPU on an empty cache.
    first: Any = np.int64(0)
    targets, refs = target.reshape(1, 4, 4), ref.reshape(1, 6)
    singular = candidates(family, g, targets, refs, has_ref, first, buffer)
    verify(family, g, targets, refs, has_ref, first, buffer, scratch[:CACHE_ROWS])
    raw = buffer[0]
    # Verified rows, within the limits first, then nearest to ref (an insertion sort on
    # the key, stable: ties keep the branch order).
    key, order, outside = scratch[CACHE_ROWS], scratch[CACHE_ROWS + 1], scratch[CACHE_ROWS + 2]
    n = 0
    for k in range(8):
        if raw[k, 8] == CLOSE:
            return -2
        if raw[k, 8] != VERIFIED:
            continue
        dist = 0.0
        if has_ref:
            for j in range(6):
                dist += (raw[k, j] - ref[j]) ** 2
        kk, ko = math.sqrt(dist), 1.0 if raw[k, 9] == 0.0 else 0.0
        i = n
        while i > 0 and (outside[i - 1] > ko or (outside[i - 1] == ko and key[i - 1] > kk)):
            key[i], order[i], outside[i] = key[i - 1], order[i - 1], outside[i - 1]
            i -= 1
        key[i], order[i], outside[i] = kk, k, ko
        n += 1
    if n == 0 and singular:
        return -2
    rows = 0
    inside = 0
    prismatic = -1  # the family's prismatic joint, if it has one
    for j in range(6):
        if is_prismatic(family, j):
            prismatic = j
    for i in range(n):
        k = int(order[i])
        if is_duplicate(raw[k], out, rows, 6, prismatic):
            continue
        for j in range(WIDTH):
            out[rows, j] = raw[k, j]
        out[rows, 8] = k
        inside += 1 if raw[k, 9] > 0 else 0
        rows += 1
    return rows | inside << 5 | (1024 if singular else 0)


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
    for m in range(targets.shape[0]):
        rigid[m] = is_rigid(targets[m], RIGID_TOLERANCE)
        if rigid[m]:
            singular[m] = solve_target(family, g, targets, refs, has_ref, m, out)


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
    for m in prange(targets.shape[0]):
        rigid[m] = is_rigid(targets[m], RIGID_TOLERANCE)
        if rigid[m]:
            # prange's index is a uint64: as an int64, solve_targets' compiled solve_target
            # serves here too (not a second compile of it, candidates and verify).
            index: Any = np.int64(m)
            singular[m] = solve_target(family, g, targets, refs, has_ref, index, out)
