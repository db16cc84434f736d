"""Levenberg-Marquardt IK for any DH chain, compiled (numba): the kernels under
:mod:`kinsim.ik.numeric.solver`.

The chain travels as arrays: ``params (n, 5)`` rows ``alpha, a, d, theta, prismatic`` of
the table in the modified convention, ``ends (2, 4, 4)`` the base and tool transforms and
``limits (n, 2)``. One walk of the chain gives the tool pose and the geometric Jacobian
(rows ``[v; w]``, world frame); the residual stacks the position error and the rotation
vector of ``R_target R^T``. The step is Sugihara's LM, ``(J^T J + mu (E + lambda) I) dq =
J^T e`` with ``E = |e|^2 / 2``, accepted when ``E`` decreases (``mu`` halves, not below
:data:`MU_MIN`) and rejected otherwise (``mu`` grows tenfold); a sample stops below
:data:`STOP` in position and rotation, or when ``mu`` exceeds :data:`MU_MAX` (a local
minimum). The normal equations are solved by Cholesky in place: nothing is allocated per
iteration, so one iteration of a 7-joint arm costs about a microsecond.

The kernels are :func:`kinsim.model.jit.njit`'s: where a process runs kernels interpreted
they are their Python functions, and the solver runs many samples at once in numpy
instead (:mod:`kinsim.ik.numeric.lm_numpy`), to the same bits. Squares are written
``x * x``: interpreted, ``x ** 2`` of a numpy float is numpy's power, which can round
differently from the product (83 of 100,000 random sums of six squares; compiled, both are
the product).
"""

from __future__ import annotations

import math

import numpy as np

from kinsim.ik.closed_form.subproblems import dot, mat, mm, transpose
from kinsim.ik.wrap import LIMIT_SNAP
from kinsim.model.jit import njit, prange
from kinsim.model.transforms import FloatArray

STOP = 1e-11
"""A sample stops below this position [m] and rotation [rad] residual (the verification
asks for 1e-9)."""
LAMBDA = 1e-10
"""Small enough that boundary targets, where ``J`` loses rank, still converge to 1e-11."""
MU_MIN = 0.1
MU_MAX = 1e8
_TWO_PI = 2.0 * math.pi


@njit(cache=True, error_model="numpy")
def walk(
    params: FloatArray, ends: FloatArray, q: FloatArray, jac: FloatArray, axes: FloatArray
) -> tuple[float, float, float, float, float, float, float, float, float, float, float, float]:
    """Tool pose ``(r00, r01, ..., r22, px, py, pz)`` at ``q``; ``jac (6, n)`` filled.

    ``axes (n, 6)`` receives each joint's axis direction and origin (scratch)."""
    b = ends[0]
    r00, r01, r02 = b[0, 0], b[0, 1], b[0, 2]
    r10, r11, r12 = b[1, 0], b[1, 1], b[1, 2]
    r20, r21, r22 = b[2, 0], b[2, 1], b[2, 2]
    px, py, pz = b[0, 3], b[1, 3], b[2, 3]
    n = params.shape[0]
    for i in range(n):
        alpha, a, d, theta = params[i, 0], params[i, 1], params[i, 2], params[i, 3]
        if params[i, 4] > 0.5:
            d += q[i]
        else:
            theta += q[i]
        # T <- T Rx(alpha) Dx(a) Rz(theta) Dz(d)
        px += a * r00
        py += a * r10
        pz += a * r20
        ca, sa = math.cos(alpha), math.sin(alpha)
        r01, r02 = ca * r01 + sa * r02, -sa * r01 + ca * r02
        r11, r12 = ca * r11 + sa * r12, -sa * r11 + ca * r12
        r21, r22 = ca * r21 + sa * r22, -sa * r21 + ca * r22
        ct, st = math.cos(theta), math.sin(theta)
        r00, r01 = ct * r00 + st * r01, -st * r00 + ct * r01
        r10, r11 = ct * r10 + st * r11, -st * r10 + ct * r11
        r20, r21 = ct * r20 + st * r21, -st * r20 + ct * r21
        px += d * r02
        py += d * r12
        pz += d * r22
        axes[i, 0], axes[i, 1], axes[i, 2] = r02, r12, r22
        axes[i, 3], axes[i, 4], axes[i, 5] = px, py, pz
    t = ends[1]
    tx, ty, tz = t[0, 3], t[1, 3], t[2, 3]
    qx = px + r00 * tx + r01 * ty + r02 * tz
    qy = py + r10 * tx + r11 * ty + r12 * tz
    qz = pz + r20 * tx + r21 * ty + r22 * tz
    s00 = r00 * t[0, 0] + r01 * t[1, 0] + r02 * t[2, 0]
    s01 = r00 * t[0, 1] + r01 * t[1, 1] + r02 * t[2, 1]
    s02 = r00 * t[0, 2] + r01 * t[1, 2] + r02 * t[2, 2]
    s10 = r10 * t[0, 0] + r11 * t[1, 0] + r12 * t[2, 0]
    s11 = r10 * t[0, 1] + r11 * t[1, 1] + r12 * t[2, 1]
    s12 = r10 * t[0, 2] + r11 * t[1, 2] + r12 * t[2, 2]
    s20 = r20 * t[0, 0] + r21 * t[1, 0] + r22 * t[2, 0]
    s21 = r20 * t[0, 1] + r21 * t[1, 1] + r22 * t[2, 1]
    s22 = r20 * t[0, 2] + r21 * t[1, 2] + r22 * t[2, 2]
    for i in range(n):
        zx, zy, zz = axes[i, 0], axes[i, 1], axes[i, 2]
        if params[i, 4] > 0.5:
            jac[0, i], jac[1, i], jac[2, i] = zx, zy, zz
            jac[3, i] = jac[4, i] = jac[5, i] = 0.0
            continue
        dx, dy, dz = qx - axes[i, 3], qy - axes[i, 4], qz - axes[i, 5]
        jac[0, i] = zy * dz - zz * dy
        jac[1, i] = zz * dx - zx * dz
        jac[2, i] = zx * dy - zy * dx
        jac[3, i], jac[4, i], jac[5, i] = zx, zy, zz
    return s00, s01, s02, s10, s11, s12, s20, s21, s22, qx, qy, qz


