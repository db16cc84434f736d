"""LAPACK's ``dgeev`` (eigenvalues and right eigenvectors of a real matrix) for compiled
code.

numba's ``np.linalg.eig`` refuses a real matrix with complex eigenvalues (its result type
cannot depend on the values), and its complex ``eig`` costs three times the real one. The
general 6R elimination (:mod:`kinsim.ik.general_6r_kernel`) needs the real one: its
companion matrix has complex eigenvalues by nature. The routine is SciPy's (the LAPACK
that numba's own ``np.linalg`` calls), registered once under :data:`SYMBOL` so that the
compiled callers can be cached: they name the symbol, not an address.
"""

from __future__ import annotations

import llvmlite.binding as llvm  # type: ignore[import-untyped]
import numpy as np
from numba import njit, types
from numba.extending import get_cython_function_address

from kinsim.model.transforms import FloatArray

SYMBOL = "kinsim_lapack_dgeev"
llvm.add_symbol(SYMBOL, get_cython_function_address("scipy.linalg.cython_lapack", "dgeev"))

_INT = types.CPointer(types.int32)  # type: ignore[no-untyped-call]
_CHAR = types.CPointer(types.int8)  # type: ignore[no-untyped-call]
_REAL = types.CPointer(types.float64)  # type: ignore[no-untyped-call]
_dgeev = types.ExternalFunction(
    SYMBOL,
    types.void(
        _CHAR, _CHAR, _INT, _REAL, _INT, _REAL, _REAL, _REAL, _INT, _REAL, _INT, _REAL, _INT, _INT
    ),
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
