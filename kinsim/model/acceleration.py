"""Acceleration kinematics of a serial chain: the classical acceleration of every DH frame
and of the tool from ``q, qd, qdd`` (compiled: :mod:`kinsim.model.accel_kernels`).

``[a; dw]`` per frame, world frame: ``a`` the classical (second time derivative)
acceleration of the frame's origin [m/s^2], ``dw`` the angular acceleration [rad/s^2].
For the tool ``[a; dw] = J qdd + Jdot qd`` with the geometric Jacobian ``J`` of
:meth:`SerialChain.jacobian`.

:func:`tool_motion` is what a run's rates take of it, in one walk a sample: the tool
point's velocity ``J qd`` (its acceleration at rest with ``qdd = qd``) and acceleration,
the same bits as two calls of :func:`accelerations` (the same compiled walk and joint
step, :mod:`kinsim.model.accel_kernels`; ``tests/scenario/test_rates.py``), at about a
third of their cost.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike

from kinsim.errors import ShapeError
from kinsim.model import accel_kernels
from kinsim.model.dh import DHTable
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
    accel_kernels.tool_motion(params, base, tool, q_f, qd_f, qdd_f, v, a)
    return v, a