@njit(cache=True, error_model="numpy")
def residual(
    target: FloatArray,
    pose: tuple[float, float, float, float, float, float, float, float, float, float, float, float],
    e: FloatArray,
) -> float:
    """``e (6,)`` = ``[p_target - p; log(R_target R^T)]``; returns ``|e|^2 / 2``
    (the rotation log as :func:`kinsim.model.transforms.rotation_log`)."""
    s00, s01, s02, s10, s11, s12, s20, s21, s22, px, py, pz = pose
    e[0], e[1], e[2] = target[0, 3] - px, target[1, 3] - py, target[2, 3] - pz
    d = mm(mat(target), ((s00, s10, s20), (s01, s11, s21), (s02, s12, s22)))  # R_t R^T
    sx, sy, sz = d[2][1] - d[1][2], d[0][2] - d[2][0], d[1][0] - d[0][1]
    sin2 = math.sqrt(sx * sx + sy * sy + sz * sz)
    cos2 = d[0][0] + d[1][1] + d[2][2] - 1.0
    angle = math.atan2(sin2, cos2)
    if angle > math.pi - 1e-6:
        # Near pi the skew part vanishes: the axis is the largest column of
        # (D + D^T) / 2 - cos(angle) I = (1 - cos(angle)) n n^T.
        c = cos2 / 2.0
        k = 0
        for i in range(1, 3):
            if d[i][i] > d[k][k]:
                k = i
        ax = (
            0.5 * (d[k][0] + d[0][k]) - (c if k == 0 else 0.0),
            0.5 * (d[k][1] + d[1][k]) - (c if k == 1 else 0.0),
            0.5 * (d[k][2] + d[2][k]) - (c if k == 2 else 0.0),
        )
        norm = math.sqrt(dot(ax, ax))
        sign = -1.0 if ax[0] * sx + ax[1] * sy + ax[2] * sz < 0 else 1.0
        f = angle * sign / norm
        e[3], e[4], e[5] = ax[0] * f, ax[1] * f, ax[2] * f
    else:
        scale = angle / sin2 if sin2 > 1e-12 else 0.5 + angle * angle / 12.0
        e[3], e[4], e[5] = sx * scale, sy * scale, sz * scale
    return 0.5 * (e[0] * e[0] + e[1] * e[1] + e[2] * e[2] + e[3] * e[3] + e[4] * e[4] + e[5] * e[5])


