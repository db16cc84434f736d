"""LAPACK's ``dgeev`` (eigenvalues and right eigenvectors of a real matrix), ``dgesdd``
(SVD) and ``dgesv`` (linear solve) for compiled code.

numba's ``np.linalg.eig`` refuses a real matrix with complex eigenvalues (its result type
cannot depend on the values), and its complex ``eig`` costs three times the real one. The
general 6R elimination (:mod:`kinsim.ik.general_6r.kernel`) needs the real one: its
companion matrix has complex eigenvalues by nature. Its SVDs and solves are the calls
numba's ``np.linalg.svd``, ``cond`` and ``solve`` make (same routines, same workspace,
same layouts: the same numbers), without what those compile around them: on an empty
numba cache ``np.linalg.solve`` alone took ~5 s to compile (its shape checks format
their error messages). The routines are SciPy's (the LAPACK that numba's own
``np.linalg`` calls), registered once under their ``kinsim_lapack_*`` symbols so that the
compiled callers can be cached: they name the symbol, not an address.
"""

from __future__ import annotations

import llvmlite.binding as llvm  # type: ignore[import-untyped]
import numpy as np
from numba import njit, types
from numba.extending import get_cython_function_address

from kinsim.model.jit import load_blas
from kinsim.model.transforms import FloatArray

SYMBOL = "kinsim_lapack_dgeev"
load_blas()  # cython_lapack alone, not all of scipy.linalg (see load_blas)
for _name in ("dgeev", "dgesdd", "dgesv"):
    llvm.add_symbol(
        f"kinsim_lapack_{_name}",
        get_cython_function_address("scipy.linalg.cython_lapack", _name),
    )

_INT = types.CPointer(types.int32)  # type: ignore[no-untyped-call]
_CHAR = types.CPointer(types.int8)  # type: ignore[no-untyped-call]
_REAL = types.CPointer(types.float64)  # type: ignore[no-untyped-call]
_dgeev = types.ExternalFunction(
    SYMBOL,
    types.void(
        _CHAR, _CHAR, _INT, _REAL, _INT, _REAL, _REAL, _REAL, _INT, _REAL, _INT, _REAL, _INT, _INT
    ),
)
_dgesdd = types.ExternalFunction(
    "kinsim_lapack_dgesdd",
    types.void(
        _CHAR, _INT, _INT, _REAL, _INT, _REAL, _REAL, _INT, _REAL, _INT, _REAL, _INT, _INT, _INT
    ),
)
_dgesv = types.ExternalFunction(
    "kinsim_lapack_dgesv", types.void(_INT, _INT, _REAL, _INT, _INT, _REAL, _INT, _INT)
)


@njit(cache=True, error_model="numpy")
def eig(a_t: FloatArray, wr: FloatArray, wi: FloatArray, vr_t: FloatArray) -> int:
    """Eigenvalues ``wr + i wi`` and right eigenvectors of ``A (n, n)``, given as its
    transpose ``a_t`` (C order: the memory of ``A`` in LAPACK's column order; overwritten).

    ``vr_t[j]`` receives the eigenvector of eigenvalue ``j`` as LAPACK gives it: for a
    complex pair (``wi[j] > 0``) ``vr_t[j] + i vr_t[j + 1]`` is that of ``j`` and its
    conjugate that of ``j + 1``. Returns LAPACK's ``info`` (0: done)."""
    n = a_t.shape[0]
    ints = np.empty(3, dtype=np.int32)
    ints[0], ints[1] = n, 8 * n
    jobs = np.empty(2, dtype=np.int8)
    jobs[0], jobs[1] = ord("N"), ord("V")
    work = np.empty(8 * n)
    dims = ints[0:]
    _dgeev(  # type: ignore[call-overload]
        jobs[0:].ctypes,
        jobs[1:].ctypes,
        dims.ctypes,
        a_t.ctypes,
        dims.ctypes,
        wr.ctypes,
        wi.ctypes,
        vr_t.ctypes,
        dims.ctypes,
        vr_t.ctypes,
        dims.ctypes,
        work.ctypes,
        ints[1:].ctypes,
        ints[2:].ctypes,
    )
    return int(ints[2])


