"""Levenberg-Marquardt of many samples at once in numpy, for a process whose kernels run
interpreted: :func:`run_many` gives :func:`kinsim.ik.numeric.lm.run_many`'s numbers, bit
for bit.

A process that computes one pose and ends (``kinsim ik``: :func:`kinsim.model.jit.interpret`)
runs lm's kernels interpreted, one sample at a time: ~0.4 ms an iteration of a 7-joint arm,
and a redundant arm's target runs its 73 seeds for up to 4,380 iterations (1-2 s). Here each
scalar operation of a kernel is one numpy operation over every sample still iterating, in
the kernel's order and with its operands: IEEE arithmetic rounds each the same whoever
performs it (numba contracts nothing into fused multiply-adds), the square roots are
correctly rounded everywhere, and the cosines, sines and arc tangents are the C library's
(``math``, as numba's are), so every sample follows the kernel's iterates exactly; the
tests compare the two. A rotation residual near pi, rare, takes the kernel's own code
(:func:`kinsim.ik.numeric.lm.residual`, run by the interpreter).
"""

from __future__ import annotations

import math

import numpy as np

from kinsim.ik.numeric.lm import LAMBDA, MU_MAX, MU_MIN, STOP, residual
from kinsim.model.transforms import FloatArray

_NEAR_PI = math.pi - 1e-6
"""Above this rotation residual [rad] the kernel takes its axis from a column (see
:func:`kinsim.ik.numeric.lm.residual`)."""


def _of(func: object, values: np.ndarray, *more: np.ndarray) -> np.ndarray:
    """``func`` of each element (math's, the C library's), as an array."""
    args = [values.tolist(), *(m.tolist() for m in more)]
    return np.array(list(map(func, *args)), dtype=float)  # type: ignore[call-overload]


