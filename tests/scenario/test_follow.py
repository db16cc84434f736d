"""Following a path: the compiled run end equals numpy's, near ties included."""

from __future__ import annotations

import numpy as np
import pytest

from kinsim.scenario import follow


def numpy_run_end(q: np.ndarray, valid: np.ndarray, j: int, k: int) -> int:
    """The reference: every column's distance at once, by numpy."""
    seg = np.where(valid[k + 1 :], follow.distance(q[k + 1 :], q[k:-1, j][:, None, :]), np.inf)
    leave = ~valid[k + 1 :, j] | (seg.min(axis=1) < seg[:, j])
    return k + 1 + int(np.argmax(leave)) if leave.any() else len(q)


@pytest.mark.parametrize("dof", [2, 3, 6, 7, 8, 9, 12, 17])
def test_compiled_run_end_equals_numpy(dof: int) -> None:
    import numba  # noqa: F401  (the kernel compiles once numba is loaded)

    kernel = follow._compiled_run_end()
    assert kernel is not None
    rng = np.random.default_rng(dof)
    ties = 0
    for _ in range(400):
        n, cols = int(rng.integers(2, 40)), int(rng.integers(2, 9))
        q = np.cumsum(rng.normal(size=(n, 1, dof)) * 1e-2, axis=0) + rng.normal(size=(1, cols, dof))
        # Near ties: a column whose step from the followed one is the same components in
        # another order (the same distance, rounded differently by the order of its sum).
        j = int(rng.integers(0, cols))
        c = (j + 1) % cols
        delta = rng.normal(size=(n - 1, dof)) * rng.lognormal(size=(n - 1, dof))
        q[1:, j] = q[:-1, j] + delta
        q[1:, c] = q[:-1, j] + delta[:, rng.permutation(dof)]
        if rng.random() < 0.1:
            q[rng.integers(0, n), rng.integers(0, cols), rng.integers(0, dof)] = np.nan
        valid = rng.random((n, cols)) < 0.97
        k = int(rng.integers(0, n))
        want = numpy_run_end(q, valid, j, k)
        assert kernel(q, valid, j, k) == want
        assert follow._run_end(q, valid, j, k) == want
        ties += want < n and valid[want, j]
    assert ties > 20  # the permuted column took over at many samples: near ties were met
