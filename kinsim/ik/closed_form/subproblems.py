"""The Paden-Kahan subproblems and the 3-vector algebra under them, compiled (numba).

Vectors are tuples ``(x, y, z)`` and 3x3 matrices tuples of three row tuples: numba keeps
tuples in registers, so a kernel built from these functions allocates nothing, and a
single pose costs about a microsecond instead of the tens that small heap arrays cost.

Each subproblem returns its (up to two) solutions and how many are exact; one with no
exact solution returns the least-squares one and count 0, so that the caller's FK
verification, not the subproblem, decides what is a solution. ``rot(k, t)`` is the
rotation by ``t`` about the unit vector ``k`` (right hand).

* SP1: ``rot(k, t) p1 = p2``;
* SP2: ``rot(k1, t1) p1 = rot(k2, t2) p2``;
* SP3: ``|rot(k, t) p1 - p2| = d``;
* SP4: ``h . rot(k, t) p = d``.

The formulas follow Paden (1985) and Elias & Wen, "IK-Geo" (2022), written out here.
"""

from __future__ import annotations

import math

from kinsim.model.jit import njit
from kinsim.model.transforms import FloatArray

Vec = tuple[float, float, float]
Mat = tuple[Vec, Vec, Vec]
Angle = tuple[float, float, float]
"""An angle with its cosine and sine: ``(t, cos t, sin t)`` (rotations need no trig)."""

TANGENT = 1e-12
"""A discriminant within this (relative) of zero is a tangent: one double root [-]."""

EYE: Mat = ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))


@njit(cache=True, error_model="numpy")
def row(a: FloatArray, i: int) -> Vec:
    """Row ``i`` of an ``(n, 3)`` array as a vector."""
    return (a[i, 0], a[i, 1], a[i, 2])


@njit(cache=True, error_model="numpy")
def mat(a: FloatArray) -> Mat:
    """The top-left 3x3 block of an array as a matrix."""
    return (
        (a[0, 0], a[0, 1], a[0, 2]),
        (a[1, 0], a[1, 1], a[1, 2]),
        (a[2, 0], a[2, 1], a[2, 2]),
    )


@njit(cache=True, error_model="numpy")
def add(a: Vec, b: Vec) -> Vec:
    """``a + b``."""
    return (a[0] + b[0], a[1] + b[1], a[2] + b[2])


@njit(cache=True, error_model="numpy")
def sub(a: Vec, b: Vec) -> Vec:
    """``a - b``."""
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


@njit(cache=True, error_model="numpy")
def scale(s: float, a: Vec) -> Vec:
    """``s a``."""
    return (s * a[0], s * a[1], s * a[2])


@njit(cache=True, error_model="numpy")
def dot(a: Vec, b: Vec) -> float:
    """``a . b``."""
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


@njit(cache=True, error_model="numpy")
def cross(a: Vec, b: Vec) -> Vec:
    """``a x b``."""
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


@njit(cache=True, error_model="numpy")
def mv(a: Mat, v: Vec) -> Vec:
    """``a v``."""
    return (dot(a[0], v), dot(a[1], v), dot(a[2], v))


@njit(cache=True, error_model="numpy")
def mtv(a: Mat, v: Vec) -> Vec:
    """``a^T v``."""
    return (
        a[0][0] * v[0] + a[1][0] * v[1] + a[2][0] * v[2],
        a[0][1] * v[0] + a[1][1] * v[1] + a[2][1] * v[2],
        a[0][2] * v[0] + a[1][2] * v[1] + a[2][2] * v[2],
    )


@njit(cache=True, error_model="numpy")
def transpose(a: Mat) -> Mat:
    """``a^T``."""
    return (
        (a[0][0], a[1][0], a[2][0]),
        (a[0][1], a[1][1], a[2][1]),
        (a[0][2], a[1][2], a[2][2]),
    )


@njit(cache=True, error_model="numpy")
def mm(a: Mat, b: Mat) -> Mat:
    """``a b``."""
    bt = transpose(b)
    return (
        (dot(a[0], bt[0]), dot(a[0], bt[1]), dot(a[0], bt[2])),
        (dot(a[1], bt[0]), dot(a[1], bt[1]), dot(a[1], bt[2])),
        (dot(a[2], bt[0]), dot(a[2], bt[1]), dot(a[2], bt[2])),
    )


@njit(cache=True, error_model="numpy")
def rot_cs(k: Vec, c: float, s: float) -> Mat:
    """The rotation about the unit vector ``k`` by the angle of cosine ``c`` and sine ``s``
    (Rodrigues)."""
    v = 1.0 - c
    x, y, z = k
    return (
        (c + x * x * v, x * y * v - z * s, x * z * v + y * s),
        (y * x * v + z * s, c + y * y * v, y * z * v - x * s),
        (z * x * v - y * s, z * y * v + x * s, c + z * z * v),
    )


@njit(cache=True, error_model="numpy")
def rot(k: Vec, t: float) -> Mat:
    """The rotation matrix ``rot(k, t)``."""
    return rot_cs(k, math.cos(t), math.sin(t))


@njit(cache=True, error_model="numpy")
def angle(c: float, s: float) -> Angle:
    """The angle of direction ``(c, s)`` (any length) as ``(t, cos t, sin t)``."""
    r = math.sqrt(c * c + s * s)
    return math.atan2(s, c), c / r, s / r