def walk(
    params: FloatArray, ends: FloatArray, q: FloatArray
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """:func:`kinsim.ik.numeric.lm.walk` of the columns of ``q (n, S)``: the tool's
    rotation columns ``(3, 3, S)`` (``[j]`` is column ``j``), position ``(3, S)`` and
    geometric Jacobian ``(6, n, S)``."""
    n, count = q.shape
    b = ends[0]
    # Columns of the running rotation and its origin: (r0j, r1j, r2j) and (px, py, pz).
    c0 = np.repeat(b[:3, 0:1], count, axis=1)
    c1 = np.repeat(b[:3, 1:2], count, axis=1)
    c2 = np.repeat(b[:3, 2:3], count, axis=1)
    p = np.repeat(b[:3, 3:4], count, axis=1)
    zs, origins = [], []
    for i in range(n):
        alpha, a = params[i, 0], params[i, 1]
        d: float | FloatArray = params[i, 2]
        ct: float | FloatArray
        st: float | FloatArray
        if params[i, 4] > 0.5:
            d = d + q[i]
            ct, st = math.cos(params[i, 3]), math.sin(params[i, 3])
        else:
            theta = params[i, 3] + q[i]
            ct, st = _of(math.cos, theta), _of(math.sin, theta)
        p = p + a * c0
        ca, sa = math.cos(alpha), math.sin(alpha)
        c1, c2 = ca * c1 + sa * c2, -sa * c1 + ca * c2
        c0, c1 = ct * c0 + st * c1, -st * c0 + ct * c1
        p = p + d * c2
        zs.append(c2)
        origins.append(p)
    t = ends[1]
    tx, ty, tz = t[0, 3], t[1, 3], t[2, 3]
    tool = p + c0 * tx + c1 * ty + c2 * tz
    rot = np.stack(
        [c0 * t[0, j] + c1 * t[1, j] + c2 * t[2, j] for j in range(3)]
    )  # rot[j] = column j: (s0j, s1j, s2j)
    jac = np.empty((6, n, count))
    for i in range(n):
        z = zs[i]
        if params[i, 4] > 0.5:
            jac[:3, i] = z
            jac[3:, i] = 0.0
            continue
        dx, dy, dz = tool - origins[i]
        jac[0, i] = z[1] * dz - z[2] * dy
        jac[1, i] = z[2] * dx - z[0] * dz
        jac[2, i] = z[0] * dy - z[1] * dx
        jac[3:, i] = z
    return rot, tool, jac


def residuals(
    targets: FloatArray, rot: FloatArray, tool: FloatArray
) -> tuple[FloatArray, FloatArray]:
    """:func:`kinsim.ik.numeric.lm.residual` of each sample: ``e (6, S)`` and ``|e|^2 / 2
    (S,)``, for ``targets (S, 4, 4)`` and the pose :func:`walk` gives."""
    tp = targets[:, :3, 3].T
    tr = targets[:, :3, :3].transpose(1, 2, 0)  # tr[i, k] = R_target[i, k]
    e = np.empty((6, tp.shape[1]))
    e[:3] = tp - tool
    # d = R_target R^T: d[i, j] = sum_k R_target[i, k] s_jk, summed over k in order.
    sr = rot.transpose(1, 0, 2)  # sr[j, k] = s_jk
    d = tr[:, None, 0] * sr[None, :, 0] + tr[:, None, 1] * sr[None, :, 1]
    d = d + tr[:, None, 2] * sr[None, :, 2]
    sx, sy, sz = d[2, 1] - d[1, 2], d[0, 2] - d[2, 0], d[1, 0] - d[0, 1]
    sin2 = np.sqrt(sx * sx + sy * sy + sz * sz)
    cos2 = d[0, 0] + d[1, 1] + d[2, 2] - 1.0
    angle = _of(math.atan2, sin2, cos2)
    with np.errstate(divide="ignore", invalid="ignore"):
        scale = np.where(sin2 > 1e-12, angle / sin2, 0.5 + angle * angle / 12.0)
    e[3], e[4], e[5] = sx * scale, sy * scale, sz * scale
    energy = 0.5 * (
        e[0] * e[0] + e[1] * e[1] + e[2] * e[2] + e[3] * e[3] + e[4] * e[4] + e[5] * e[5]
    )
    for s in np.flatnonzero(angle > _NEAR_PI).tolist():
        r = rot[:, :, s].T.ravel().tolist()  # s00, s01, ..., s22 as the kernel's walk
        px, py, pz = tool[:, s].tolist()
        pose = (r[0], r[1], r[2], r[3], r[4], r[5], r[6], r[7], r[8], px, py, pz)
        row = np.empty(6)
        energy[s] = residual(targets[s], pose, row)
        e[:, s] = row
    return e, energy


def converged(e: FloatArray) -> np.ndarray:
    """The kernels' stop test (below :data:`~kinsim.ik.numeric.lm.STOP` in position and
    rotation) of each column of ``e (6, S)``."""
    position = np.sqrt(e[0] * e[0] + e[1] * e[1] + e[2] * e[2])
    rotation = np.sqrt(e[3] * e[3] + e[4] * e[4] + e[5] * e[5])
    out: np.ndarray = (position <= STOP) & (rotation <= STOP)
    return out


def damped_step(jac: FloatArray, e: FloatArray, damping: FloatArray) -> FloatArray:
    """:func:`kinsim.ik.numeric.lm.damped_step` of each sample: ``dq (n, S)`` for
    ``jac (6, n, S)``, ``e (6, S)`` and ``damping (S,)`` (the lower triangle of ``J^T J +
    damping I`` factored by Cholesky, each sum in the kernel's order)."""
    n = jac.shape[1]
    g = np.zeros(jac.shape[1:])
    h = np.zeros((n, n, jac.shape[2]))
    for k in range(6):
        g = g + jac[k] * e[k]
        h = h + jac[k][:, None] * jac[k][None, :]
    h = h + np.where(np.eye(n, dtype=bool)[..., None], damping, 0.0)
    for j in range(n):
        s = h[j, j]
        for k in range(j):
            s = s - h[j, k] * h[j, k]
        djj = np.sqrt(np.maximum(s, 1e-300))
        h[j, j] = djj
        below = h[j + 1 :, j]
        for k in range(j):
            below = below - h[j + 1 :, k] * h[j, k]
        h[j + 1 :, j] = below / djj
    dq = g
    for i in range(n):
        s = dq[i]
        for k in range(i):
            s = s - h[i, k] * dq[k]
        dq[i] = s / h[i, i]
    for i in range(n - 1, -1, -1):
        s = dq[i]
        for k in range(i + 1, n):
            s = s - h[k, i] * dq[k]
        dq[i] = s / h[i, i]
    return dq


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
    """:func:`kinsim.ik.numeric.lm.run_many`: every row of ``q (N, n)`` (updated in place)
    towards ``targets (N, 4, 4)``, ``ok (N,)`` set where it converged; each row accepts,
    rejects and stops as the kernel's :func:`~kinsim.ik.numeric.lm.run` does."""
    lo, hi = limits[:, 0:1], limits[:, 1:2]
    x = np.array(q.T, dtype=float)
    if clamp:
        x = np.minimum(np.maximum(x, lo), hi)
    with np.errstate(all="ignore"):
        rot, tool, jac = walk(params, ends, x)
        e, energy = residuals(targets, rot, tool)
        mu = np.full(x.shape[1], MU_MIN)
        live = np.arange(x.shape[1])
        for _ in range(max_iter):
            live = live[~(converged(e[:, live]) | (mu[live] >= MU_MAX))]
            if not live.size:
                break
            dq = damped_step(jac[..., live], e[:, live], mu[live] * (energy[live] + LAMBDA))
            qn = x[:, live] + dq
            if clamp:
                qn = np.minimum(np.maximum(qn, lo), hi)
            rot, tool, jac_n = walk(params, ends, qn)
            e_n, energy_n = residuals(targets[live], rot, tool)
            better = energy_n < energy[live]
            took = live[better]
            x[:, took] = qn[:, better]
            e[:, took] = e_n[:, better]
            jac[..., took] = jac_n[..., better]
            energy[took] = energy_n[better]
            mu[took] = np.maximum(mu[took] * 0.5, MU_MIN)
            mu[live[~better]] *= 10.0
        ok[:] = converged(e)
    q[:] = x.T