@njit(cache=True, error_model="numpy")
def damped_step(
    jac: FloatArray, e: FloatArray, damping: float, h: FloatArray, dq: FloatArray
) -> None:
    """``dq = (J^T J + damping I)^-1 J^T e`` by Cholesky in ``h (n, n)``."""
    n = jac.shape[1]
    for i in range(n):
        g = 0.0
        for k in range(6):
            g += jac[k, i] * e[k]
        dq[i] = g
        for j in range(i + 1):
            s = 0.0
            for k in range(6):
                s += jac[k, i] * jac[k, j]
            h[i, j] = s + (damping if i == j else 0.0)
    for j in range(n):
        s = h[j, j]
        for k in range(j):
            s -= h[j, k] * h[j, k]
        djj = math.sqrt(max(s, 1e-300))
        h[j, j] = djj
        for i in range(j + 1, n):
            s = h[i, j]
            for k in range(j):
                s -= h[i, k] * h[j, k]
            h[i, j] = s / djj
    for i in range(n):
        s = dq[i]
        for k in range(i):
            s -= h[i, k] * dq[k]
        dq[i] = s / h[i, i]
    for i in range(n - 1, -1, -1):
        s = dq[i]
        for k in range(i + 1, n):
            s -= h[k, i] * dq[k]
        dq[i] = s / h[i, i]


@njit(cache=True, error_model="numpy")
def _converged(e: FloatArray) -> bool:
    return (
        math.sqrt(e[0] * e[0] + e[1] * e[1] + e[2] * e[2]) <= STOP
        and math.sqrt(e[3] * e[3] + e[4] * e[4] + e[5] * e[5]) <= STOP
    )


@njit(cache=True, error_model="numpy")
def run(
    params: FloatArray,
    ends: FloatArray,
    limits: FloatArray,
    target: FloatArray,
    q: FloatArray,
    max_iter: int,
    clamp: bool,
) -> bool:
    """LM from ``q (n,)`` (updated in place) towards ``target``; True when converged."""
    n = params.shape[0]
    jac = np.empty((6, n))
    jac_n = np.empty((6, n))
    axes = np.empty((n, 6))
    h = np.empty((n, n))
    dq = np.empty(n)
    qn = np.empty(n)
    e = np.empty(6)
    en = np.empty(6)
    if clamp:
        for i in range(n):
            q[i] = min(max(q[i], limits[i, 0]), limits[i, 1])
    energy = residual(target, walk(params, ends, q, jac, axes), e)
    mu = MU_MIN
    for _ in range(max_iter):
        if _converged(e) or mu >= MU_MAX:
            break
        damped_step(jac, e, mu * (energy + LAMBDA), h, dq)
        for i in range(n):
            qn[i] = q[i] + dq[i]
            if clamp:
                qn[i] = min(max(qn[i], limits[i, 0]), limits[i, 1])
        energy_n = residual(target, walk(params, ends, qn, jac_n, axes), en)
        if energy_n < energy:
            q[:] = qn
            e[:] = en
            jac[:, :] = jac_n
            energy = energy_n
            mu = max(mu * 0.5, MU_MIN)
        else:
            mu *= 10.0
    return _converged(e)


@njit(cache=True, error_model="numpy")
def within_after_wrap(params: FloatArray, limits: FloatArray, q: FloatArray) -> bool:
    """``q`` lies within the limits once each revolute angle takes its in-range 2 pi
    representative (:func:`kinsim.ik.wrap.wrap_into_limits` without a reference)."""
    for i in range(params.shape[0]):
        lo, hi, x = limits[i, 0], limits[i, 1], q[i]
        if params[i, 4] < 0.5 and not lo <= x <= hi:
            below = x < lo
            k = math.ceil(((lo - x) if below else (x - hi)) / _TWO_PI)
            x = x + _TWO_PI * k if below else x - _TWO_PI * k
        if not lo - LIMIT_SNAP <= x <= hi + LIMIT_SNAP:
            return False
    return True


@njit(cache=True, error_model="numpy")
def run_many(
    params: FloatArray,
    ends: FloatArray,
    limits: FloatArray,
    targets: FloatArray,
    q: FloatArray,
    max_iter: int,
    clamp: bool,
    ok: np.ndarray,
) -> None:
    """:func:`run` for every row of ``q (N, n)`` towards ``targets (N, 4, 4)``, one core."""
    for s in range(q.shape[0]):
        ok[s] = run(params, ends, limits, targets[s], q[s], max_iter, clamp)


@njit(cache=True, error_model="numpy", parallel=True)
def run_many_parallel(
    params: FloatArray,
    ends: FloatArray,
    limits: FloatArray,
    targets: FloatArray,
    q: FloatArray,
    max_iter: int,
    clamp: bool,
    ok: np.ndarray,
) -> None:
    """:func:`run_many` on every core (worth it from tens of samples: a parallel launch
    costs far more than one LM run)."""
    for s in prange(q.shape[0]):
        ok[s] = run(params, ends, limits, targets[s], q[s], max_iter, clamp)