@njit(cache=True, error_model="numpy")
def of(t: float) -> Angle:
    """The angle ``t`` as ``(t, cos t, sin t)``."""
    return t, math.cos(t), math.sin(t)


@njit(cache=True, error_model="numpy")
def neg(a: Angle) -> Angle:
    """``-a``."""
    return -a[0], a[1], -a[2]


@njit(cache=True, error_model="numpy")
def rot_a(k: Vec, a: Angle) -> Mat:
    """``rot(k, a)`` for an angle triple."""
    return rot_cs(k, a[1], a[2])


@njit(cache=True, error_model="numpy")
def sp1(p1: Vec, p2: Vec, k: Vec, fallback: float) -> tuple[Angle, bool]:
    """``t`` with ``rot(k, t) p1 = p2`` (least squares); ``(fallback, False)`` when ``p1``
    lies on the axis (every ``t`` will do: a singularity)."""
    kp1 = dot(k, p1)
    kp2 = dot(k, p2)
    x = dot(p1, p2) - kp1 * kp2
    y = dot(k, cross(p1, p2))
    n1 = dot(p1, p1) - kp1 * kp1
    if n1 <= 1e-24 * max(dot(p1, p1), 1e-300) or (x == 0.0 and y == 0.0):
        return of(fallback), False
    return angle(x, y), True


@njit(cache=True, error_model="numpy")
def sp4(h: Vec, p: Vec, k: Vec, d: float) -> tuple[Angle, Angle, int]:
    """``t`` with ``h . rot(k, t) p = d``: two roots and how many are exact (2, 1 at a
    tangent, 0: the least-squares root twice)."""
    kp = dot(k, p)
    kh = dot(k, h)
    a = dot(h, cross(k, p))
    b = dot(h, p) - kp * kh
    c = d - kp * kh
    r = math.sqrt(a * a + b * b)
    if r <= 1e-300:
        zero = of(0.0)
        return zero, zero, 0
    phi = math.atan2(a, b)
    cp, sp = b / r, a / r
    ratio = c / r
    if abs(abs(ratio) - 1.0) <= TANGENT or abs(ratio) > 1.0:
        t = (phi, cp, sp) if ratio > 0 else (phi + math.pi, -cp, -sp)
        return t, t, 1 if abs(abs(ratio) - 1.0) <= TANGENT else 0
    e = math.acos(ratio)
    ce, se = ratio, math.sqrt(1.0 - ratio * ratio)
    return (
        (phi + e, cp * ce - sp * se, sp * ce + cp * se),
        (phi - e, cp * ce + sp * se, sp * ce - cp * se),
        2,
    )


@njit(cache=True, error_model="numpy")
def sp3(p1: Vec, p2: Vec, k: Vec, d: float) -> tuple[Angle, Angle, int]:
    """``t`` with ``|rot(k, t) p1 - p2| = d`` (see :func:`sp4`)."""
    return sp4(p2, p1, k, 0.5 * (dot(p1, p1) + dot(p2, p2) - d * d))


@njit(cache=True, error_model="numpy")
def sp2(
    p1: Vec, p2: Vec, k1: Vec, k2: Vec, fallback: float
) -> tuple[Angle, Angle, Angle, Angle, int, bool]:
    """``(t1, t2)`` with ``rot(k1, t1) p1 = rot(k2, t2) p2``: two pairs, how many are
    exact, and whether an angle was free. The common vector ``v`` lies on both cones:
    ``k1 . v = k1 . p1``, ``k2 . v = k2 . p2``, ``|v| = |p1|``; ``v = a k1 + b k2 +
    g (k1 x k2)``. When ``p1`` lies on ``k1`` (or ``p2`` on ``k2``) that angle is free
    (a singularity): it takes ``fallback``. (The caller writes ``rot(k1, t1)^T``: the
    first angle is ``-t1``.)"""
    k12 = dot(k1, k2)
    n = cross(k1, k2)
    nn = dot(n, n)
    if nn <= 1e-24:
        zero = of(0.0)
        return zero, zero, zero, zero, 0, False
    a1 = dot(k1, p1)
    b2 = dot(k2, p2)
    alpha = (a1 - k12 * b2) / nn
    beta = (b2 - k12 * a1) / nn
    # |v|^2 = |p1|^2 fixes g; |p1| and |p2| agree for an exact solution: use their mean.
    r2 = 0.5 * (dot(p1, p1) + dot(p2, p2))
    g2 = (r2 - alpha * alpha - beta * beta - 2.0 * alpha * beta * k12) / nn
    tol = TANGENT * max(r2, 1e-300) / nn
    exact = 2
    if g2 < -tol:
        g2, exact = 0.0, 0
    elif abs(g2) <= tol:
        g2, exact = 0.0, 1
    g = math.sqrt(max(g2, 0.0))
    base = add(scale(alpha, k1), scale(beta, k2))
    va = add(base, scale(g, n))
    vb = sub(base, scale(g, n))
    t1a, ok1a = sp1(p1, va, k1, fallback)
    t2a, ok2a = sp1(p2, va, k2, fallback)
    t1b, ok1b = sp1(p1, vb, k1, fallback)
    t2b, ok2b = sp1(p2, vb, k2, fallback)
    free = not (ok1a and ok2a and ok1b and ok2b)
    return t1a, t2a, t1b, t2b, exact, free
