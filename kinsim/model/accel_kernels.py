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


Vec3 = tuple[float, float, float]


@njit(cache=True, error_model="numpy", inline="always")
def _cross(ax: float, ay: float, az: float, bx: float, by: float, bz: float) -> Vec3:
    return ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx


@njit(cache=True, error_model="numpy", inline="always")
def _at(w: Vec3, dw: Vec3, acc: Vec3, r: Vec3) -> Vec3:
    """The acceleration of the point at ``r`` from a link's origin (the link turning at
    ``w``, ``dw``, its origin accelerating at ``acc``)."""
    t0, t1, t2 = _cross(dw[0], dw[1], dw[2], r[0], r[1], r[2])
    u0, u1, u2 = _cross(w[0], w[1], w[2], r[0], r[1], r[2])
    c0, c1, c2 = _cross(w[0], w[1], w[2], u0, u1, u2)
    return acc[0] + t0 + c0, acc[1] + t1 + c1, acc[2] + t2 + c2


@njit(cache=True, error_model="numpy", inline="always")
def _step(
    w: Vec3, dw: Vec3, acc: Vec3, r: Vec3, z: Vec3, vi: float, ai: float, prismatic: bool
) -> tuple[Vec3, Vec3, Vec3]:
    """One joint of the walk: the new origin at ``r`` from the previous one as a point of
    the previous link, then the joint's own motion (rate ``vi``, acceleration ``ai``)
    about or along its axis ``z``."""
    acc = _at(w, dw, acc, r)
    s0, s1, s2 = _cross(w[0], w[1], w[2], z[0], z[1], z[2])  # w_(i-1) x z_i
    if prismatic:
        acc = (
            acc[0] + ai * z[0] + 2.0 * vi * s0,
            acc[1] + ai * z[1] + 2.0 * vi * s1,
            acc[2] + ai * z[2] + 2.0 * vi * s2,
        )
    else:
        dw = (dw[0] + ai * z[0] + vi * s0, dw[1] + ai * z[1] + vi * s1, dw[2] + ai * z[2] + vi * s2)
        w = (w[0] + vi * z[0], w[1] + vi * z[1], w[2] + vi * z[2])
    return w, dw, acc


Pose = tuple[float, float, float, float, float, float, float, float, float, float, float, float]
"""A frame's rotation (row-major) and origin: ``r00 .. r22, px, py, pz``."""


@njit(cache=True, error_model="numpy", inline="always")
def _link(f: Pose, params: FloatArray, i: int, qi: float) -> Pose:
    """The frame of joint ``i`` (modified DH) from the previous frame ``f``, at ``qi``."""
    r00, r01, r02, r10, r11, r12, r20, r21, r22, px, py, pz = f
    ca, sa, a, d, theta = params[i, 0], params[i, 1], params[i, 2], params[i, 3], params[i, 4]
    if params[i, 5] > 0.5:
        d += qi
    else:
        theta += qi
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
    return r00, r01, r02, r10, r11, r12, r20, r21, r22, px, py, pz


@njit(cache=True, error_model="numpy", inline="always")
def _start(base: FloatArray) -> Pose:
    return (
        base[0, 0], base[0, 1], base[0, 2], base[1, 0], base[1, 1], base[1, 2],
        base[2, 0], base[2, 1], base[2, 2], base[0, 3], base[1, 3], base[2, 3],
    )  # fmt: skip


@njit(cache=True, error_model="numpy", inline="always")
def _offset(f: Pose, m: FloatArray) -> Vec3:
    """The world vector from frame ``f``'s origin to the point ``m[:3, 3]`` of its axes."""
    return (
        f[0] * m[0, 3] + f[1] * m[1, 3] + f[2] * m[2, 3],
        f[3] * m[0, 3] + f[4] * m[1, 3] + f[5] * m[2, 3],
        f[6] * m[0, 3] + f[7] * m[1, 3] + f[8] * m[2, 3],
    )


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
    f = _start(base)
    zero = (0.0, 0.0, 0.0)
    w, dw, acc = zero, zero, zero
    n = params.shape[0]
    for k in range(n + 1):
        if k > 0:
            i = k - 1
            g = _link(f, params, i, q[s, i])
            r = (g[9] - f[9], g[10] - f[10], g[11] - f[11])
            w, dw, acc = _step(w, dw, acc, r, (g[2], g[5], g[8]), qd[s, i], qdd[s, i],
                               params[i, 5] > 0.5)  # fmt: skip
            f = g
        out[s, k, 0], out[s, k, 1], out[s, k, 2] = _at(w, dw, acc, _offset(f, post[k]))
        out[s, k, 3], out[s, k, 4], out[s, k, 5] = dw
    out[s, n + 1, 0], out[s, n + 1, 1], out[s, n + 1, 2] = _at(w, dw, acc, _offset(f, tool))
    out[s, n + 1, 3], out[s, n + 1, 4], out[s, n + 1, 5] = dw


@njit(cache=True, error_model="numpy")
def _tool_one(
    params: FloatArray,
    base: FloatArray,
    tool: FloatArray,
    q: FloatArray,
    qd: FloatArray,
    qdd: FloatArray,
    s: int,
    v_out: FloatArray,
    a_out: FloatArray,
) -> None:
    """Sample ``s``: the pose walk once, two motions along it (at rest with ``qdd = qd``:
    the velocity; ``qd, qdd``: the acceleration), each :func:`_one`'s tool row."""
    f = _start(base)
    zero = (0.0, 0.0, 0.0)
    w_v, dw_v, acc_v = zero, zero, zero
    w_a, dw_a, acc_a = zero, zero, zero
    for i in range(params.shape[0]):
        g = _link(f, params, i, q[s, i])
        r = (g[9] - f[9], g[10] - f[10], g[11] - f[11])
        z = (g[2], g[5], g[8])
        prismatic = params[i, 5] > 0.5
        vi, ai = qd[s, i], qdd[s, i]
        w_v, dw_v, acc_v = _step(w_v, dw_v, acc_v, r, z, 0.0, vi, prismatic)
        w_a, dw_a, acc_a = _step(w_a, dw_a, acc_a, r, z, vi, ai, prismatic)
        f = g
    r = _offset(f, tool)
    v_out[s, 0], v_out[s, 1], v_out[s, 2] = _at(w_v, dw_v, acc_v, r)
    a_out[s, 0], a_out[s, 1], a_out[s, 2] = _at(w_a, dw_a, acc_a, r)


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


@njit(cache=True, error_model="numpy", parallel=True)
def tool_motion(
    params: FloatArray,
    base: FloatArray,
    tool: FloatArray,
    q: FloatArray,
    qd: FloatArray,
    qdd: FloatArray,
    v_out: FloatArray,
    a_out: FloatArray,
) -> None:
    """``v_out, a_out (N, 3)``: the tool point's rows of :func:`accelerations` at rest with
    ``qdd = qd`` (its velocity) and at ``qd, qdd`` (its acceleration), from one pose walk
    a sample (threads as :func:`accelerations`)."""
    n = q.shape[0]
    if n < _SERIAL:
        for s in range(n):
            _tool_one(params, base, tool, q, qd, qdd, s, v_out, a_out)
        return
    for s in prange(n):
        index: Any = np.int64(s)  # as accelerations': one compilation, not two
        _tool_one(params, base, tool, q, qd, qdd, index, v_out, a_out)