@njit(cache=True, error_model="numpy")
def first_of_seeds(
    params: FloatArray,
    ends: FloatArray,
    limits: FloatArray,
    targets: FloatArray,
    refs: FloatArray,
    has_ref: bool,
    pool: FloatArray,
    iters: np.ndarray,
    q: FloatArray,
    ok: np.ndarray,
    m: int,
) -> None:
    trial = np.empty(params.shape[0])
    for k in range(0 if has_ref else 1, pool.shape[0] + 1):
        trial[:] = refs[m] if k == 0 else pool[k - 1]
        if run(params, ends, limits, targets[m], trial, iters[k], False) and (
            within_after_wrap(params, limits, trial)
        ):
            q[m] = trial
            ok[m] = True
            return


@njit(cache=True, error_model="numpy")
def first_solution(
    params: FloatArray,
    ends: FloatArray,
    limits: FloatArray,
    targets: FloatArray,
    refs: FloatArray,
    has_ref: bool,
    pool: FloatArray,
    iters: np.ndarray,
    q: FloatArray,
    ok: np.ndarray,
) -> None:
    """Per target ``targets[m]`` the seeds in turn -- ``refs[m]`` (with ``has_ref``), then
    the rows of ``pool`` -- seed ``k`` for ``iters[k]`` iterations, until one converges
    within the limits: into ``q (M, n)`` and ``ok (M,)``. One core."""
    for m in range(targets.shape[0]):
        first_of_seeds(params, ends, limits, targets, refs, has_ref, pool, iters, q, ok, m)


@njit(cache=True, error_model="numpy", parallel=True)
def first_solution_parallel(
    params: FloatArray,
    ends: FloatArray,
    limits: FloatArray,
    targets: FloatArray,
    refs: FloatArray,
    has_ref: bool,
    pool: FloatArray,
    iters: np.ndarray,
    q: FloatArray,
    ok: np.ndarray,
) -> None:
    """:func:`first_solution` on every core."""
    for m in prange(targets.shape[0]):
        first_of_seeds(params, ends, limits, targets, refs, has_ref, pool, iters, q, ok, m)


@njit(cache=True, error_model="numpy")
def errors_of(
    params: FloatArray,
    ends: FloatArray,
    targets: FloatArray,
    q: FloatArray,
    position: FloatArray,
    rotation: FloatArray,
    m: int,
    jac: FloatArray,
    axes: FloatArray,
) -> None:
    t = targets[m]
    rt = mat(t)
    for k in range(q.shape[1]):
        s00, s01, s02, s10, s11, s12, s20, s21, s22, px, py, pz = walk(
            params, ends, q[m, k], jac, axes
        )
        dx, dy, dz = px - t[0, 3], py - t[1, 3], pz - t[2, 3]
        position[m, k] = math.sqrt(dx * dx + dy * dy + dz * dz)
        d = mm(transpose(((s00, s01, s02), (s10, s11, s12), (s20, s21, s22))), rt)
        sx, sy, sz = d[2][1] - d[1][2], d[0][2] - d[2][0], d[1][0] - d[0][1]
        rotation[m, k] = math.atan2(
            math.sqrt(sx * sx + sy * sy + sz * sz), d[0][0] + d[1][1] + d[2][2] - 1.0
        )


@njit(cache=True, error_model="numpy")
def pose_errors(
    params: FloatArray,
    ends: FloatArray,
    targets: FloatArray,
    q: FloatArray,
    position: FloatArray,
    rotation: FloatArray,
) -> None:
    """Position [m] and rotation [rad] errors ``(M, K)`` of the chain's FK at ``q (M, K,
    n)`` to ``targets (M, 4, 4)``, one core (the rotation angle as
    :func:`kinsim.model.transforms.rotation_angle`)."""
    n = params.shape[0]
    jac = np.empty((6, n))
    axes = np.empty((n, 6))
    for m in range(q.shape[0]):
        errors_of(params, ends, targets, q, position, rotation, m, jac, axes)


@njit(cache=True, error_model="numpy", parallel=True)
def pose_errors_parallel(
    params: FloatArray,
    ends: FloatArray,
    targets: FloatArray,
    q: FloatArray,
    position: FloatArray,
    rotation: FloatArray,
) -> None:
    """:func:`pose_errors` on every core."""
    n = params.shape[0]
    for m in prange(q.shape[0]):
        errors_of(
            params, ends, targets, q, position, rotation, m, np.empty((6, n)), np.empty((n, 6))
        )


@njit(cache=True, error_model="numpy")
def jacobians(params: FloatArray, ends: FloatArray, q: FloatArray, out: FloatArray) -> None:
    """Geometric Jacobians ``out (N, 6, n)`` at the tool point (rows ``[v; w]``, world
    frame) for ``q (N, n)``, one core."""
    n = params.shape[0]
    axes = np.empty((n, 6))
    for s in range(q.shape[0]):
        walk(params, ends, q[s], out[s], axes)
