"""The general 6R elimination compiled: one target from pose to polished, distinct
candidates (:func:`complete_many`; a reading of the chain: :func:`entry`), and one pose
of ``robot.ik`` from those to sorted, verified rows (:func:`finish`).

The steps and their numbers are those of :mod:`kinsim.ik.general_6r.elimination` (its numpy
``Elimination.roots`` and ``complete`` are the reference the tests compare this with),
with one change in how the eigenproblem is solved. The companion matrix ``C (24, 24)`` of
``M(y) = A0 + y A1 + y^2 A2`` has 8 eigenvalues at ``y = +-i`` that are no roots (the
factor ``(1 + y^2)^4`` of ``det M``). Their eigenvectors ``[w; +-i w]`` do not depend on
the target: ``M(i)`` keeps only the ``cos q3 + i sin q3`` part of the left side, whose
rows for the ``x`` and ``y`` components of each rotated vector are proportional, so its
null space ``w`` (4 vectors) is that of the arm's constant left coefficients
(:func:`kinsim.ik.general_6r.elimination.deflation_basis`, once per arm). With an orthonormal basis
``Q = [Q1 Q2]`` whose ``Q1`` spans them, ``Q^T C Q = [[C11, C12], [0, C22]]``: the 16
roots are the eigenvalues of ``C22 (16, 16)`` (a third of the work of the 24 x 24
problem), and an eigenvector ``u`` of ``C22`` gives ``C``'s as ``Q1 z + Q2 u`` with
``(y - C11) z = C12 u``. Where the basis is missing (a reading whose left side depends on
the target) or does not split ``C`` (``|C21|`` above round-off) the full problem is
solved.

The eigenproblem is LAPACK's real ``dgeev``, the SVDs and linear solves LAPACK's
``dgesdd`` and ``dgesv`` as numba's ``np.linalg`` calls them (:mod:`kinsim.ik.general_6r.lapack`);
everything else is plain loops.

Compiling on an empty numba cache (a fresh clone, CI) is the cost this layout keeps
down: numba links a callee's whole code into each caller and optimises and compiles it
there again, so a step nested five deep is compiled five times. :func:`entry` calls the
steps (:func:`_reading`, :func:`roots`, :func:`polish`, :func:`_unread`,
:func:`finish`) itself, not each through the one before; array-to-array slice
assignments and numba's ``np.linalg`` (whose shape checks compile their error messages)
are kept out.

The module runs past the ~500-line guide as one concept: one compiled pipeline from a
pose to sorted rows, whose steps share the packed arm's layout and its small dense
helpers; split, its halves would import each other's private names.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from kinsim.ik.closed_form.six_dof import is_rigid, wrap_joint
from kinsim.ik.general_6r.lapack import cond, eig, solve, svd
from kinsim.ik.numeric.lm import damped_step, errors_of, walk
from kinsim.ik.rules import TWO_PI, is_duplicate, wrapped
from kinsim.model.transforms import RIGID_TOLERANCE, FloatArray

MAX_SOLUTIONS = 16
"""Real solutions of a 6R arm at most (the polynomial's degree)."""

GRID = np.array([0.0, 2.0 * math.pi / 3.0, 4.0 * math.pi / 3.0])
# {1, cos, sin} at the grid -> its coefficients: exact for first-order trigonometric terms.
FROM_GRID = np.linalg.inv(np.stack([np.ones(3), np.cos(GRID), np.sin(GRID)], axis=1))
# (1 + x^2) {1, cos, sin} in powers x^0, x^1, x^2 of the half-angle tangent x.
HALF = np.array([[1.0, 0.0, 1.0], [1.0, 0.0, -1.0], [0.0, 2.0, 0.0]])
HALF2 = np.kron(HALF, HALF)
SHIFTS = np.array([0.37, 1.91, 3.53])
"""Constant shifts of ``q3`` tried per target [rad]."""
REAL_TOL = 1e-5
"""An eigenvalue is real when ``|Im y| <= REAL_TOL (1 + |y|)`` (a near-double root
splits into a close complex pair; verification then decides)."""
RANK_TOL = 1e-10
"""Relative singular value below which the elimination of a target is degenerate."""
LEAD_TOL = 1e-6
"""A leading matrix this well conditioned (smallest to largest singular value) is taken."""
NEWTON_STEPS = 3
NEWTON_DAMPING = 1e-12
NEWTON_STOP = 1e-12
"""Rows stop below this position [m] and rotation [rad] error."""
ACCEPT_TOL = 1e-6
"""Polished candidates within this [m], [rad] are returned (the caller verifies to 1e-9)."""
DUPLICATE_TOL = 1e-6
SPLIT_TOL = 1e-10
"""The deflation basis splits a target's companion matrix when the block it should zero
is below this times the companion's largest entry (else the full problem is solved)."""
NULL_GAP = 1e-8
"""The arm's ``M(i)`` has a clean 4-dimensional null space when its 8th singular value is
above this and its 9th below :data:`RANK_TOL` (relative to the largest)."""


def rz(q: FloatArray) -> FloatArray:
    """``Rz(q) (..., 4, 4)``."""
    c, s = np.cos(q), np.sin(q)
    out = np.zeros(np.shape(q) + (4, 4))
    out[..., 0, 0], out[..., 0, 1], out[..., 1, 0], out[..., 1, 1] = c, -s, s, c
    out[..., 2, 2] = out[..., 3, 3] = 1.0
    return out


RZ_GRID = rz(GRID)
RZ_NEG_GRID = rz(-GRID)
_N = MAX_SOLUTIONS
WIDTH = 10
"""Columns of a row of :func:`finish`: ``q`` (6), position error [m], rotation
error [rad], the root's column (its label), within the limits (1/0)."""

# -- small dense helpers -------------------------------------------------------------------


@njit(cache=True, error_model="numpy")
def _mm(a: FloatArray, b: FloatArray, out: FloatArray) -> FloatArray:
    """``out = a @ b`` (small matrices, plain loops); returns ``out``."""
    for i in range(a.shape[0]):
        for j in range(b.shape[1]):
            s = 0.0
            for k in range(a.shape[1]):
                s += a[i, k] * b[k, j]
            out[i, j] = s
    return out


@njit(cache=True, error_model="numpy")
def _copy(src: FloatArray, out: FloatArray) -> FloatArray:
    """``out[:] = src`` for 2-D arrays of one shape (plain loops: numba's slice assignment
    compiles its shape-mismatch message, seconds on a cold cache); returns ``out``."""
    for i in range(src.shape[0]):
        for j in range(src.shape[1]):
            out[i, j] = src[i, j]
    return out


@njit(cache=True, error_model="numpy")
def _inverse(t: FloatArray, out: FloatArray) -> FloatArray:
    """Rigid inverse (:func:`kinsim.model.transforms.inverse`) into ``out``."""
    for i in range(3):
        for j in range(3):
            out[i, j] = t[j, i]
        out[3, i] = 0.0
    for i in range(3):
        out[i, 3] = -(out[i, 0] * t[0, 3] + out[i, 1] * t[1, 3] + out[i, 2] * t[2, 3])
    out[3, 3] = 1.0
    return out


@njit(cache=True, error_model="numpy")
def _times_rz(a: FloatArray, q: float, out: FloatArray) -> FloatArray:
    """``out = a @ Rz(q)`` for ``a (4, 4)``."""
    c, s = math.cos(q), math.sin(q)
    for i in range(4):
        x, y = a[i, 0], a[i, 1]
        out[i, 0] = c * x + s * y
        out[i, 1] = -s * x + c * y
        out[i, 2] = a[i, 2]
        out[i, 3] = a[i, 3]
    return out


@njit(cache=True, error_model="numpy")
def _quantities(v: FloatArray, out: FloatArray) -> None:
    """The 14 quantities of ``z = v[:3, 0]``, ``p = v[:3, 1]`` into ``out (14,)``
    (:func:`kinsim.ik.general_6r.elimination._quantities`)."""
    z0, z1, z2 = v[0, 0], v[1, 0], v[2, 0]
    p0, p1, p2 = v[0, 1], v[1, 1], v[2, 1]
    pp = p0 * p0 + p1 * p1 + p2 * p2
    pz = p0 * z0 + p1 * z1 + p2 * z2
    out[0], out[1], out[2], out[3], out[4], out[5] = p0, p1, p2, z0, z1, z2
    out[6], out[7] = pp, pz
    out[8], out[9], out[10] = p1 * z2 - p2 * z1, p2 * z0 - p0 * z2, p0 * z1 - p1 * z0
    out[11], out[12], out[13] = (
        pp * z0 - 2.0 * pz * p0,
        pp * z1 - 2.0 * pz * p1,
        pp * z2 - 2.0 * pz * p2,
    )


# -- the elimination's constant part and right side ----------------------------------------


@njit(cache=True, error_model="numpy")
def constant_part(g: FloatArray, left: FloatArray, shifted: FloatArray) -> None:
    """``left (3, 14, 9)`` and ``shifted (3, 3, 14, 9)`` of constants ``g (7, 4, 4)``
    (:class:`kinsim.ik.general_6r.elimination.Elimination`)."""
    quant = np.empty((3, 3, 3, 14))
    a = np.empty((4, 4))
    b = np.empty((4, 4))
    v = np.empty((4, 2))
    for i in range(3):
        _mm(RZ_GRID[i], g[3], a)
        for j in range(3):
            _mm(a, RZ_GRID[j], b)
            c4 = _mm(b, g[4], np.empty((4, 4)))
            for k in range(3):
                _mm(c4, RZ_GRID[k], b)
                c5 = _mm(b, g[5], np.empty((4, 4)))
                for r in range(4):
                    v[r, 0], v[r, 1] = c5[r, 2], c5[r, 3]
                _quantities(v, quant[i, j, k])
    for ia in range(3):
        for ib in range(3):
            for ic in range(3):
                for n in range(14):
                    s = 0.0
                    for i in range(3):
                        for j in range(3):
                            for k in range(3):
                                f = FROM_GRID[ia, i] * FROM_GRID[ib, j] * FROM_GRID[ic, k]
                                s += f * quant[i, j, k, n]
                    left[ia, n, 3 * ib + ic] = s
    for d in range(3):
        c, s_ = math.cos(SHIFTS[d]), math.sin(SHIFTS[d])
        for n in range(14):
            for m in range(9):
                shifted[d, 0, n, m] = left[0, n, m]
                shifted[d, 1, n, m] = c * left[1, n, m] + s_ * left[2, n, m]
                shifted[d, 2, n, m] = -s_ * left[1, n, m] + c * left[2, n, m]


@njit(cache=True, error_model="numpy")
def basis_of(left: FloatArray, basis: FloatArray) -> bool:
    """Into ``basis (24, 24)``: an orthonormal basis whose first 8 columns span the
    companion matrix's eigenvectors at ``y = +-i``, for the left side ``left (3, 14, 9)``;
    True where the arm's ``M(i)`` has a clean 4-dimensional null space (else the basis is
    not to be used).

    At ``y = i`` the half-angle terms ``1 + y^2`` vanish and ``M(i) = 2 N (L_cos + i
    L_sin)`` (``N`` the target's 6 combinations): its null space is that of ``L_cos + i
    L_sin`` in the 12 monomials, both row blocks, a property of the arm; an eigenvector
    is ``[w; i w]``, and its real and imaginary parts span the 8 columns."""
    # L_cos + i L_sin in powers of x4, x5, both row blocks, as the real matrix
    # [[Re, -Im], [Im, Re]] (56, 24): its null vectors (x, y) are those w = x + i y.
    big = np.zeros((56, 24))
    for n in range(14):
        for cp in range(9):
            re = im = 0.0
            for c in range(9):
                re += left[1, n, c] * HALF2[c, cp]
                im += left[2, n, c] * HALF2[c, cp]
            for r, col in ((n, cp), (14 + n, cp + 3)):
                big[r, col], big[r, 12 + col] = re, -im
                big[28 + r, col], big[28 + r, 12 + col] = im, re
    _, sigma, vt, info = svd(big)
    top = max(sigma[0], 1e-300)
    # Each complex null vector gives two real ones (w and i w): 8 of 24.
    clean = info == 0 and sigma[15] > NULL_GAP * top and sigma[16] <= RANK_TOL * top
    v = np.empty((24, 8))
    for k in range(8):
        for i in range(12):
            x, y = vt[16 + k, i], vt[16 + k, 12 + i]
            v[i, k], v[12 + i, k] = x, -y  # the real part of [w; i w] (of i w: its imaginary)
    u, _, _, info = svd(v)
    _copy(u, basis)
    return clean and info == 0


@njit(cache=True, error_model="numpy")
def _right(g_inv: FloatArray, t: FloatArray, out: FloatArray) -> None:
    """``out (14, 9)``: the right side's coefficients over ``{1, cos, sin}`` of ``q1``
    times those of ``q2`` (:meth:`kinsim.ik.general_6r.elimination.Elimination.right`)."""
    a = _mm(_mm(g_inv[0], t, np.empty((4, 4))), g_inv[6], np.empty((4, 4)))
    x = np.empty((4, 2))
    for r in range(4):
        x[r, 0], x[r, 1] = a[r, 2], a[r, 3]
    quant = np.empty((3, 3, 14))
    tmp = np.empty((4, 2))
    y = np.empty((4, 2))
    w = np.empty((4, 2))
    for i in range(3):
        _mm(g_inv[1], _mm(RZ_NEG_GRID[i], x, tmp), y)
        for j in range(3):
            _mm(g_inv[2], _mm(RZ_NEG_GRID[j], y, tmp), w)
            _quantities(w, quant[i, j])
    for ia in range(3):
        for ib in range(3):
            for n in range(14):
                s = 0.0
                for i in range(3):
                    for j in range(3):
                        s += FROM_GRID[ia, i] * FROM_GRID[ib, j] * quant[i, j, n]
                out[n, 3 * ia + ib] = s


# -- the eigenproblem ----------------------------------------------------------------------


@njit(cache=True, error_model="numpy")
def _leading(
    null: FloatArray, shifted: FloatArray, q_right: FloatArray, d: int, out: FloatArray
) -> None:
    """``out (3, 12, 12)``: the coefficients of ``y^0, y^1, y^2`` of the 12 equations for
    shift ``d`` (rows: the 6 combinations, then the same times ``x4``)."""
    six = np.empty((3, 6, 9))
    for i3 in range(3):
        for r in range(6):
            for c in range(9):
                s = 0.0
                for n in range(14):
                    coef = shifted[d, i3, n, c]
                    if i3 == 0 and c == 0:
                        coef -= q_right[n, 0]
                    s += null[r, n] * coef
                six[i3, r, c] = s
    out[:] = 0.0
    h = np.empty(9)
    for k in range(3):
        for r in range(6):
            for c in range(9):
                hc = 0.0
                for i3 in range(3):
                    hc += HALF[i3, k] * six[i3, r, c]
                h[c] = hc
            for cp in range(9):
                s = 0.0
                for c in range(9):
                    s += h[c] * HALF2[c, cp]
                out[k, r, cp] = s
                out[k, r + 6, cp + 3] = s


@njit(cache=True, error_model="numpy")
def _score(a2: FloatArray) -> float:
    """Smallest over largest singular value of the leading matrix."""
    c = cond(a2)
    if not c < math.inf:
        return 0.0
    return 1.0 / c


@njit(cache=True, error_model="numpy")
def _companion_rhs(mat: FloatArray) -> FloatArray:
    """``[A0 A1] (12, 24)`` of the coefficients ``mat (3, 12, 12)``: the right side whose
    solution by ``A2`` is minus the companion's last block row."""
    rhs = np.empty((12, 24))
    for i in range(12):
        for j in range(12):
            rhs[i, j], rhs[i, 12 + j] = mat[0, i, j], mat[1, i, j]
    return rhs


@njit(cache=True, error_model="numpy")
def _proves_conditioned(a: FloatArray, score: float) -> bool:
    """True where the smallest over the largest singular value of ``a (n, n)`` is proven
    above ``score``: ``s_min / s_max >= 1 / (|A|_F |A^-1|_F)``, the inverse by one LU
    solve, asked to clear twice ``score`` (the rounding of the inverse of a matrix this
    well conditioned is far below that margin, and so is that of the SVD's own score:
    where this holds, ``1 / cond(a) > score`` holds too). False proves nothing: the SVD
    then decides. A solve costs a fraction of the SVD's singular values."""
    n = a.shape[0]
    eye = np.zeros((n, n))
    for i in range(n):
        eye[i, i] = 1.0
    inv, info = solve(a, eye)
    if info != 0:
        return False
    na = ni = 0.0
    for i in range(n):
        for j in range(n):
            na += a[i, j] * a[i, j]
            ni += inv[i, j] * inv[i, j]
    bound = 1.0 / (2.0 * score)
    return na * ni < bound * bound


@njit(cache=True, error_model="numpy")
def _first_solve(
    mats: FloatArray, null: FloatArray, shifted: FloatArray, q_right: FloatArray
) -> tuple[FloatArray, int, bool]:
    """The leading coefficients of shift 0 into ``mats[0]`` and their companion row
    (``x``, ``info`` of :func:`kinsim.ik.general_6r.lapack.solve`), and whether the
    leading matrix is proven well conditioned (score above :data:`LEAD_TOL`)."""
    _leading(null, shifted, q_right, 0, mats[0])
    x, info = solve(mats[0, 2], _companion_rhs(mats[0]))
    return x, info, info == 0 and _proves_conditioned(mats[0, 2], LEAD_TOL)


@njit(cache=True, error_model="numpy")
def _solve_complex(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``a^-1 b`` (``a (n, n)`` complex, overwritten) by Gaussian elimination with
    partial pivoting."""
    n = a.shape[0]
    x = b.copy()
    for k in range(n):
        p = k
        for i in range(k + 1, n):
            if abs(a[i, k]) > abs(a[p, k]):
                p = i
        if p != k:
            for j in range(n):
                a[k, j], a[p, j] = a[p, j], a[k, j]
            x[k], x[p] = x[p], x[k]
        for i in range(k + 1, n):
            f = a[i, k] / a[k, k]
            for j in range(k + 1, n):
                a[i, j] -= f * a[k, j]
            x[i] -= f * x[k]
    for i in range(n - 1, -1, -1):
        s = x[i]
        for j in range(i + 1, n):
            s -= a[i, j] * x[j]
        x[i] = s / a[i, i]
    return x


@njit(cache=True, error_model="numpy")
def _eigen(b: FloatArray, basis: FloatArray, has_basis: bool) -> tuple[np.ndarray, np.ndarray, int]:
    """The eigenvalues ``(k,)`` and eigenvectors ``(k, 24)`` (complex) of the companion
    ``[[0, I], [B0, B1]]`` with ``b = [B0 B1] (12, 24)``: its 16 roots, deflated by
    ``basis`` where it splits the companion, else all 24. Returns ``(values, vectors,
    info)``; a vector is computed only for an eigenvalue that may be real."""
    big = 1.0
    for i in range(12):
        for j in range(24):
            big = max(big, abs(b[i, j]))
    if has_basis:
        # C Q, then Q^T (C Q).
        cq = np.empty((24, 24))
        for i in range(12):
            for j in range(24):
                cq[i, j] = basis[12 + i, j]
                s = 0.0
                for k in range(24):
                    s += b[i, k] * basis[k, j]
                cq[12 + i, j] = s
        ct = np.empty((24, 24))
        for i in range(24):
            for j in range(24):
                s = 0.0
                for k in range(24):
                    s += basis[k, i] * cq[k, j]
                ct[i, j] = s
        split = 0.0
        for i in range(8, 24):
            for j in range(8):
                split = max(split, abs(ct[i, j]))
        has_basis = split <= SPLIT_TOL * big
    if has_basis:
        m = 16
        a_t = np.empty((m, m))
        for i in range(m):
            for j in range(m):
                a_t[j, i] = ct[8 + i, 8 + j]
    else:
        m = 24
        a_t = np.zeros((m, m))
        for i in range(12):
            a_t[12 + i, i] = 1.0
            for j in range(24):
                a_t[j, 12 + i] = b[i, j]
    wr = np.empty(m)
    wi = np.empty(m)
    vr_t = np.empty((m, m))
    info = eig(a_t, wr, wi, vr_t)
    values = wr + 1j * wi
    vectors = np.zeros((m, 24), dtype=np.complex128)
    for j in range(m):
        y = values[j]
        if abs(y.imag) > REAL_TOL * (1.0 + abs(y)):
            continue
        u = np.empty(m, dtype=np.complex128)
        for i in range(m):
            if wi[j] == 0.0:
                u[i] = vr_t[j, i]
            elif wi[j] > 0.0:
                u[i] = vr_t[j, i] + 1j * vr_t[j + 1, i]
            else:
                u[i] = vr_t[j - 1, i] - 1j * vr_t[j, i]
        if not has_basis:
            for i in range(m):
                vectors[j, i] = u[i]
            continue
        # (y - C11) z = C12 u, then v = Q1 z + Q2 u.
        a = np.empty((8, 8), dtype=np.complex128)
        rhs = np.empty(8, dtype=np.complex128)
        for i in range(8):
            acc = 0.0j
            for k in range(16):
                acc += ct[i, 8 + k] * u[k]
            rhs[i] = acc
            for k in range(8):
                a[i, k] = (y if i == k else 0.0) - ct[i, k]
        z = _solve_complex(a, rhs)
        for i in range(24):
            acc = 0.0j
            for k in range(8):
                acc += basis[i, k] * z[k]
            for k in range(16):
                acc += basis[i, 8 + k] * u[k]
            vectors[j, i] = acc
    return values, vectors, info


@njit(cache=True, error_model="numpy")
def _stable_order(key: FloatArray) -> np.ndarray:
    """The indices that sort ``key`` (stable: ties keep their order), by insertion."""
    n = key.shape[0]
    order = np.empty(n, dtype=np.int64)
    for i in range(n):
        j = i
        while j > 0 and key[order[j - 1]] > key[i]:
            order[j] = order[j - 1]
            j -= 1
        order[j] = i
    return order


@njit(cache=True, error_model="numpy")
def _ratio_angles(w: FloatArray) -> tuple[float, float]:
    """``q4, q5`` from the eigenvector's ``w (4, 3)``: each ``2 atan(num / den)`` at the
    largest ``|den|``, ``den = w[a, b]``, ``num = w[a + da, b + db]`` over ``a < rows, b <
    cols`` (``(rows, cols, da, db)`` (3, 3, 1, 0) for ``q4``, (4, 2, 0, 1) for ``q5``;
    :func:`kinsim.ik.general_6r.elimination._ratio_angle`). One function, not one per literal
    ``(rows, cols, da, db)``: numba compiles a specialisation for each."""
    out = np.empty(2)
    for k in range(2):
        rows, cols, da, db = (3, 3, 1, 0) if k == 0 else (4, 2, 0, 1)
        best, ka, kb = -1.0, 0, 0
        for a in range(rows):
            for b in range(cols):
                if abs(w[a, b]) > best:
                    best, ka, kb = abs(w[a, b]), a, b
        d, n = w[ka, kb], w[ka + da, kb + db]
        sign = 1.0 if d > 0 else (-1.0 if d < 0 else 0.0)
        out[k] = 2.0 * math.atan2(n * sign, abs(d))
    return out[0], out[1]


@njit(cache=True, error_model="numpy")
def _last_angle(g: FloatArray, g_inv: FloatArray, t: FloatArray, q: FloatArray) -> float:
    """``q6`` from ``q1 ... q5`` and the target."""
    a = g[0].copy()
    b = np.empty((4, 4))
    for i in range(5):
        _times_rz(a, q[i], b)
        _mm(b, g[i + 1], a)
    last = _mm(_mm(_inverse(a, b), t, np.empty((4, 4))), g_inv[6], np.empty((4, 4)))
    return math.atan2(last[1, 0], last[0, 0])


@njit(cache=True, error_model="numpy")
def roots(
    g: FloatArray,
    g_inv: FloatArray,
    left: FloatArray,
    shifted: FloatArray,
    basis: FloatArray,
    has_basis: bool,
    t: FloatArray,
    q: FloatArray,
    ok: np.ndarray,
) -> bool:
    """Raw candidates of target ``t (4, 4)`` into ``q (16, 6)``, ``ok (16,)`` (columns in
    order of their eigenvalue's distance from the real axis); True where the elimination
    is degenerate (no candidate then).
    :meth:`kinsim.ik.general_6r.elimination.Elimination.roots`."""
    q[:] = 0.0
    ok[:] = False
    q_right = np.empty((14, 9))
    _right(g_inv, t, q_right)
    u, sigma, vt, info = svd(q_right[:, 1:])
    if info != 0 or sigma[7] <= RANK_TOL * sigma[0]:
        return True
    null = np.ascontiguousarray(u[:, 8:].T)
    mats = np.empty((3, 3, 12, 12))
    # Shift 0's leading matrix is factored whatever its condition (its companion is the
    # one wanted unless its score is below LEAD_TOL); a bound through its inverse that
    # proves the score above LEAD_TOL (:func:`_proves_conditioned`) spares its SVD.
    x, info, certified = _first_solve(mats, null, shifted, q_right)
    best = 0
    if not certified:
        score = np.zeros(3)
        best = -1
        for d in range(3):
            if d:
                _leading(null, shifted, q_right, d, mats[d])
            score[d] = _score(mats[d, 2])
            if score[d] > LEAD_TOL:
                best = d
                break
        if best < 0:
            best = 0
            for d in range(1, 3):
                if score[d] > score[best]:
                    best = d
        if score[best] <= RANK_TOL:
            return True
        if best != 0:
            x, info = solve(mats[best, 2], _companion_rhs(mats[best]))
    if info != 0:
        return True
    b = -x
    values, vectors, info = _eigen(b, basis, has_basis)
    if info != 0:
        return True
    m = values.shape[0]
    realness = np.abs(values.imag) / (1.0 + np.abs(values))
    order = _stable_order(realness)
    delta = SHIFTS[best]
    w = np.empty((4, 3))
    trig3 = np.empty(3)
    trig45 = np.empty(9)
    lhs = np.empty(14)
    proj = np.empty(8)
    for col in range(min(m, _N)):
        j = order[col]
        if realness[j] > REAL_TOL:
            continue
        y = values[j]
        v = vectors[j, :12] if abs(y) <= 1.0 else vectors[j, 12:]
        top = v[0]
        for i in range(1, v.shape[0]):
            if abs(v[i]) > abs(top):
                top = v[i]
        for a in range(4):
            for c in range(3):
                w[a, c] = (v[3 * a + c] / top).real
        q3 = 2.0 * math.atan(y.real) + delta
        q4, q5 = _ratio_angles(w)
        trig3[0], trig3[1], trig3[2] = 1.0, math.cos(q3), math.sin(q3)
        c4, s4, c5, s5 = math.cos(q4), math.sin(q4), math.cos(q5), math.sin(q5)
        t4 = (1.0, c4, s4)
        t5 = (1.0, c5, s5)
        for i4 in range(3):
            for i5 in range(3):
                trig45[3 * i4 + i5] = t4[i4] * t5[i5]
        for n in range(14):
            s = 0.0
            for i in range(3):
                for c in range(9):
                    s += trig3[i] * left[i, n, c] * trig45[c]
            lhs[n] = s - q_right[n, 0]
        # Least squares through the SVD: terms = V S^-1 U^T rhs.
        for c in range(8):
            s = 0.0
            for n in range(14):
                s += u[n, c] * lhs[n]
            proj[c] = s / max(sigma[c], 1e-300)
        terms = np.zeros(8)
        for k in range(8):
            for c in range(8):
                terms[k] += vt[c, k] * proj[c]
        q[col, 0] = math.atan2(terms[5], terms[2])
        q[col, 1] = math.atan2(terms[1], terms[0])
        q[col, 2], q[col, 3], q[col, 4] = q3, q4, q5
        q[col, 5] = _last_angle(g, g_inv, t, q[col])
        finite = True
        for i in range(6):
            finite = finite and math.isfinite(q[col, i])
        if finite:
            ok[col] = True
        else:
            q[col] = 0.0
    return False


# -- polishing and distinct solutions ------------------------------------------------------


@njit(cache=True, error_model="numpy")
def _pose_and_jacobian(g: FloatArray, q: FloatArray, frame: FloatArray, jac: FloatArray) -> None:
    """Tool pose ``frame (4, 4)`` and geometric Jacobian ``jac (6, 6)`` (rows ``[v; w]``)
    at ``q (6,)`` (:func:`kinsim.ik.general_6r.elimination._pose_and_jacobian`)."""
    _copy(g[0], frame)
    tmp = np.empty((4, 4))
    o = np.empty((6, 3))
    for i in range(6):
        for r in range(3):
            jac[3 + r, i] = frame[r, 2]
            o[i, r] = frame[r, 3]
        _times_rz(frame, q[i], tmp)
        _mm(tmp, g[i + 1], frame)
    px, py, pz = frame[0, 3], frame[1, 3], frame[2, 3]
    for i in range(6):
        zx, zy, zz = jac[3, i], jac[4, i], jac[5, i]
        dx, dy, dz = px - o[i, 0], py - o[i, 1], pz - o[i, 2]
        jac[0, i] = zy * dz - zz * dy
        jac[1, i] = zz * dx - zx * dz
        jac[2, i] = zx * dy - zy * dx


@njit(cache=True, error_model="numpy")
def _newton(g: FloatArray, t: FloatArray, q: FloatArray) -> tuple[float, float]:
    """Damped Newton steps on ``q (6,)`` in place towards ``t`` until below
    :data:`~kinsim.ik.general_6r.elimination.NEWTON_STOP`: ``(position, rotation)`` errors
    (:func:`kinsim.ik.general_6r.elimination.newton`)."""
    frame = np.empty((4, 4))
    jac = np.empty((6, 6))
    e = np.empty(6)
    h = np.empty((6, 6))
    dq = np.empty(6)
    pos = rot = math.inf
    for step in range(NEWTON_STEPS + 1):
        _pose_and_jacobian(g, q, frame, jac)
        for r in range(3):
            e[r] = t[r, 3] - frame[r, 3]
        # R_t R^T, its skew part.
        rr = np.empty((3, 3))
        for a in range(3):
            for b in range(3):
                rr[a, b] = t[a, 0] * frame[b, 0] + t[a, 1] * frame[b, 1] + t[a, 2] * frame[b, 2]
        e[3] = 0.5 * (rr[2, 1] - rr[1, 2])
        e[4] = 0.5 * (rr[0, 2] - rr[2, 0])
        e[5] = 0.5 * (rr[1, 0] - rr[0, 1])
        pos = math.sqrt(e[0] * e[0] + e[1] * e[1] + e[2] * e[2])
        rot = math.sqrt(e[3] * e[3] + e[4] * e[4] + e[5] * e[5])
        if step == NEWTON_STEPS or (pos <= NEWTON_STOP and rot <= NEWTON_STOP):
            break
        damped_step(jac, e, NEWTON_DAMPING, h, dq)
        for i in range(6):
            q[i] += dq[i]
    return pos, rot


@njit(cache=True, error_model="numpy")
def _wrapped_gap(a: FloatArray, b: FloatArray) -> float:
    gap = 0.0
    for i in range(a.shape[0]):
        gap = max(gap, abs(wrapped(a[i] - b[i])))
    return gap


@njit(cache=True, error_model="numpy")
def polish(g: FloatArray, t: FloatArray, q: FloatArray, ok: np.ndarray) -> None:
    """The raw candidates ``q (16, 6)``, ``ok (16,)`` of target ``t`` (:func:`roots`)
    polished by Newton steps, those within :data:`ACCEPT_TOL` kept and distinct, ``ok``
    columns first."""
    for k in range(_N):
        if not ok[k]:
            continue
        pos, rot = _newton(g, t, q[k])
        finite = True
        for i in range(6):
            finite = finite and math.isfinite(q[k, i])
        ok[k] = pos <= ACCEPT_TOL and rot <= ACCEPT_TOL and finite
        if not ok[k]:
            q[k] = 0.0
    # Distinct: drop a column that repeats an earlier accepted one; then pack.
    keep = ok.copy()
    for k in range(_N):
        if not ok[k]:
            continue
        for j in range(k):
            if ok[j] and _wrapped_gap(q[k], q[j]) <= DUPLICATE_TOL:
                keep[k] = False
                break
    n = 0
    packed = np.zeros((_N, 6))
    for k in range(_N):
        if keep[k]:
            for i in range(6):
                packed[n, i] = q[k, i]
            n += 1
    _copy(packed, q)
    ok[:] = False
    ok[:n] = True


@njit(cache=True, error_model="numpy")
def complete_one(
    g: FloatArray,
    g_inv: FloatArray,
    left: FloatArray,
    shifted: FloatArray,
    basis: FloatArray,
    has_basis: bool,
    t: FloatArray,
    q: FloatArray,
    ok: np.ndarray,
) -> bool:
    """Every solution the elimination finds for ``t``, polished and distinct, ``ok``
    columns first, into ``q (16, 6)`` and ``ok (16,)``; True where degenerate
    (:func:`kinsim.ik.general_6r.elimination.complete`, one target): :func:`roots`, then
    :func:`polish`."""
    degenerate = roots(g, g_inv, left, shifted, basis, has_basis, t, q, ok)
    polish(g, t, q, ok)
    return degenerate


@njit(cache=True, error_model="numpy")
def complete_many(
    g: FloatArray,
    g_inv: FloatArray,
    left: FloatArray,
    shifted: FloatArray,
    basis: FloatArray,
    has_basis: np.ndarray,
    targets: FloatArray,
    q: FloatArray,
    ok: np.ndarray,
    degenerate: np.ndarray,
) -> None:
    """:func:`complete_one` for ``targets (M, 4, 4)`` of one arm (constants of leading
    size 1) or of one arm each (size ``M``), into ``q (M, 16, 6)``, ``ok``, ``degenerate``."""
    one = g.shape[0] == 1
    for m in range(targets.shape[0]):
        a = 0 if one else m
        degenerate[m] = complete_one(
            g[a], g_inv[a], left[a], shifted[a], basis[a], has_basis[a], targets[m], q[m], ok[m]
        )


# -- a reading of the chain ----------------------------------------------------------------


@njit(cache=True, error_model="numpy")
def _eye(out: FloatArray) -> FloatArray:
    for i in range(4):
        for j in range(4):
            out[i, j] = 1.0 if i == j else 0.0
    return out


@njit(cache=True, error_model="numpy")
def _reading(
    g: FloatArray,
    reverse: bool,
    shift: int,
    unit: float,
    target: FloatArray,
    gc: FloatArray,
    lc: FloatArray,
    sc: FloatArray,
    gi: FloatArray,
) -> FloatArray:
    """The problem of one target ``world_T_tool`` in a reading of the chain
    (:meth:`kinsim.ik.general_6r.solver.General6R.complete`): read from the tool (``reverse``)
    and from joint ``shift + 1`` (:func:`kinsim.ik.general_6r.solver.cycled`; constants ``g`` in
    units of ``unit``). Into ``gc (7, 4, 4)`` its constants, ``gi`` their inverses, and,
    where the left side depends on the target (shifts 1 to 3), into ``lc``, ``sc`` its
    left side (else they keep the arm's); returns its target."""
    t = _inverse(target, np.empty((4, 4))) if reverse else target.copy()
    for r in range(3):
        t[r, 3] /= unit
    if shift == 0:
        for k in range(7):
            _copy(g[k], gc[k])
        tc = t
    else:
        tmp = np.empty((4, 4))
        x = _mm(
            _mm(_inverse(g[0], tmp), t, np.empty((4, 4))), _inverse(g[6], np.empty((4, 4))), tmp
        )
        x_inv = _inverse(x, np.empty((4, 4)))
        _eye(gc[0])
        _eye(gc[6])
        for j in range(5):
            a = (shift + j) % 6
            _copy(x_inv if a == 5 else g[a + 1], gc[j + 1])
        tc = _inverse(g[shift], np.empty((4, 4)))
        # The left side (joints 3-5 of the reading) holds X^-1 for shifts 1 to 3.
        if shift < 4:
            constant_part(gc, lc, sc)
    for k in range(7):
        _inverse(gc[k], gi[k])
    return tc


@njit(cache=True, error_model="numpy")
def _unread(raw: FloatArray, ok: np.ndarray, reverse: bool, shift: int, q: FloatArray) -> None:
    """A reading's candidates ``raw (16, 6)``, ``ok (16,)`` (:func:`_reading`) into ``q``
    with the joints back in the arm's order, ``ok`` columns by increasing ``q3`` (``ok``
    reordered in place)."""
    for k in range(_N):
        for j in range(6):
            src = (j - shift) % 6
            x = raw[k, src]
            q[k, 5 - j if reverse else j] = x
    key = np.empty(_N)
    for k in range(_N):
        key[k] = (q[k, 2] + math.pi) % TWO_PI if ok[k] else math.inf
    order = _stable_order(key)
    sorted_q = np.empty((_N, 6))
    sorted_ok = np.empty(_N, dtype=np.bool_)
    for k in range(_N):
        sorted_ok[k] = ok[order[k]]
        for j in range(6):
            sorted_q[k, j] = q[order[k], j]
    _copy(sorted_q, q)
    for k in range(_N):
        ok[k] = sorted_ok[k]


# -- one pose of robot.ik ------------------------------------------------------------------


@njit(cache=True, error_model="numpy")
def finish(
    q: FloatArray,
    ok: np.ndarray,
    degenerate: bool,
    params: FloatArray,
    ends: FloatArray,
    limits: FloatArray,
    reach: float,
    condition: float,
    tolerances: tuple[float, float, float],
    target: FloatArray,
    ref: FloatArray,
    has_ref: bool,
    out: FloatArray,
) -> tuple[int, bool, int, int]:
    """One target ``target (4, 4)`` (``ref (6,)``) from its candidates ``q (16, 6)``,
    ``ok (16,)`` (:data:`CANDIDATES` of :func:`entry`) to the rows of
    :func:`kinsim.ik.solve.solve`, as :mod:`kinsim.ik.solve` computes them for a general
    6R arm: each candidate wrapped into the limits, verified by the arm's DH walk
    (``params``, ``ends``: :func:`kinsim.ik.numeric.solver.kernel_chain`) to
    ``tolerances[:2]`` [m], [rad], its Jacobian's condition tested (linear rows over
    ``reach``, singular below ``condition``); distinct rows within the limits first, then
    by distance to ``ref``.

    ``out (16, WIDTH)`` receives the rows (:data:`WIDTH`). Returns ``(code, singular,
    rows, within)``: code 0 done, 1 the target or ``ref`` is not valid input, 2 the
    general path must answer (a degenerate elimination, or a candidate within
    ``tolerances[2]`` that needs Newton polish)."""
    if not is_rigid(target, RIGID_TOLERANCE):
        return 1, False, 0, 0
    targets = target.reshape((1, 4, 4))
    for j in range(6):
        if not math.isfinite(ref[j]):
            return 1, False, 0, 0
    if degenerate:
        return 2, False, 0, 0
    raw = np.zeros((_N, WIDTH))
    verified = np.zeros(_N, dtype=np.bool_)
    qk = np.empty((1, 1, 6))
    pos = np.empty((1, 1))
    rot = np.empty((1, 1))
    jac = np.empty((6, 6))
    axes = np.empty((6, 6))
    singular = False
    for k in range(_N):
        if not ok[k]:
            continue
        within = True
        for j in range(6):
            lo, hi = limits[j, 0], limits[j, 1]
            x = wrap_joint(q[k, j], lo, hi, True, ref[j], has_ref)
            qk[0, 0, j] = x
            within = within and lo <= x <= hi
        errors_of(params, ends, targets, qk, pos, rot, 0, jac, axes)
        p, r = pos[0, 0], rot[0, 0]
        if not (p <= tolerances[0] and r <= tolerances[1]):
            if p <= tolerances[2] and r <= tolerances[2]:
                return 2, False, 0, 0
            continue
        verified[k] = True
        for j in range(6):
            raw[k, j] = qk[0, 0, j]
        raw[k, 6], raw[k, 7], raw[k, 8] = p, r, k
        raw[k, 9] = 1.0 if within else 0.0
        for i in range(3):
            for j in range(6):
                jac[i, j] /= reach
        # Once singular, no further test can change it; a Jacobian proven well
        # conditioned needs no SVD.
        if not singular and not _proves_conditioned(jac, condition):
            singular = cond(jac) > 1.0 / condition
    # Within the limits first, then nearest to ref (stable: ties keep the column order).
    order = np.empty(_N, dtype=np.int64)
    key = np.empty(_N)
    outside = np.empty(_N, dtype=np.bool_)
    n = 0
    for k in range(_N):
        if not verified[k]:
            continue
        dist = 0.0
        if has_ref:
            for j in range(6):
                dist += (raw[k, j] - ref[j]) ** 2
        kk, ko = math.sqrt(dist), raw[k, 9] == 0.0
        i = n
        while i > 0 and (outside[i - 1] > ko or (outside[i - 1] == ko and key[i - 1] > kk)):
            key[i], order[i], outside[i] = key[i - 1], order[i - 1], outside[i - 1]
            i -= 1
        key[i], order[i], outside[i] = kk, k, ko
        n += 1
    rows = 0
    inside = 0
    for i in range(n):
        k = order[i]
        if is_duplicate(raw[k], out, rows, 6, -1):  # every joint revolute
            continue
        for j in range(WIDTH):
            out[rows, j] = raw[k, j]
        inside += 1 if raw[k, 9] > 0 else 0
        rows += 1
    return 0, singular, rows, inside


# -- the arm packed in one array, one entry point ------------------------------------------

# Offsets into the packed arm (:func:`pack`): the reading's constants, its left side and
# shifted left sides, the deflation basis, the arm's DH walk (params, ends) and limits,
# then the scalars.
_G, _LEFT, _SHIFTED, _BASIS = 0, 112, 490, 1624
_PARAMS, _ENDS, _LIMITS, _SCALARS = 2200, 2230, 2262, 2274
(_HAS_BASIS, _REVERSE, _SHIFT, _UNIT, _REACH, _CONDITION, _POS_TOL, _ROT_TOL, _POLISH) = range(9)
PACKED = _SCALARS + 9
"""Length of a packed arm."""
SOLVE, CANDIDATES, PREPARE, RECOVERS = 0, 1, 2, 3
"""What :func:`entry` does (its ``mode``)."""


def pack(
    g: FloatArray,
    params: FloatArray,
    ends: FloatArray,
    limits: FloatArray,
    reverse: bool,
    shift: int,
    unit: float,
    reach: float,
    condition: float,
    tolerances: tuple[float, float, float],
) -> FloatArray:
    """One arm, one reading, as one array for :func:`entry` (its left side and deflation
    basis still to be made: mode :data:`PREPARE`). ``g (7, 4, 4)`` the reading's constants
    in units of ``unit``; ``params``, ``ends``, ``limits`` the arm's DH walk
    (:func:`kinsim.ik.numeric.solver.kernel_chain`); ``reach`` [m] scales the Jacobian's linear
    rows for the singularity test (singular below ``condition``); ``tolerances`` the
    verification's position [m] and rotation [rad] and the polish threshold."""
    out = np.zeros(PACKED)
    out[_G:_LEFT] = g.reshape(-1)
    out[_PARAMS:_ENDS] = params.reshape(-1)
    out[_ENDS:_LIMITS] = ends.reshape(-1)
    out[_LIMITS:_SCALARS] = limits.reshape(-1)
    s = out[_SCALARS:]
    s[_REVERSE], s[_SHIFT], s[_UNIT], s[_REACH] = float(reverse), float(shift), unit, reach
    s[_CONDITION], s[_POS_TOL], s[_ROT_TOL], s[_POLISH] = condition, *tolerances
    return out


@njit(cache=True, error_model="numpy", nogil=True)
def entry(
    mode: int, arm: FloatArray, target: FloatArray, ref: FloatArray, has_ref: bool, out: FloatArray
) -> tuple[int, bool, int, int]:
    """Every use of a packed arm ``arm`` (:func:`pack`) in one compiled entry point (one to
    load from numba's cache on a process's first IK):

    * :data:`SOLVE`: ``robot.ik`` of ``target (4, 4)`` (``ref (6,)``): :func:`finish`'s
      rows into ``out (16, WIDTH)`` and its ``(code, singular, rows, within)``;
    * :data:`CANDIDATES`: the reading's candidates (:func:`_reading`, :func:`roots`,
      :func:`polish`, :func:`_unread`): ``q`` into
      ``out[:, :6]``, ``ok`` into ``out[:, 6]``; ``(code, False, ok columns, 0)``, code 0,
      or 1 where the target is not a rigid transform or the elimination degenerates;
    * :data:`PREPARE`: the left side and the deflation basis of the reading's constants
      (:func:`constant_part`, :func:`basis_of`),
      written into ``arm`` (once per arm; ``target`` unused); code 0;
    * :data:`RECOVERS`: whether the configuration ``ref`` is among the candidates of its
      pose (the arm's DH walk, :func:`kinsim.ik.numeric.lm.walk`; ``target`` unused) within
      1e-6 rad: code 0, else 1 (or degenerate)."""
    s = arm[_SCALARS:]
    g = arm[_G:_LEFT].reshape((7, 4, 4))
    left = arm[_LEFT:_SHIFTED].reshape((3, 14, 9))
    shifted = arm[_SHIFTED:_BASIS].reshape((3, 3, 14, 9))
    basis = arm[_BASIS:_PARAMS].reshape((24, 24))
    reverse, shift, unit = s[_REVERSE] > 0.5, int(s[_SHIFT]), s[_UNIT]
    if mode == PREPARE:
        gc = g.copy()
        if shift:
            # The reading's joints 3-5 at any target (X^-1 stands in for the target's
            # part: only shifts 1 to 3 place it there, and they get no basis).
            for j in range(5):
                a = (shift + j) % 6
                if a == 5:
                    _eye(gc[j + 1])
                else:
                    _copy(g[a + 1], gc[j + 1])
        constant_part(gc, left, shifted)
        clean = basis_of(left, basis)
        s[_HAS_BASIS] = 1.0 if clean and not 1 <= shift <= 3 else 0.0
        return 0, False, 0, 0
    q = np.empty((_N, 6))
    ok = np.empty(_N, dtype=np.bool_)
    has_basis = s[_HAS_BASIS] > 0.5
    params = arm[_PARAMS:_ENDS].reshape((6, 5))
    ends = arm[_ENDS:_LIMITS].reshape((2, 4, 4))
    if mode == RECOVERS:
        pose = walk(params, ends, ref, np.empty((6, 6)), np.empty((6, 6)))
        t = np.zeros((4, 4))
        for i in range(3):
            t[i, 0], t[i, 1], t[i, 2], t[i, 3] = (
                pose[3 * i],
                pose[3 * i + 1],
                pose[3 * i + 2],
                pose[9 + i],
            )
        t[3, 3] = 1.0
    elif is_rigid(target, RIGID_TOLERANCE):
        t = target
    else:
        return 1, False, 0, 0
    # The steps called from here, not nested (see the module's docstring); the reading
    # of shifts 1 to 3 writes a left side of its own (into copies), the others keep the
    # arm's.
    gc, gi = np.empty((7, 4, 4)), np.empty((7, 4, 4))
    fixed = shift == 0 or shift >= 4
    lc, sc = (left, shifted) if fixed else (left.copy(), shifted.copy())
    tc = _reading(g, reverse, shift, unit, t, gc, lc, sc, gi)
    raw = np.empty((_N, 6))
    degenerate = roots(gc, gi, lc, sc, basis, has_basis and fixed, tc, raw, ok)
    polish(gc, tc, raw, ok)
    _unread(raw, ok, reverse, shift, q)
    if mode == RECOVERS:
        if degenerate:
            return 1, False, 0, 0
        for k in range(_N):
            if ok[k] and _wrapped_gap(q[k], ref) <= 1e-6:
                return 0, False, 0, 0
        return 1, False, 0, 0
    if mode == CANDIDATES:
        n = 0
        for k in range(_N):
            for j in range(6):
                out[k, j] = q[k, j]
            out[k, 6] = 1.0 if ok[k] else 0.0
            n += 1 if ok[k] else 0
        return (1 if degenerate else 0), False, n, 0
    limits = arm[_LIMITS:_SCALARS].reshape((6, 2))
    tolerances = (s[_POS_TOL], s[_ROT_TOL], s[_POLISH])
    return finish(
        q,
        ok,
        degenerate,
        params,
        ends,
        limits,
        s[_REACH],
        s[_CONDITION],
        tolerances,
        target,
        ref,
        has_ref,
        out,
    )
