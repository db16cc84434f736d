"""Compiled :func:`kinsim.model.transforms.pose_error` for the batches a run measures.

A run compares, every sample, each frame and the tool site MuJoCo reports with the FK of
the simulated joints, the tool with the commanded pose and with the target: ~10 pose
comparisons a sample. :func:`~kinsim.model.transforms.pose_error` does it in numpy (ten
``einsum`` calls over strided columns, ~30 temporaries); :func:`pose_errors` is the same
formula in one pass (``atan2(|vee(D - D^T)|, trace(D) - 1)`` with ``D = R_a^T R_b``, the
entries formed from the columns in the same order: the same bits on this machine), ~5x
faster on 1,024 samples of 7 frames (61 against 307 ns a pose). The tests hold the two to
1e-15 on random, near-identity and near-pi rotations. :func:`worst_errors` is the run's
consistency check (every DH frame and the tool site against FK) in one pass: each pair's
:func:`pose_errors`, bit for bit, and the largest of each sample, without copying the
sites out of the trace (~0.33 against ~0.59 us a sample of the PUMA's 8 poses).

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


@njit(cache=True, error_model="numpy")
def _worst(
    sites: FloatArray,
    frames: FloatArray,
    tool: FloatArray,
    position: FloatArray,
    rotation: FloatArray,
) -> None:
    n, k = frames.shape[0], frames.shape[1]
    for i in range(n):
        worst_p, worst_r = 0.0, 0.0
        for j in range(k + 1):
            a = sites[i, j]
            b = frames[i, j] if j < k else tool[i]
            x, y, z = a[0, 3] - b[0, 3], a[1, 3] - b[1, 3], a[2, 3] - b[2, 3]
            p = math.sqrt((x * x + z * z) + y * y)  # as _errors
            sx = _c(a, b, 2, 1) - _c(a, b, 1, 2)
            sy = _c(a, b, 0, 2) - _c(a, b, 2, 0)
            sz = _c(a, b, 1, 0) - _c(a, b, 0, 1)
            trace = _c(a, b, 0, 0) + _c(a, b, 1, 1) + _c(a, b, 2, 2)
            r = math.atan2(math.sqrt(sx * sx + sy * sy + sz * sz), trace - 1.0)
            # numpy's max and maximum: the larger, NaN if either is NaN.
            worst_p = p if j == 0 or p > worst_p or p != p else worst_p
            worst_r = r if j == 0 or r > worst_r or r != r else worst_r
        position[i], rotation[i] = worst_p, worst_r


@njit(cache=True, error_model="numpy", inline="always")
def _c(a: FloatArray, b: FloatArray, j: int, k: int) -> float:
    """``D_jk`` of :func:`_errors` for two ``(4, 4)`` poses."""
    return a[0, j] * b[0, k] + a[1, j] * b[1, k] + a[2, j] * b[2, k]


def worst_errors(sites: FloatArray, frames: FloatArray, tool: FloatArray) -> PoseError:
    """The largest position [m] and rotation [rad] distance of each sample between the
    first ``k + 1`` of ``sites (N, S, 4, 4)`` and ``frames (N, k, 4, 4)`` then ``tool (N, 4,
    4)``: the :func:`pose_errors` of each pair, their maximum taken as numpy's ``max`` and
    ``maximum`` take it (NaN where any is NaN), in one pass over the arrays as they are (a
    run's consistency check: every DH frame and the tool site against FK)."""
    n, k = frames.shape[0], frames.shape[1]
    if sites.shape[0] != n or sites.shape[1] < k + 1 or tool.shape != (n, 4, 4):
        raise ShapeError(
            "sites", f"(N, >= {k + 1}, 4, 4) beside (N, {k}, 4, 4) frames", sites.shape
        )
    position, rotation = np.empty(n), np.empty(n)
    _worst(sites, frames, tool, position, rotation)
    return PoseError(position=position, rotation=rotation)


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
