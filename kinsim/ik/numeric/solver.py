"""Numeric IK for any DH robot: Levenberg-Marquardt with joint limits and restarts.

The step is Sugihara's LM (``(J^T J + mu (E + lambda) I) dq = J^T e`` with
``E = |e|^2 / 2``), with an accept/reject of each step (``mu`` grows on a rejected step
and shrinks on an accepted one). ``e`` stacks the position error [m] and the rotation
vector of ``R_target R^T`` [rad], both in the world frame, matching the geometric
Jacobian's rows ``[v; w]``. ``lambda`` is small (1e-10) so that targets on the workspace
boundary, where ``J`` loses rank at the solution, still converge to 1e-11. The iterations
run compiled, one sample per core at a time (:mod:`kinsim.ik.numeric.lm`).

Joint limits: iterating unconstrained and then moving angles by 2 pi into their ranges
converged far more often than projecting every step onto the limits (measured: PUMA 560
95% against 73% from one seed); a converged solution outside the limits counts as a
failure of that seed, and the next seed is tried.

Seeds are deterministic: the reference configuration first (the previous sample of a
path), then the middle of the limits, then draws from ``np.random.default_rng(SEED)``
within the limits, so results repeat exactly. A target takes its seeds in that order and
stops at the first that converges within the limits; the first nine get
:data:`SHORT_ITER` iterations, the rest :data:`MAX_ITER`."""

from __future__ import annotations

import weakref

import numpy as np

from kinsim.model import jit
from kinsim.model.chain import SerialChain
from kinsim.model.transforms import FloatArray

SEED = 20240605
MAX_ITER = 60
"""Iterations of a seed (and of a refinement) at most."""
SHORT_SEEDS = 9
SHORT_ITER = 20
"""The first :data:`SHORT_SEEDS` seeds of a target get this many iterations."""
# Batches of at least this many samples use every core (a parallel launch costs ~ms).
PARALLEL_MIN = 16


def kernel_chain(robot: SerialChain) -> tuple[FloatArray, FloatArray, FloatArray]:
    """``(params, ends, limits)`` of ``robot`` for :mod:`kinsim.ik.numeric.lm` (cached)."""
    got = _CHAINS.get(robot)
    if got is None:
        table = robot.table.to_modified()
        params = np.array([[r.alpha, r.a, r.d, r.theta, float(r.is_prismatic)] for r in table.rows])
        ends = np.stack([table.base.matrix, table.tool.matrix])
        got = (params, ends, np.ascontiguousarray(robot.limits, dtype=float))
        _CHAINS[robot] = got
    return got


_CHAINS: weakref.WeakKeyDictionary[SerialChain, tuple[FloatArray, FloatArray, FloatArray]] = (
    weakref.WeakKeyDictionary()
)


def levenberg_marquardt(
    robot: SerialChain,
    targets: FloatArray,
    q0: FloatArray,
    *,
    max_iter: int = MAX_ITER,
    clamp: bool = True,
) -> tuple[FloatArray, np.ndarray]:
    """Refine ``q0`` ``(N, dof)`` towards ``targets`` ``(N, 4, 4)``.

    Args:
        robot: The robot.
        targets: ``world_T_tool`` targets.
        q0: Start configurations.
        max_iter: Iteration cap per sample.
        clamp: Project each step onto the joint limits.

    Returns:
        ``(N, dof)`` configurations and ``(N,)`` mask: below the stop residuals.
    """
    params, ends, limits = kernel_chain(robot)
    q = np.array(q0, dtype=float, order="C")
    ok = np.zeros(q.shape[0], dtype=bool)
    t = np.ascontiguousarray(targets, dtype=float)
    if jit.interpreted():
        # Interpreted one sample at a time, a redundant arm's seeds cost seconds; numpy
        # runs them all at once, to the same bits.
        from kinsim.ik.numeric import lm_numpy

        lm_numpy.run_many(params, ends, limits, t, q, max_iter, clamp, ok)
        return q, ok
    # Imported here: numba loads in about half a second, which FK alone never needs.
    from kinsim.ik.numeric import lm

    run = lm.run_many_parallel if q.shape[0] >= PARALLEL_MIN else lm.run_many
    run(params, ends, limits, t, q, max_iter, clamp, ok)
    return q, ok


def seeds(robot: SerialChain, count: int) -> FloatArray:
    """``(count, dof)`` deterministic seeds: the middle of the limits, then random draws
    (cached per robot: read-only)."""
    pools = _SEEDS.setdefault(robot, {})
    if count not in pools:
        rng = np.random.default_rng(SEED)
        mid = 0.5 * (robot.limits[:, 0] + robot.limits[:, 1])
        pool = np.vstack([mid[None], robot.random_q(max(count - 1, 0), rng)])[:count]
        pool.setflags(write=False)
        pools[count] = pool
    return pools[count]


_SEEDS: weakref.WeakKeyDictionary[SerialChain, dict[int, FloatArray]] = weakref.WeakKeyDictionary()


