"""Compiled :func:`kinsim.model.transforms.pose_error` for the batches a run measures.

A run compares, every sample, each frame and the tool site MuJoCo reports with the FK of
the simulated joints, the tool with the commanded pose and with the target: ~10 pose
comparisons a sample. :func:`~kinsim.model.transforms.pose_error` does it in numpy (ten
``einsum`` calls over strided columns, ~30 temporaries); :func:`pose_errors` is the same
formula in one pass (``atan2(|vee(D - D^T)|, trace(D) - 1)`` with ``D = R_a^T R_b``, the
entries formed from the columns in the same order: the same bits on this machine), ~5x
faster on 1,024 samples of 7 frames (61 against 307 ns a pose). The tests hold the two to
1e-15 on random, near-identity and near-pi rotations.

Imported by the code that measures runs (which already runs numba kernels), never by FK.
"""

from __future__ import annotations

import math

import numpy as np

from kinsim.errors import ShapeError
from kinsim.model.jit import njit
from kinsim.model.transforms import FloatArray, PoseError


@njit(cache=True, error_model="numpy")
def _errors(a: FloatArray, b: FloatArray, position: FloatArray, rotation: FloatArray) -> None:
    for i in range(a.shape[0]):
        x = a[i, 0, 3] - b[i, 0, 3]
        y = a[i, 1, 3] - b[i, 1, 3]
        z = a[i, 2, 3] - b[i, 2, 3]
        position[i] = math.sqrt((x * x + z * z) + y * y)  # numpy einsum's order here
        # D_jk = sum_m a_mj b_mk (column j of a against column k of b): the trace and the
        # three skew differences are all it needs.
        sx = _d(a, b, i, 2, 1) - _d(a, b, i, 1, 2)
        sy = _d(a, b, i, 0, 2) - _d(a, b, i, 2, 0)
        sz = _d(a, b, i, 1, 0) - _d(a, b, i, 0, 1)
        trace = _d(a, b, i, 0, 0) + _d(a, b, i, 1, 1) + _d(a, b, i, 2, 2)
        rotation[i] = math.atan2(math.sqrt(sx * sx + sy * sy + sz * sz), trace - 1.0)


@njit(cache=True, error_model="numpy", inline="always")
def _d(a: FloatArray, b: FloatArray, i: int, j: int, k: int) -> float:
    return a[i, 0, j] * b[i, 0, k] + a[i, 1, j] * b[i, 1, k] + a[i, 2, j] * b[i, 2, k]


def pose_errors(t_a: FloatArray, t_b: FloatArray) -> PoseError:
    """Position [m] and rotation [rad] distance between transforms ``(..., 4, 4)`` of the
    same shape (as :func:`kinsim.model.transforms.pose_error`, without broadcasting)."""
    a = np.ascontiguousarray(t_a, dtype=float)
    b = np.ascontiguousarray(t_b, dtype=float)
    if a.shape != b.shape or a.shape[-2:] != (4, 4):
        raise ShapeError("t_b", f"the shape of t_a, {a.shape}, ending (4, 4)", b.shape)
    shape = a.shape[:-2]
    position, rotation = np.empty(shape), np.empty(shape)
    _errors(a.reshape(-1, 4, 4), b.reshape(-1, 4, 4), position.reshape(-1), rotation.reshape(-1))
    return PoseError(position=position, rotation=rotation)
