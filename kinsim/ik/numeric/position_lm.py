"""Levenberg-Marquardt towards a tool *position* (orientation free), compiled: the kernels
under :mod:`kinsim.ik.numeric.position`.

The same chain arrays, walk and step as the pose solver (:mod:`kinsim.ik.numeric.lm`): the
residual keeps only its position rows ``p_target - p`` [m] and the Jacobian only its
linear rows (the angular rows are zeroed, so :func:`kinsim.ik.numeric.lm.damped_step` solves
``(Jv^T Jv + mu (E + lambda) I) dq = Jv^T e``). A sample stops below :data:`lm.STOP` in
position, or when ``mu`` exceeds :data:`lm.MU_MAX` (a local minimum).
"""

from __future__ import annotations

import math

import numpy as np

from kinsim.ik.numeric.lm import LAMBDA, MU_MAX, MU_MIN, STOP, damped_step, walk, within_after_wrap
from kinsim.model.jit import njit, prange
from kinsim.model.transforms import FloatArray


@njit(cache=True, error_model="numpy")
def _residual(
    point: FloatArray, jac: FloatArray, px: float, py: float, pz: float, e: FloatArray
) -> float:
    """``e (6,)`` = ``[point - p; 0]`` and ``jac``'s angular rows zeroed; ``|e|^2 / 2``."""
    e[0], e[1], e[2] = point[0] - px, point[1] - py, point[2] - pz
    e[3] = e[4] = e[5] = 0.0
    for r in range(3, 6):
        for c in range(jac.shape[1]):
            jac[r, c] = 0.0
    return 0.5 * (e[0] * e[0] + e[1] * e[1] + e[2] * e[2])


@njit(cache=True, error_model="numpy")
def run(
    params: FloatArray, ends: FloatArray, point: FloatArray, q: FloatArray, max_iter: int
) -> bool:
    """LM from ``q (n,)`` (updated in place) towards ``point (3,)``; True when converged."""
    n = params.shape[0]
    jac = np.empty((6, n))
    jac_n = np.empty((6, n))
    axes = np.empty((n, 6))
    h = np.empty((n, n))
    dq = np.empty(n)
    qn = np.empty(n)
    e = np.empty(6)
    en = np.empty(6)
    pose = walk(params, ends, q, jac, axes)
    energy = _residual(point, jac, pose[9], pose[10], pose[11], e)
    mu = MU_MIN
    for _ in range(max_iter):
        if math.sqrt(2.0 * energy) <= STOP or mu >= MU_MAX:
            break
        damped_step(jac, e, mu * (energy + LAMBDA), h, dq)
        for i in range(n):
            qn[i] = q[i] + dq[i]
        pose = walk(params, ends, qn, jac_n, axes)
        energy_n = _residual(point, jac_n, pose[9], pose[10], pose[11], en)
        if energy_n < energy:
            q[:] = qn
            e[:] = en
            jac[:, :] = jac_n
            energy = energy_n
            mu = max(mu * 0.5, MU_MIN)
        else:
            mu *= 10.0
    return math.sqrt(2.0 * energy) <= STOP


@njit(cache=True, error_model="numpy")
def _first(
    params: FloatArray,
    ends: FloatArray,
    limits: FloatArray,
    points: FloatArray,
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
        if run(params, ends, points[m], trial, iters[k]) and within_after_wrap(
            params, limits, trial
        ):
            q[m] = trial
            ok[m] = True
            return


@njit(cache=True, error_model="numpy")
def first_solution(
    params: FloatArray,
    ends: FloatArray,
    limits: FloatArray,
    points: FloatArray,
    refs: FloatArray,
    has_ref: bool,
    pool: FloatArray,
    iters: np.ndarray,
    q: FloatArray,
    ok: np.ndarray,
) -> None:
    """Per point ``points[m]`` the seeds in turn -- ``refs[m]`` (with ``has_ref``), then
    the rows of ``pool`` -- seed ``k`` for ``iters[k]`` iterations, until one converges
    within the limits (after 2 pi wrapping): into ``q (M, n)`` and ``ok (M,)``. One core."""
    for m in range(points.shape[0]):
        _first(params, ends, limits, points, refs, has_ref, pool, iters, q, ok, m)


@njit(cache=True, error_model="numpy", parallel=True)
def first_solution_parallel(
    params: FloatArray,
    ends: FloatArray,
    limits: FloatArray,
    points: FloatArray,
    refs: FloatArray,
    has_ref: bool,
    pool: FloatArray,
    iters: np.ndarray,
    q: FloatArray,
    ok: np.ndarray,
) -> None:
    """:func:`first_solution` on every core."""
    for m in prange(points.shape[0]):
        _first(params, ends, limits, points, refs, has_ref, pool, iters, q, ok, m)