def solve_numeric(
    robot: SerialChain,
    targets: FloatArray,
    q_ref: FloatArray | None,
    *,
    restarts: int,
    every_seed: bool,
) -> tuple[FloatArray, np.ndarray]:
    """Numeric IK for ``targets`` ``(M, 4, 4)``.

    Args:
        robot: The robot.
        targets: ``world_T_tool`` targets.
        q_ref: ``(M, dof)`` first seed per target, or None.
        restarts: Number of seeds tried after ``q_ref``.
        every_seed: Run every seed on every target (to collect distinct solutions) and
            return one column per seed; otherwise try seeds in turn only until one
            converges within the limits, and return a single column.

    Returns:
        ``(M, K, dof)`` configurations and ``(M, K)`` converged mask.
    """
    from kinsim.ik.numeric import lm  # see levenberg_marquardt

    m, dof = targets.shape[0], robot.dof
    pool = np.ascontiguousarray(seeds(robot, restarts))
    if every_seed:
        starts = [np.broadcast_to(s, (m, dof)) for s in pool]
        if q_ref is not None:
            starts.insert(0, q_ref)
        k = len(starts)
        q0 = np.stack(starts, axis=1).reshape(m * k, dof)
        q, ok = levenberg_marquardt(robot, np.repeat(targets, k, axis=0), q0, clamp=False)
        return q.reshape(m, k, dof), ok.reshape(m, k)
    params, ends, limits = kernel_chain(robot)
    iters = seed_iterations(restarts, q_ref is not None)
    refs = np.zeros((m, dof)) if q_ref is None else np.ascontiguousarray(q_ref, dtype=float)
    q = np.zeros((m, dof))
    ok = np.zeros(m, dtype=bool)
    t = np.ascontiguousarray(targets, dtype=float)
    run = lm.first_solution_parallel if m >= PARALLEL_MIN else lm.first_solution
    run(params, ends, limits, t, refs, q_ref is not None, pool, iters, q, ok)
    return q[:, None, :], ok[:, None]


def seed_iterations(restarts: int, has_ref: bool) -> np.ndarray:
    """``iters[k]`` for seed ``k`` (0: ``q_ref``, then the pool), by position among the
    seeds tried."""
    order = np.arange(restarts + 1) - (0 if has_ref else 1)
    return np.where(order < SHORT_SEEDS, SHORT_ITER, MAX_ITER).astype(np.int64)


def first_one(
    robot: SerialChain,
    target: FloatArray,
    q_ref: FloatArray | None,
    restarts: int,
    condition: float,
    tolerances: tuple[float, float],
) -> tuple[int, FloatArray]:
    """:func:`solve_numeric` of one target ``(1, 4, 4)`` (``q_ref (1, dof)`` or None)
    with its wrapping, verification and singularity test in one compiled call
    (:func:`kinsim.ik.numeric.lm_one.solve_one`): ``(code, out)``."""
    from kinsim.ik.numeric import lm_one  # see levenberg_marquardt

    params, ends, limits = kernel_chain(robot)
    pool = np.ascontiguousarray(seeds(robot, restarts))
    refs = np.zeros((1, robot.dof)) if q_ref is None else np.ascontiguousarray(q_ref, float)
    out = np.empty(robot.dof + 4)
    code = lm_one.solve_one(
        params,
        ends,
        limits,
        np.ascontiguousarray(target, dtype=float),
        refs,
        q_ref is not None,
        pool,
        seed_iterations(restarts, q_ref is not None),
        robot.reach,
        condition,
        tolerances,
        out,
    )
    return int(code), out


def pose_errors(
    robot: SerialChain, q: FloatArray, targets: FloatArray
) -> tuple[FloatArray, FloatArray]:
    """Position [m] and rotation [rad] residuals ``(M, K)`` of ``fk(q (M, K, dof))`` to
    ``targets (M, 4, 4)``, by the compiled DH walk."""
    from kinsim.ik.numeric import lm  # see levenberg_marquardt

    params, ends, _ = kernel_chain(robot)
    m, k, _ = q.shape
    pos = np.empty((m, k))
    rot = np.empty((m, k))
    run = lm.pose_errors_parallel if m * k >= 8 * PARALLEL_MIN else lm.pose_errors
    qc = np.ascontiguousarray(q, dtype=float)
    run(params, ends, np.ascontiguousarray(targets, dtype=float), qc, pos, rot)
    return pos, rot


def jacobians(robot: SerialChain, q: FloatArray) -> FloatArray:
    """Geometric Jacobians ``(N, 6, dof)`` at ``q (N, dof)``, by the compiled DH walk."""
    from kinsim.ik.numeric import lm  # see levenberg_marquardt

    params, ends, _ = kernel_chain(robot)
    out = np.empty((q.shape[0], 6, robot.dof))
    lm.jacobians(params, ends, np.ascontiguousarray(q, dtype=float), out)
    return out
