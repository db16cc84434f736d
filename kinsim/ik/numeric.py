"""Numeric IK for any DH robot: batched Levenberg-Marquardt with joint limits and restarts.

The step is Sugihara's LM (``(J^T J + mu (E + lambda) I) dq = J^T e`` with
``E = |e|^2 / 2``), with a per-sample accept/reject of the step (``mu`` grows on a rejected
step and shrinks on an accepted one). ``e`` stacks the position error [m] and the rotation
vector of ``R_target R^T`` [rad], both in the world frame, matching the geometric
Jacobian's rows ``[v; w]``. ``lambda`` is small (1e-10) so that targets on the workspace
boundary, where ``J`` loses rank at the solution, still converge to 1e-11.

Joint limits: iterating unconstrained and then moving angles by 2 pi into their ranges
converged far more often than projecting every step onto the limits (measured: PUMA 560
95% against 73% from one seed); a converged solution outside the limits counts as a
failure of that seed, and the next seeds are tried.

Every target of a batch iterates at once; converged targets leave the working set, and the
restarts of one target run side by side in passes of growing width. Seeds are
deterministic: the reference configuration first (the previous sample of a path), then
the middle of the limits, then draws from ``np.random.default_rng(SEED)`` within the
limits, so results repeat exactly."""

from __future__ import annotations

import numpy as np

from kinsim.ik.wrap import wrap_into_limits
from kinsim.model.chain import SerialChain
from kinsim.model.transforms import FloatArray, rotation_log

SEED = 20240605
# LM stops a sample below these residuals [m], [rad] (verification asks for 1e-9).
STOP_POSITION = 1e-11
STOP_ROTATION = 1e-11
LAMBDA = 1e-10
MU_MIN = 0.1
MAX_ITER = 60
# Seeds per pass of the batch solver, and iterations per pass.
PASS_WIDTHS = (1, 8, 64)
PASS_ITER = (20, 20, 60)


def pose_residual(t: FloatArray, targets: FloatArray) -> FloatArray:
    """Stacked ``[position; rotation vector]`` errors ``(N, 6)`` of poses ``t`` to ``targets``."""
    e = np.empty((t.shape[0], 6))
    e[:, :3] = targets[:, :3, 3] - t[:, :3, 3]
    e[:, 3:] = rotation_log(targets[:, :3, :3] @ np.swapaxes(t[:, :3, :3], 1, 2))
    return e


def levenberg_marquardt(
    robot: SerialChain,
    targets: FloatArray,
    q0: FloatArray,
    *,
    max_iter: int = MAX_ITER,
    clamp: bool = True,
    groups: np.ndarray | None = None,
    require_within: bool = False,
) -> tuple[FloatArray, np.ndarray]:
    """Refine ``q0`` ``(N, dof)`` towards ``targets`` ``(N, 4, 4)``.

    Args:
        robot: The robot.
        targets: ``world_T_tool`` targets.
        q0: Start configurations.
        max_iter: Iteration cap per sample.
        clamp: Project each step onto the joint limits.
        groups: ``(N,)`` target index per sample: once one sample of a group converges the
            others stop (restarts of one target run side by side).
        require_within: Count a converged sample as solved only if it lies within the
            limits after 2 pi wrapping (:func:`wrap_into_limits`).

    Returns:
        ``(N, dof)`` configurations and ``(N,)`` solved mask (below the stop residuals, and
        within limits with ``require_within``).
    """
    lo, hi = robot.limits[:, 0], robot.limits[:, 1]
    q = np.clip(q0, lo, hi) if clamp else q0.copy()
    # The Jacobian of every accepted point comes with its pose from one walk of the chain.
    pose, jac_all = robot.fk_jacobian(q)
    e = pose_residual(pose, targets)
    energy = 0.5 * np.einsum("ij,ij->i", e, e)
    mu = np.full(q.shape[0], MU_MIN)

    def done(err: FloatArray) -> np.ndarray:
        out: np.ndarray = (np.linalg.norm(err[:, :3], axis=-1) <= STOP_POSITION) & (
            np.linalg.norm(err[:, 3:], axis=-1) <= STOP_ROTATION
        )
        return out

    def accepted(idx: np.ndarray) -> np.ndarray:
        good: np.ndarray = converged[idx]
        if require_within:
            qw = wrap_into_limits(robot, q[idx][:, None, :], None)[:, 0]
            good = good & robot.within_limits(qw)
        return good

    converged = done(e)
    solved = None
    if groups is not None:
        solved = np.zeros(int(groups.max()) + 1 if groups.size else 0, dtype=bool)
        all_idx = np.arange(q.shape[0])
        solved[groups[all_idx[accepted(all_idx)]]] = True
    active = np.flatnonzero(~converged if solved is None else ~converged & ~solved[groups])
    for _ in range(max_iter):
        if active.size == 0:
            break
        qa, ea = q[active], e[active]
        dq = damped_step(jac_all[active], ea, mu[active] * (energy[active] + LAMBDA))
        qn = qa + dq
        if clamp:
            qn = np.clip(qn, lo, hi)
        pose_n, jac_n = robot.fk_jacobian(qn)
        en = pose_residual(pose_n, targets[active])
        energy_n = 0.5 * np.einsum("ij,ij->i", en, en)
        better = energy_n < energy[active]
        acc = active[better]
        q[acc], e[acc], energy[acc] = qn[better], en[better], energy_n[better]
        jac_all[acc] = jac_n[better]
        mu[acc] = np.maximum(mu[acc] * 0.5, MU_MIN)
        rej = active[~better]
        mu[rej] *= 10.0
        converged[active] = done(e[active])
        # A sample whose damping has exploded is stuck in a local minimum: give up on it.
        if solved is not None and groups is not None:
            now = active[converged[active]]
            solved[groups[now[accepted(now)]]] = True
            active = active[~solved[groups[active]]]
        active = active[~converged[active] & (mu[active] < 1e8)]
    if require_within:
        return q, accepted(np.arange(q.shape[0]))
    return q, converged


