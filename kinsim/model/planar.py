"""Planar two-link geometry shared by the closed chains (the lecture's IK steps).

Vectorised over a batch; unreachable inputs give masks, never NaN or an exception.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from kinsim.errors import ParameterError
from kinsim.model.transforms import FloatArray

COS_TOL = 1e-12
"""A cosine beyond +-1 by less than this is an assembly boundary, not a failure [-]."""


def two_link(
    x: FloatArray, y: FloatArray, l1: float, l2: float
) -> tuple[FloatArray, FloatArray, np.ndarray]:
    """Both branches of a two-link arm reaching ``(x, y)`` from the origin.

    Returns:
        ``(M, 2)`` first-link absolute angles, ``(M, 2)`` elbow angles (relative, branch
        ``+`` then ``-``) [rad], ``(M,)`` reachable mask.
    """
    r2 = x * x + y * y
    c = (r2 - l1 * l1 - l2 * l2) / (2.0 * l1 * l2)
    ok = (np.abs(c) <= 1.0 + COS_TOL) & (r2 > 0.0)
    delta = np.arccos(np.clip(c, -1.0, 1.0))
    elbow = np.stack([delta, -delta], axis=-1)
    first = np.arctan2(y, x)[:, None] - np.arctan2(l2 * np.sin(elbow), l1 + l2 * np.cos(elbow))
    return first, elbow, ok


def circles(p: FloatArray, rp: float, q: FloatArray, rq: float) -> tuple[FloatArray, np.ndarray]:
    """Angles (about ``p``) of the intersections of circle(p, rp) and circle(q, rq).

    Returns:
        ``(M, 2)`` absolute angles [rad] (``+``: left of ``p -> q``, then ``-``), ``(M,)`` ok.
    """
    v = q - p
    rho = np.hypot(v[:, 0], v[:, 1])
    safe = np.where(rho > 0.0, rho, 1.0)
    c = (rho * rho + rp * rp - rq * rq) / (2.0 * safe * rp)
    ok = (np.abs(c) <= 1.0 + COS_TOL) & (rho > 0.0)
    eps = np.arccos(np.clip(c, -1.0, 1.0))
    base = np.arctan2(v[:, 1], v[:, 0])
    return np.stack([base + eps, base - eps], axis=-1), ok


def unit(angle: FloatArray) -> FloatArray:
    """Unit vectors ``(..., 2)`` at angles [rad]."""
    return np.stack([np.cos(angle), np.sin(angle)], axis=-1)


def vector(values: ArrayLike, what: str) -> FloatArray:
    """A finite 1-D float array from a scalar or a sequence (``what`` names it in errors)."""
    a = np.atleast_1d(np.asarray(values, dtype=float))
    if a.ndim != 1:
        raise ParameterError(what, f"expected a scalar or a 1-D array, got shape {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ParameterError(what, "expected finite numbers")
    return a
