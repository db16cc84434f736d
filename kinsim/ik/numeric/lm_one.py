"""One numeric target end to end, compiled: the first seed that converges within the
limits (:func:`kinsim.ik.numeric.lm.first_solution`), its angles wrapped by 2 pi as
:func:`kinsim.ik.wrap.wrap_into_limits` wraps them, its FK verified and its Jacobian's
condition tested as :func:`kinsim.ik.solve.singular_configurations` tests it.

It is what :mod:`kinsim.ik.solve` does for a batch in numpy, in one call: numpy's
per-call cost there (~0.9 ms a target on a slow machine) is twenty times the
Levenberg-Marquardt runs themselves. The tests compare both paths.
"""

from __future__ import annotations

import numpy as np

from kinsim.ik.closed_form.six_dof import wrap_joint
from kinsim.ik.numeric.lm import errors_of, first_of_seeds
from kinsim.model.jit import njit
from kinsim.model.transforms import FloatArray


@njit(cache=True, error_model="numpy")
def wrap(
    params: FloatArray, limits: FloatArray, q: FloatArray, ref: FloatArray, has_ref: bool
) -> None:
    """:func:`kinsim.ik.wrap.wrap_into_limits` of one configuration ``q (n,)`` in place
    (joint by joint, as the closed forms wrap theirs)."""
    for i in range(q.shape[0]):
        lo, hi = limits[i, 0], limits[i, 1]
        q[i] = wrap_joint(q[i], lo, hi, params[i, 4] < 0.5, ref[i], has_ref)


@njit(cache=True, error_model="numpy")
def solve_one(
    params: FloatArray,
    ends: FloatArray,
    limits: FloatArray,
    targets: FloatArray,
    refs: FloatArray,
    has_ref: bool,
    pool: FloatArray,
    iters: np.ndarray,
    reach: float,
    condition: float,
    tolerances: tuple[float, float],
    out: FloatArray,
) -> int:
    """The first solution of ``targets[0]``: ``out (n + 4,)`` = ``q``, position error [m],
    rotation error [rad], within the limits (1.0/0.0), singular (1.0/0.0). Returns 0 (no
    seed converged within the limits), 1 (a solution within ``tolerances`` [m], [rad]) or
    2 (a solution that fails them after wrapping: the caller takes the general path,
    which polishes it)."""
    n = params.shape[0]
    q = np.zeros((1, n))
    ok = np.zeros(1, dtype=np.bool_)
    first_of_seeds(params, ends, limits, targets, refs, has_ref, pool, iters, q, ok, 0)
    if not ok[0]:
        return 0
    wrap(params, limits, q[0], refs[0], has_ref)
    qk = q.reshape((1, 1, n))
    pos = np.empty((1, 1))
    rot = np.empty((1, 1))
    jac = np.empty((6, n))
    axes = np.empty((n, 6))
    errors_of(params, ends, targets, qk, pos, rot, 0, jac, axes)  # fills jac at q too
    if not (pos[0, 0] <= tolerances[0] and rot[0, 0] <= tolerances[1]):
        return 2
    within = True
    for i in range(n):
        within = within and limits[i, 0] <= q[0, i] <= limits[i, 1]
    for r in range(3):
        for c in range(n):
            jac[r, c] /= reach
    sigma = np.linalg.svd(jac)[1]
    out[:n] = q[0]
    out[n], out[n + 1] = pos[0, 0], rot[0, 0]
    out[n + 2] = 1.0 if within else 0.0
    out[n + 3] = 1.0 if sigma[sigma.shape[0] - 1] < condition * sigma[0] else 0.0
    return 1