# Below this many samples numpy's batched LAPACK solve is faster than the loop below.
_SOA_MIN = 256


def damped_step(jac: FloatArray, e: FloatArray, damping: FloatArray) -> FloatArray:
    """``dq = (J^T J + damping I)^-1 J^T e`` for a batch ``J (N, 6, n)``, ``e (N, 6)``.

    For large batches the normal equations are built and solved by Cholesky with one
    1-D array per matrix entry ("structure of arrays"): ``n^2 / 2`` vector operations over
    the batch beat numpy's per-matrix LAPACK calls on 6x6 and 7x7 systems.
    """
    n_batch, _, n = jac.shape
    if n_batch < _SOA_MIN:
        jt = np.swapaxes(jac, 1, 2)
        h = jt @ jac + damping[:, None, None] * np.eye(n)
        g = (jt @ e[:, :, None])[:, :, 0]
        out: FloatArray = np.asarray(np.linalg.solve(h, g[:, :, None])[:, :, 0], dtype=float)
        return out
    cols = np.ascontiguousarray(np.moveaxis(jac, 0, -1))  # (6, n, N)
    et = np.ascontiguousarray(e.T)  # (6, N)
    low: list[list[FloatArray]] = [[] for _ in range(n)]
    inv_d: list[FloatArray] = []
    for j in range(n):
        for i in range(j, n):
            t = np.einsum("kn,kn->n", cols[:, i], cols[:, j])
            if i == j:
                t += damping
            for k in range(j):
                t -= low[i][k] * low[j][k]
            if i == j:
                d = np.sqrt(np.maximum(t, 1e-300))
                inv_d.append(1.0 / d)
                low[j].append(d)
            else:
                low[i].append(t * inv_d[j])
    y: list[FloatArray] = []
    for i in range(n):
        t = np.einsum("kn,kn->n", cols[:, i], et)
        for k in range(i):
            t -= low[i][k] * y[k]
        y.append(t * inv_d[i])
    x: list[FloatArray] = [y[0]] * n
    for i in reversed(range(n)):
        t = y[i].copy()
        for k in range(i + 1, n):
            t -= low[k][i] * x[k]
        x[i] = t * inv_d[i]
    return np.stack(x, axis=-1)


def seeds(robot: SerialChain, count: int) -> FloatArray:
    """``(count, dof)`` deterministic seeds: the middle of the limits, then random draws."""
    rng = np.random.default_rng(SEED)
    mid = 0.5 * (robot.limits[:, 0] + robot.limits[:, 1])
    return np.vstack([mid[None], robot.random_q(max(count - 1, 0), rng)])[:count]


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
            return one column per seed; otherwise try seeds in turn only on targets not yet
            solved and return a single column.

    Returns:
        ``(M, K, dof)`` configurations and ``(M, K)`` converged mask.
    """
    m, dof = targets.shape[0], robot.dof
    pool = seeds(robot, restarts)
    starts = [np.broadcast_to(s, (m, dof)) for s in pool]
    if q_ref is not None:
        starts.insert(0, q_ref)
    if every_seed:
        k = len(starts)
        q0 = np.stack(starts, axis=1).reshape(m * k, dof)
        tk = np.repeat(targets, k, axis=0)
        q, ok = levenberg_marquardt(robot, tk, q0, clamp=False)
        return q.reshape(m, k, dof), ok.reshape(m, k)
    q = np.zeros((m, dof))
    ok = np.zeros(m, dtype=bool)
    todo = np.arange(m)
    # Passes of growing width: most targets converge from the first seed; the rest run
    # several restarts side by side, which costs far less than one pass per seed.
    pos = 0
    for width, iters in zip(PASS_WIDTHS, PASS_ITER, strict=True):
        if todo.size == 0 or pos >= len(starts):
            break
        chunk = starts[pos : pos + width]
        pos += width
        k = len(chunk)
        q0 = np.stack([s[todo] for s in chunk], axis=1).reshape(todo.size * k, dof)
        groups = np.repeat(np.arange(todo.size), k)
        qs, oks = levenberg_marquardt(
            robot,
            np.repeat(targets[todo], k, axis=0),
            q0,
            max_iter=iters,
            clamp=False,
            groups=groups,
            require_within=True,
        )
        oks = oks.reshape(todo.size, k)
        first = np.argmax(oks, axis=1)
        hit = oks.any(axis=1)
        qs = qs.reshape(todo.size, k, dof)[np.arange(todo.size), first]
        q[todo[hit]] = qs[hit]
        ok[todo[hit]] = True
        todo = todo[~hit]
    return q[:, None, :], ok[:, None]
