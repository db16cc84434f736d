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

from typing import TYPE_CHECKING

import numpy as np

from kinsim.transforms import FloatArray

if TYPE_CHECKING:
    from kinsim.robot import Robot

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


def rotation_vector(r: FloatArray) -> FloatArray:
    """Rotation vectors ``(N, 3)`` [rad] of rotations ``(N, 3, 3)`` (log map)."""
    v = 0.5 * np.stack(
        [r[:, 2, 1] - r[:, 1, 2], r[:, 0, 2] - r[:, 2, 0], r[:, 1, 0] - r[:, 0, 1]], axis=-1
    )
    s = np.linalg.norm(v, axis=-1)
    c = 0.5 * (r[:, 0, 0] + r[:, 1, 1] + r[:, 2, 2] - 1.0)
    angle = np.arctan2(s, c)
    scale = np.where(s > 1e-300, angle / np.maximum(s, 1e-300), 1.0)
    out = v * scale[:, None]
    # Near pi the skew part vanishes; take the axis from the symmetric part instead.
    near_pi = (s < 1e-6) & (c < 0.0)
    if np.any(near_pi):
        rp = r[near_pi]
        sym = 0.5 * (rp + np.swapaxes(rp, 1, 2)) + np.eye(3)
        col = np.argmax(np.linalg.norm(sym, axis=1), axis=-1)
        axis = sym[np.arange(len(rp)), :, col]
        axis /= np.linalg.norm(axis, axis=-1, keepdims=True)
        out[near_pi] = axis * angle[near_pi, None]
    return out


def residual(robot: Robot, q: FloatArray, targets: FloatArray) -> FloatArray:
    """Stacked ``[position; rotation vector]`` errors ``(N, 6)`` of ``fk(q)`` to ``targets``."""
    return pose_residual(robot.fk(q), targets)


def pose_residual(t: FloatArray, targets: FloatArray) -> FloatArray:
    """Stacked ``[position; rotation vector]`` errors ``(N, 6)`` of poses ``t`` to ``targets``."""
    e = np.empty((t.shape[0], 6))
    e[:, :3] = targets[:, :3, 3] - t[:, :3, 3]
    e[:, 3:] = rotation_vector(targets[:, :3, :3] @ np.swapaxes(t[:, :3, :3], 1, 2))
    return e


def levenberg_marquardt(
    robot: Robot,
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


# A joint value this close outside its range is round-off: it is snapped onto the limit
# [rad or m] (moving the tool by far less than the 1e-9 m verification tolerance).
LIMIT_SNAP = 1e-10


def wrap_into_limits(robot: Robot, q: FloatArray, q_ref: FloatArray | None) -> FloatArray:
    """Move revolute angles of ``q`` ``(M, K, dof)`` by multiples of 2 pi into their range.

    Among the in-range values the one nearest to ``q_ref`` ``(M, dof)`` is taken (without
    ``q_ref``: an in-range angle stays put, an out-of-range one takes the in-range value
    nearest to it); an angle that fits nowhere takes the value with the smallest limit
    violation. Values within :data:`LIMIT_SNAP` outside a limit (revolute or prismatic)
    are set onto it.
    """
    two_pi = 2.0 * np.pi
    lo, hi = robot.limits[:, 0], robot.limits[:, 1]
    revolute = ~robot.prismatic
    if q_ref is None:
        b = q.copy()
    else:
        b = q + np.round((q_ref[:, None, :] - q) / two_pi) * np.where(revolute, two_pi, 0.0)
    # Only the (few) values outside their range need more work; flat indices keep the
    # gather and scatter cheap.
    idx = np.flatnonzero((b < lo) | (b > hi))
    if idx.size == 0:
        return b
    joint = idx % q.shape[-1]
    lo_s, hi_s = lo[joint], hi[joint]
    flat = b.reshape(-1)
    bs = flat[idx]
    rev = revolute[joint]
    if q_ref is None:
        out = np.where(rev, _nearest_in_range(bs, lo_s - LIMIT_SNAP, hi_s + LIMIT_SNAP), bs)
    else:
        centre = np.broadcast_to(q_ref[:, None, :], q.shape).reshape(-1)[idx]
        out = np.where(rev, _fit(bs, centre, lo_s - LIMIT_SNAP, hi_s + LIMIT_SNAP), bs)
    snap = (out >= lo_s - LIMIT_SNAP) & (out <= hi_s + LIMIT_SNAP)
    flat[idx] = np.where(snap, np.clip(out, lo_s, hi_s), out)
    return b


def _nearest_in_range(b: FloatArray, lo: FloatArray, hi: FloatArray) -> FloatArray:
    """The ``b + 2 pi k`` in ``[lo, hi]`` nearest to out-of-range angles ``b``, else the
    one of the two representatives around the range with the smaller violation.

    Below the range the nearest candidate is the smallest representative ``>= lo``; above
    it the largest ``<= hi``; if that one overshoots, no representative fits.
    """
    two_pi = 2.0 * np.pi
    below = b < lo
    # First representative on the far side of the violated limit, moving towards the range.
    k = np.ceil(np.where(below, lo - b, b - hi) / two_pi)
    near = np.where(below, b + two_pi * k, b - two_pi * k)
    fits = (near >= lo) & (near <= hi)
    back = np.where(below, near - two_pi, near + two_pi)
    viol_near = np.where(below, near - hi, lo - near)
    viol_back = np.where(below, lo - back, back - hi)
    out: FloatArray = np.where(fits | (viol_near <= viol_back), near, back)
    return np.where((b >= lo) & (b <= hi), b, out)


def _fit(b: FloatArray, centre: FloatArray, lo: FloatArray, hi: FloatArray) -> FloatArray:
    """In-range neighbour ``b +- 2 pi`` nearest to ``centre``, else the least violation.

    ``b`` is the 2 pi representative nearest to ``centre``; ``centre`` lies in (or next to)
    the range, so no other representative can be nearer.
    """
    two_pi = 2.0 * np.pi
    up, dn = b + two_pi, b - two_pi
    in_b = (b >= lo) & (b <= hi)
    in_up = (up >= lo) & (up <= hi)
    in_dn = (dn >= lo) & (dn <= hi)
    nearer_up = np.abs(up - centre) <= np.abs(dn - centre)
    shifted = np.where(in_up & (nearer_up | ~in_dn), up, dn)
    viol_b = np.maximum(lo - b, 0.0) + np.maximum(b - hi, 0.0)
    viol_up = np.maximum(lo - up, 0.0) + np.maximum(up - hi, 0.0)
    viol_dn = np.maximum(lo - dn, 0.0) + np.maximum(dn - hi, 0.0)
    least = np.where(viol_up < viol_b, up, b)
    least = np.where(viol_dn < np.minimum(viol_b, viol_up), dn, least)
    out: FloatArray = np.where(in_b, b, np.where(in_up | in_dn, shifted, least))
    return out


def seeds(robot: Robot, count: int) -> FloatArray:
    """``(count, dof)`` deterministic seeds: the middle of the limits, then random draws."""
    rng = np.random.default_rng(SEED)
    mid = 0.5 * (robot.limits[:, 0] + robot.limits[:, 1])
    return np.vstack([mid[None], robot.random_q(max(count - 1, 0), rng)])[:count]


def solve_numeric(
    robot: Robot,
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