@njit(cache=True, error_model="numpy")
def _fortran(a: FloatArray) -> FloatArray:
    """``a (m, n)`` in LAPACK's column order: the C array ``a.T`` (a copy)."""
    out = np.empty((a.shape[1], a.shape[0]))
    for i in range(a.shape[0]):
        for j in range(a.shape[1]):
            out[j, i] = a[i, j]
    return out


@njit(cache=True, error_model="numpy")
def _finite(a: FloatArray) -> bool:
    for i in range(a.shape[0]):
        for j in range(a.shape[1]):
            if not np.isfinite(a[i, j]):
                return False
    return True


@njit(cache=True, error_model="numpy")
def _gesdd(jobz: str, a_t: FloatArray, s: FloatArray, u_t: FloatArray, vt_t: FloatArray) -> int:
    """``dgesdd`` of ``A (m, n)`` given as ``a_t`` (:func:`_fortran`; overwritten), its
    optimal workspace queried first (as numba's ``numba_ez_gesdd``). Returns ``info``."""
    n, m = a_t.shape
    ints = np.empty(6, dtype=np.int32)
    ints[0], ints[1], ints[2], ints[3] = m, n, u_t.shape[1], vt_t.shape[1]
    ints[4] = -1
    job = np.empty(1, dtype=np.int8)
    job[0] = ord(jobz)
    query = np.empty(1)
    iwork = np.empty(8 * min(m, n), dtype=np.int32)
    for lwork in (-1, 0):
        work = query
        if lwork == 0:
            ints[4] = int(query[0])
            work = np.empty(ints[4])
        _dgesdd(  # type: ignore[call-overload]
            job.ctypes,
            ints[0:].ctypes,
            ints[1:].ctypes,
            a_t.ctypes,
            ints[0:].ctypes,
            s.ctypes,
            u_t.ctypes,
            ints[2:].ctypes,
            vt_t.ctypes,
            ints[3:].ctypes,
            work.ctypes,
            ints[4:].ctypes,
            iwork.ctypes,
            ints[5:].ctypes,
        )
        if ints[5] != 0:
            break
    return int(ints[5])


@njit(cache=True, error_model="numpy")
def svd(a: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray, int]:
    """``np.linalg.svd(a)`` (full matrices) of ``a (m, n)``: ``(u, s, vt, info)``, info 0
    done (else the factors are not to be used; a matrix with a NaN or an infinity is not
    factored, info -1)."""
    m, n = a.shape
    u_t = np.empty((m, m))
    vt_t = np.empty((n, n))
    s = np.empty(min(m, n))
    info = _gesdd("A", _fortran(a), s, u_t, vt_t) if _finite(a) else -1
    return u_t.T, s, vt_t.T, info


@njit(cache=True, error_model="numpy")
def cond(a: FloatArray) -> float:
    """``np.linalg.cond(a)``: the largest over the smallest singular value (inf where
    not finite, or where ``a`` holds a NaN or an infinity)."""
    s = np.empty(min(a.shape[0], a.shape[1]))
    unused = np.empty((1, 1))
    if not _finite(a) or _gesdd("N", _fortran(a), s, unused, unused) != 0:
        return np.inf
    r = s[0] / s[-1]
    return np.inf if np.isnan(r) else r


@njit(cache=True, error_model="numpy")
def solve(a: FloatArray, b: FloatArray) -> tuple[FloatArray, int]:
    """``np.linalg.solve(a, b)`` of ``a (n, n)``, ``b (n, k)`` by ``dgesv``: ``(x, info)``,
    info 0 done (> 0: ``a`` singular; -1: a NaN or an infinity in ``a``)."""
    n, k = b.shape
    x_t = _fortran(b)
    if not _finite(a):
        return x_t.T, -1
    a_t = _fortran(a)
    ints = np.empty(4, dtype=np.int32)
    ints[0], ints[1] = n, k
    ipiv = np.empty(n, dtype=np.int32)
    _dgesv(  # type: ignore[call-overload]
        ints[0:].ctypes,
        ints[1:].ctypes,
        a_t.ctypes,
        ints[0:].ctypes,
        ipiv.ctypes,
        x_t.ctypes,
        ints[0:].ctypes,
        ints[3:].ctypes,
    )
    return x_t.T, int(ints[3])
