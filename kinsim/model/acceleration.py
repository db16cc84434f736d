"""Acceleration kinematics of a serial chain: the classical acceleration of every DH frame
and of the tool from ``q, qd, qdd`` (compiled: :mod:`kinsim.model.accel_kernels`).

``[a; dw]`` per frame, world frame: ``a`` the classical (second time derivative)
acceleration of the frame's origin [m/s^2], ``dw`` the angular acceleration [rad/s^2].
For the tool ``[a; dw] = J qdd + Jdot qd`` with the geometric Jacobian ``J`` of
:meth:`SerialChain.jacobian`.

:func:`tool_motion` is what a run's rates take of it, in one walk a sample: the tool
point's velocity ``J qd`` (its acceleration at rest with ``qdd = qd``) and acceleration,
the same bits as two calls of :func:`accelerations` (the walk's operations, in its order;
``tests/scenario/test_rates.py``), at about a third of their cost.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from kinsim.errors import ShapeError
from kinsim.model import accel_kernels
from kinsim.model.dh import DHTable
from kinsim.model.jit import njit, prange
from kinsim.model.transforms import FloatArray

Constants = tuple[FloatArray, FloatArray, FloatArray, FloatArray]
"""``params (n, 6)``, base, per-frame offsets ``(n + 1, 4, 4)`` and tool."""


def constants(modified: DHTable, offsets: list[FloatArray]) -> Constants:
    """The kernel's constants of a table in the modified convention and the offsets of
    the table's own frames (:meth:`SerialChain.frame_offsets`)."""
    params = np.array(
        [
            [math.cos(r.alpha), math.sin(r.alpha), r.a, r.d, r.theta, float(r.is_prismatic)]
            for r in modified.rows
        ]
    )
    return params, modified.base.matrix, np.stack(offsets), modified.tool.matrix


def accelerations(
    consts: Constants, name: str, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike
) -> FloatArray:
    """``(..., dof + 2, 6)``: ``[a; dw]`` of frames ``0..n`` (the table's own convention,
    as :meth:`SerialChain.fk_all`) and, last, the tool."""
    params, base, post, tool = consts
    dof = params.shape[0]
    arrays = []
    for label, value in (("q", q), ("qd", qd), ("qdd", qdd)):
        a = np.asarray(value, dtype=float)
        if a.ndim == 0 or a.shape[-1] != dof:
            raise ShapeError(label, f"(..., {dof}) for {name}", a.shape)
        arrays.append(a)
    shape = arrays[0].shape
    for label, a in zip(("qd", "qdd"), arrays[1:], strict=True):
        if a.shape != shape:
            raise ShapeError(label, f"the shape of q, {shape}", a.shape)
    q_f, qd_f, qdd_f = (np.ascontiguousarray(a.reshape(-1, dof)) for a in arrays)
    out = np.empty((q_f.shape[0], dof + 2, 6))
    accel_kernels.accelerations(params, base, post, tool, q_f, qd_f, qdd_f, out)
    return out.reshape(shape[:-1] + (dof + 2, 6))


def tool_motion(
    consts: Constants, q: FloatArray, qd: FloatArray, qdd: FloatArray
) -> tuple[FloatArray, FloatArray]:
    """The tool point's velocity ``J qd`` and acceleration ``J qdd + Jdot qd`` ``(N, 3)``
    [m/s, m/s^2] at ``q, qd, qdd (N, n)`` (float64, unchecked: the caller's own arrays):
    bit for bit ``accelerations(consts, .., q, 0, qd)[:, -1, :3]`` and
    ``accelerations(consts, .., q, qd, qdd)[:, -1, :3]``."""
    params, base, _, tool = consts
    q_f, qd_f, qdd_f = (np.ascontiguousarray(a, dtype=float) for a in (q, qd, qdd))
    v, a = np.empty((len(q_f), 3)), np.empty((len(q_f), 3))
    _tool_motion(params, base, tool, q_f, qd_f, qdd_f, v, a)
    return v, a


_SERIAL = 2048  # samples below which threads cost more than they save (as accel_kernels')


@njit(cache=True, error_model="numpy", inline="always")
def _cross(
    ax: float, ay: float, az: float, bx: float, by: float, bz: float
) -> tuple[float, float, float]:
    return ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx


@njit(cache=True, error_model="numpy", inline="always")
def _step(
    w: tuple[float, float, float],
    dw: tuple[float, float, float],
    acc: tuple[float, float, float],
    r: tuple[float, float, float],
    z: tuple[float, float, float],
    vi: float,
    ai: float,
    prismatic: bool,
) -> tuple[tuple[float, float, float], tuple[float, float, float], tuple[float, float, float]]:
    """One joint of :func:`kinsim.model.accel_kernels.accelerations`' walk (the same
    operations in the same order): the new origin at ``r`` from the previous one as a
    point of the previous link, then the joint's own motion about or along ``z``."""
    t0, t1, t2 = _cross(dw[0], dw[1], dw[2], r[0], r[1], r[2])
    u0, u1, u2 = _cross(w[0], w[1], w[2], r[0], r[1], r[2])
    c0, c1, c2 = _cross(w[0], w[1], w[2], u0, u1, u2)
    acc = (acc[0] + t0 + c0, acc[1] + t1 + c1, acc[2] + t2 + c2)
    s0, s1, s2 = _cross(w[0], w[1], w[2], z[0], z[1], z[2])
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


@njit(cache=True, error_model="numpy", inline="always")
def _at(
    w: tuple[float, float, float],
    dw: tuple[float, float, float],
    acc: tuple[float, float, float],
    r: tuple[float, float, float],
) -> tuple[float, float, float]:
    """The acceleration of the point at ``r`` from the link's origin (``_point``'s)."""
    t0, t1, t2 = _cross(dw[0], dw[1], dw[2], r[0], r[1], r[2])
    u0, u1, u2 = _cross(w[0], w[1], w[2], r[0], r[1], r[2])
    c0, c1, c2 = _cross(w[0], w[1], w[2], u0, u1, u2)
    return acc[0] + t0 + c0, acc[1] + t1 + c1, acc[2] + t2 + c2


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
    the velocity; ``qd, qdd``: the acceleration)."""
    r00, r01, r02 = base[0, 0], base[0, 1], base[0, 2]
    r10, r11, r12 = base[1, 0], base[1, 1], base[1, 2]
    r20, r21, r22 = base[2, 0], base[2, 1], base[2, 2]
    px, py, pz = base[0, 3], base[1, 3], base[2, 3]
    zero = (0.0, 0.0, 0.0)
    w_v, dw_v, acc_v = zero, zero, zero
    w_a, dw_a, acc_a = zero, zero, zero
    for i in range(params.shape[0]):
        ca, sa, a, d, theta = params[i, 0], params[i, 1], params[i, 2], params[i, 3], params[i, 4]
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
        r = (px - ox, py - oy, pz - oz)
        z = (r02, r12, r22)
        w_v, dw_v, acc_v = _step(w_v, dw_v, acc_v, r, z, 0.0, vi, prismatic)
        w_a, dw_a, acc_a = _step(w_a, dw_a, acc_a, r, z, vi, ai, prismatic)
    r = (
        r00 * tool[0, 3] + r01 * tool[1, 3] + r02 * tool[2, 3],
        r10 * tool[0, 3] + r11 * tool[1, 3] + r12 * tool[2, 3],
        r20 * tool[0, 3] + r21 * tool[1, 3] + r22 * tool[2, 3],
    )
    v_out[s, 0], v_out[s, 1], v_out[s, 2] = _at(w_v, dw_v, acc_v, r)
    a_out[s, 0], a_out[s, 1], a_out[s, 2] = _at(w_a, dw_a, acc_a, r)


@njit(cache=True, error_model="numpy", parallel=True)
def _tool_motion(
    params: FloatArray,
    base: FloatArray,
    tool: FloatArray,
    q: FloatArray,
    qd: FloatArray,
    qdd: FloatArray,
    v_out: FloatArray,
    a_out: FloatArray,
) -> None:
    n = q.shape[0]
    if n < _SERIAL:
        for s in range(n):
            _tool_one(params, base, tool, q, qd, qdd, s, v_out, a_out)
        return
    for s in prange(n):
        index: Any = np.int64(s)  # as accel_kernels': one compilation, not two
        _tool_one(params, base, tool, q, qd, qdd, index, v_out, a_out)
