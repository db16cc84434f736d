"""Acceleration kinematics of a serial chain: the classical acceleration of every DH frame
and of the tool from ``q, qd, qdd`` (compiled: :mod:`kinsim.model.accel_kernels`).

``[a; dw]`` per frame, world frame: ``a`` the classical (second time derivative)
acceleration of the frame's origin [m/s^2], ``dw`` the angular acceleration [rad/s^2].
For the tool ``[a; dw] = J qdd + Jdot qd`` with the geometric Jacobian ``J`` of
:meth:`SerialChain.jacobian`.
"""

from __future__ import annotations

import math
import weakref
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike

from kinsim.errors import ShapeError
from kinsim.model import accel_kernels
from kinsim.model.transforms import FloatArray

if TYPE_CHECKING:
    from kinsim.model.chain import SerialChain

_Constants = tuple[FloatArray, FloatArray, FloatArray, FloatArray]
_CONSTANTS: weakref.WeakKeyDictionary[SerialChain, _Constants] = weakref.WeakKeyDictionary()


def _constants(chain: SerialChain) -> _Constants:
    """``params (n, 6)``, base, per-frame offsets ``(n + 1, 4, 4)`` and tool."""
    got = _CONSTANTS.get(chain)
    if got is None:
        table = chain.table.to_modified()
        params = np.array(
            [
                [math.cos(r.alpha), math.sin(r.alpha), r.a, r.d, r.theta, float(r.is_prismatic)]
                for r in table.rows
            ]
        )
        post = np.stack(chain.frame_offsets())
        got = (params, table.base.matrix, post, table.tool.matrix)
        _CONSTANTS[chain] = got
    return got


def accelerations(chain: SerialChain, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike) -> FloatArray:
    """``(..., dof + 2, 6)``: ``[a; dw]`` of frames ``0..n`` (the table's own convention,
    as :meth:`SerialChain.fk_all`) and, last, the tool."""
    arrays = []
    for name, value in (("q", q), ("qd", qd), ("qdd", qdd)):
        a = np.asarray(value, dtype=float)
        if a.ndim == 0 or a.shape[-1] != chain.dof:
            raise ShapeError(name, f"(..., {chain.dof}) for {chain.name}", a.shape)
        arrays.append(a)
    shape = arrays[0].shape
    for name, a in zip(("qd", "qdd"), arrays[1:], strict=True):
        if a.shape != shape:
            raise ShapeError(name, f"the shape of q, {shape}", a.shape)
    flat = [np.ascontiguousarray(a.reshape(-1, chain.dof)) for a in arrays]
    params, base, post, tool = _constants(chain)
    out = np.empty((flat[0].shape[0], chain.dof + 2, 6))
    q_f, qd_f, qdd_f = flat
    accel_kernels.accelerations(params, base, post, tool, q_f, qd_f, qdd_f, out)
    return out.reshape(shape[:-1] + (chain.dof + 2, 6))
