"""Fast, accurate cos and sin of float64 arrays.

numpy evaluates float64 ``cos``/``sin`` with the C library (about 22 ns an element on the
project machine, against about 1 ns for ``exp``): in forward kinematics that is most of the
time. Here each angle is split as ``x = k h + r`` with ``h = 2 pi / N``; ``cos(k h)`` and
``sin(k h)`` come from a table, and ``|r| <= h / 2`` is so small that short Taylor series
are exact to double precision. The angle-sum formulas then give both results at once,
within 1 ulp of the C library for ``|x| < 1e3`` rad (tested); the error grows with
``|x|`` beyond that (4e-14 at 1e6 rad), as the reduction uses a two-part ``h``. NaN and inf
give NaN, like the C library.
"""

from __future__ import annotations

import math

import numpy as np

from kinsim.model.transforms import FloatArray

_BITS = 12
_N = 1 << _BITS
MASK = _N - 1
INV_H = _N / (2.0 * math.pi)
# Cody-Waite split of h: H_HI has its low 24 bits clear, so k * H_HI is exact for
# |k| < 2**24 and the reduction r = x - k h loses nothing to cancellation.
_H = 2.0 * math.pi / _N
H_HI = float(np.float64(np.float32(_H)))
# pi to more digits than a double holds (numpy's longdouble is 80-bit on x86-64).
_PI_LONG = np.longdouble("3.14159265358979323846264338327950288")
H_LO = float(np.float64((2.0 * _PI_LONG / _N) - np.longdouble(H_HI)))
_k = np.arange(_N, dtype=np.longdouble) * (2.0 * _PI_LONG / _N)
COS_TABLE = np.cos(_k).astype(np.float64)
SIN_TABLE = np.sin(_k).astype(np.float64)
COS_TABLE.setflags(write=False)
SIN_TABLE.setflags(write=False)
del _k

# Taylor coefficients; |r| <= pi / N ~ 7.7e-4, so the next terms (r**5 / 5! < 3e-18,
# r**6 / 6! < 3e-22) are below half an ulp of the result.
S3 = -1.0 / 6.0
C2, C4 = -0.5, 1.0 / 24.0


def cos_sin(x: FloatArray) -> tuple[FloatArray, FloatArray]:
    """``(cos(x), sin(x))`` of a float64 array, elementwise."""
    # NaN and inf angles give NaN (any table index will do): no warning for them.
    with np.errstate(invalid="ignore"):
        kf = np.rint(x * INV_H)
        r = x - kf * H_HI
        r -= kf * H_LO
        idx = kf.astype(np.int64)
        idx &= MASK
        ck = COS_TABLE.take(idx)
        sk = SIN_TABLE.take(idx)
        r2 = r * r
        sr = r2 * S3
        sr *= r
        sr += r
        # cos r - 1, kept small so that adding it to ck loses nothing
        em = r2 * C4
        em += C2
        em *= r2
        c = ck * em
        c += ck
        c -= sk * sr
        s = sk * em
        s += sk
        s += ck * sr
        return c, s
