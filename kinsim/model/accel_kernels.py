"""Acceleration kinematics of a DH chain, compiled (numba): imported lazily by
:mod:`kinsim.model.acceleration`.

One walk of the modified-DH chain per sample carries, link by link, the world-frame
angular velocity ``w``, angular acceleration ``dw`` and the classical acceleration ``a``
of the link's frame origin ``o_i`` (on joint ``i``'s axis, hence a point of both links
``i - 1`` and ``i`` for a revolute joint):

    r = o_i - o_(i-1)
    a_i = a_(i-1) + dw_(i-1) x r + w_(i-1) x (w_(i-1) x r)
    revolute:  w_i = w_(i-1) + qd_i z_i,  dw_i = dw_(i-1) + qdd_i z_i + qd_i w_(i-1) x z_i
    prismatic: a_i += qdd_i z_i + 2 qd_i w_(i-1) x z_i  (the slide and its Coriolis term)

A point fixed on link ``k`` at ``p`` (a standard-convention frame, the tool) then has
``a_p = a_k + dw_k x (p - o_k) + w_k x (w_k x (p - o_k))``.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from kinsim.model.jit import njit, prange
from kinsim.model.transforms import FloatArray

_SERIAL = 2048  # samples below which threads cost more than they save (~10 us a start)


@njit(cache=True, error_model="numpy")
def _cross(
    ax: float, ay: float, az: float, bx: float, by: float, bz: float
) -> tuple[float, float, float]:
    return ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx


@njit(cache=True, error_model="numpy")
def _point(
    out: FloatArray,
    s: int,
    k: int,
    w: tuple[float, float, float],
    dw: tuple[float, float, float],
    a: tuple[float, float, float],
    r: tuple[float, float, float],
) -> None:
    """``out[s, k]``: ``[a; dw]`` of the point at ``r`` from a link's origin (the link
    turning at ``w``, ``dw``, its origin accelerating at ``a``)."""
    t0, t1, t2 = _cross(dw[0], dw[1], dw[2], r[0], r[1], r[2])
    u0, u1, u2 = _cross(w[0], w[1], w[2], r[0], r[1], r[2])
    c0, c1, c2 = _cross(w[0], w[1], w[2], u0, u1, u2)
    out[s, k, 0] = a[0] + t0 + c0
    out[s, k, 1] = a[1] + t1 + c1
    out[s, k, 2] = a[2] + t2 + c2
    out[s, k, 3], out[s, k, 4], out[s, k, 5] = dw


@njit(cache=True, error_model="numpy")
def _one(
    params: FloatArray,
    base: FloatArray,
    post: FloatArray,
    tool: FloatArray,
    q: FloatArray,
    qd: FloatArray,
    qdd: FloatArray,
    s: int,
    out: FloatArray,
) -> None:
    """Frames ``0..n`` (each with its ``post`` offset) and the tool of sample ``s``."""
    r00, r01, r02 = base[0, 0], base[0, 1], base[0, 2]
    r10, r11, r12 = base[1, 0], base[1, 1], base[1, 2]
    r20, r21, r22 = base[2, 0], base[2, 1], base[2, 2]
    px, py, pz = base[0, 3], base[1, 3], base[2, 3]
    w = (0.0, 0.0, 0.0)
    dw = (0.0, 0.0, 0.0)
    acc = (0.0, 0.0, 0.0)
    n = params.shape[0]
    for k in range(n + 1):
        if k > 0:
            i = k - 1
            ca, sa, a, d, theta = (
                params[i, 0],
                params[i, 1],
                params[i, 2],
                params[i, 3],
                params[i, 4],
            )
            prismatic = params[i, 5] > 0.5
            qi, vi, ai = q[s, i], qd[s, i], qdd[s, i]
            if prismatic:
                d += qi
            else:
                theta += qi
            ox, oy, oz = px, py, pz
            px += a * r00
            py += a * r10
            pz += a * r20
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
            # The new origin as a point of the previous link, then the joint's own motion.
            rx, ry, rz = px - ox, py - oy, pz - oz
            t0, t1, t2 = _cross(dw[0], dw[1], dw[2], rx, ry, rz)
            u0, u1, u2 = _cross(w[0], w[1], w[2], rx, ry, rz)
            c0, c1, c2 = _cross(w[0], w[1], w[2], u0, u1, u2)
            acc = (acc[0] + t0 + c0, acc[1] + t1 + c1, acc[2] + t2 + c2)
            s0, s1, s2 = _cross(w[0], w[1], w[2], r02, r12, r22)  # w_(i-1) x z_i
            if prismatic:
                acc = (
                    acc[0] + ai * r02 + 2.0 * vi * s0,
                    acc[1] + ai * r12 + 2.0 * vi * s1,
                    acc[2] + ai * r22 + 2.0 * vi * s2,
                )
            else:
                dw = (
                    dw[0] + ai * r02 + vi * s0,
                    dw[1] + ai * r12 + vi * s1,
                    dw[2] + ai * r22 + vi * s2,
                )
                w = (w[0] + vi * r02, w[1] + vi * r12, w[2] + vi * r22)
        f = post[k]
        r = (
            r00 * f[0, 3] + r01 * f[1, 3] + r02 * f[2, 3],
            r10 * f[0, 3] + r11 * f[1, 3] + r12 * f[2, 3],
            r20 * f[0, 3] + r21 * f[1, 3] + r22 * f[2, 3],
        )
        _point(out, s, k, w, dw, acc, r)
    r = (
        r00 * tool[0, 3] + r01 * tool[1, 3] + r02 * tool[2, 3],
        r10 * tool[0, 3] + r11 * tool[1, 3] + r12 * tool[2, 3],
        r20 * tool[0, 3] + r21 * tool[1, 3] + r22 * tool[2, 3],
    )
    _point(out, s, n + 1, w, dw, acc, r)


@njit(cache=True, error_model="numpy", parallel=True)
def accelerations(
    params: FloatArray,
    base: FloatArray,
    post: FloatArray,
    tool: FloatArray,
    q: FloatArray,
    qd: FloatArray,
    qdd: FloatArray,
    out: FloatArray,
) -> None:
    """``out (N, n + 2, 6)``: ``[a; dw]`` of frames ``0..n`` and the tool, world frame, for
    samples ``q, qd, qdd (N, n)``; ``params (n, 6)`` rows ``cos alpha, sin alpha, a, d,
    theta, prismatic`` of the modified table.

    A batch of fewer than ``_SERIAL`` samples runs on the calling thread (no thread
    start-up); a larger one is spread over numba's threads (``NUMBA_NUM_THREADS``)."""
    n = q.shape[0]
    if n < _SERIAL:
        for s in range(n):
            _one(params, base, post, tool, q, qd, qdd, s, out)
        return
    for s in prange(n):
        # prange's index is a uint64: as an int64, _one compiles once, not twice.
        index: Any = np.int64(s)
        _one(params, base, post, tool, q, qd, qdd, index, out)
