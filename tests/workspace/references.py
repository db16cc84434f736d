"""Independent references for the workspace tests: the lecture's (and Craig's) IK written
out here from the textbook equations, with the joint limits, and the boundaries they give
in closed form. Nothing here calls kinsim's IK."""

from __future__ import annotations

import math

import numpy as np

TWO_PI = 2.0 * math.pi


def into_limits(t: np.ndarray, lo: float, hi: float) -> np.ndarray:
    """True where the angle ``t`` [rad], moved by a multiple of 2 pi, lies in ``[lo, hi]``."""
    k = np.ceil((lo - t) / TWO_PI - 1e-12)
    return t + TWO_PI * k <= hi + 1e-12


def two_link(x: np.ndarray, y: np.ndarray, l1: float, l2: float) -> list[tuple[np.ndarray, ...]]:
    """Both elbows of a two-link arm reaching ``(x, y)``: ``[(ok, theta1, theta2), ...]``
    with ``theta2`` the relative elbow angle (``+`` then ``-``), by the law of cosines."""
    r2 = x * x + y * y
    c = (r2 - l1 * l1 - l2 * l2) / (2.0 * l1 * l2)
    ok = np.abs(c) <= 1.0
    e = np.arccos(np.clip(c, -1.0, 1.0))
    out = []
    for t2 in (e, -e):
        t1 = np.arctan2(y, x) - np.arctan2(l2 * np.sin(t2), l1 + l2 * np.cos(t2))
        out.append((ok, t1, t2))
    return out


def planar_3r_branches(
    x: np.ndarray,
    y: np.ndarray,
    phi: np.ndarray,
    lengths: tuple[float, float, float],
    limits: np.ndarray,
) -> np.ndarray:
    """``(N, 2)`` bool: the lecture's down (theta2 >= 0) and up branches reach the pose
    ``(x, y, phi)`` within the limits (wrist point ``x - l3 cos phi, y - l3 sin phi``)."""
    l1, l2, l3 = lengths
    xw, yw = x - l3 * np.cos(phi), y - l3 * np.sin(phi)
    out = []
    for ok, t1, t2 in two_link(xw, yw, l1, l2):
        t3 = phi - t1 - t2
        good = ok.copy()
        for t, (lo, hi) in zip((t1, t2, t3), limits, strict=True):
            good &= into_limits(t, lo, hi)
        out.append(good)
    return np.stack(out, axis=-1)


def planar_3r_dexterous_radii(l1: float, l2: float, l3: float) -> list[tuple[float, float]]:
    """The dexterous region of a planar 3R arm without limits, as radius intervals.

    A point ``p`` is reached with every orientation when the circle of wrist points
    (radius ``l3`` about ``p``) lies in the wrist annulus ``[|l1 - l2|, l1 + l2]``: its
    distances from the origin span ``[| |p| - l3 |, |p| + l3]``, so ``|p| + l3 <= l1 + l2``
    and ``| |p| - l3 | >= |l1 - l2|``: the annulus ``[l3 + |l1 - l2|, l1 + l2 - l3]`` and,
    when ``l3 > |l1 - l2|`` (the lecture's lengths), the disc ``|p| <= l3 - |l1 - l2|``.
    """
    out = []
    if l3 > abs(l1 - l2):
        out.append((0.0, l3 - abs(l1 - l2)))
    if l3 + abs(l1 - l2) <= l1 + l2 - l3:
        out.append((l3 + abs(l1 - l2), l1 + l2 - l3))
    return out


def planar_3r_reach_radii(l1: float, l2: float, l3: float) -> list[tuple[float, float]]:
    """The textbook reachable annulus of a planar 3R arm without limits."""
    inner = max(0.0, l1 - l2 - l3, l2 - l1 - l3, l3 - l1 - l2)
    return [(inner, l1 + l2 + l3)]


PUMA = {"a2": 0.43180, "a3": 0.02032, "d3": 0.12446, "d4": 0.43180}
"""The seed lecture's PUMA 560 lengths [m] (models/puma560/puma560.toml)."""


def puma_arm_branches(p: np.ndarray, limits: np.ndarray) -> np.ndarray:
    """``(N, 4)`` bool: the arm branches (shoulder x elbow) of Craig's closed form (sec.
    4.7) that put the wrist centre at ``p (N, 3)`` with theta_1..3 within the limits."""
    a2, a3, d3, d4 = PUMA["a2"], PUMA["a3"], PUMA["d3"], PUMA["d4"]
    px, py, pz = p[:, 0], p[:, 1], p[:, 2]
    rho2 = px * px + py * py - d3 * d3
    k = (px * px + py * py + pz * pz - a2 * a2 - a3 * a3 - d3 * d3 - d4 * d4) / (2.0 * a2)
    el2 = a3 * a3 + d4 * d4 - k * k
    ok = (rho2 >= 0.0) & (el2 >= 0.0)
    rho, el = np.sqrt(np.maximum(rho2, 0.0)), np.sqrt(np.maximum(el2, 0.0))
    out = []
    for s1 in (1.0, -1.0):
        t1 = np.arctan2(py, px) - np.arctan2(d3, s1 * rho)
        for s3 in (1.0, -1.0):
            t3 = np.arctan2(a3, d4) - np.arctan2(k, s3 * el)
            u = np.cos(t1) * px + np.sin(t1) * py
            aa, bb = a2 * np.cos(t3) + a3, a2 * np.sin(t3) - d4
            t2 = np.arctan2(bb * u - aa * pz, aa * u + bb * pz) - t3
            good = ok.copy()
            for j, t in enumerate((t1, t2, t3)):
                good &= into_limits(t, limits[j, 0], limits[j, 1])
            out.append(good)
    return np.stack(out, axis=-1)


def puma_outer_reach() -> float:
    """Largest wrist-centre distance from the shoulder [m]: ``|p|^2 = a2^2 + a3^2 + d3^2 +
    d4^2 + 2 a2 (a3 c3 - d4 s3)`` at its maximum ``sqrt(a3^2 + d4^2)`` (theta_3 =
    -atan2(d4, a3) ~ -87 deg, within the lecture's limits)."""
    a2, a3, d3, d4 = PUMA["a2"], PUMA["a3"], PUMA["d3"], PUMA["d4"]
    return math.sqrt(a2 * a2 + a3 * a3 + d3 * d3 + d4 * d4 + 2.0 * a2 * math.hypot(a3, d4))


def fivebar_modes(x: np.ndarray, y: np.ndarray, links: dict[str, float], mode: float) -> np.ndarray:
    """``(N, 4)`` bool: the working modes (left elbow x right elbow) reaching the end point
    ``(x, y)`` with the loop assembled in ``mode`` (+1: A left of B -> C): the lecture's
    three steps, by the law of cosines."""
    l1, l2, l3, l4, l5, d = (links[k] for k in ("l1", "l2", "l3", "l4", "l5", "d"))
    out = []
    for ok1, t1, t2rel in two_link(x, y, l1, l2):
        b = np.stack([l1 * np.cos(t1), l1 * np.sin(t1)], -1)
        t2 = t1 + t2rel
        a = b + l5 * np.stack([np.cos(t2), np.sin(t2)], -1)
        for ok3, t3, _ in two_link(a[:, 0] - d, a[:, 1], l3, l4):
            c = np.stack([d + l3 * np.cos(t3), l3 * np.sin(t3)], -1)
            bc, ba = c - b, a - b
            side = np.sign(bc[:, 0] * ba[:, 1] - bc[:, 1] * ba[:, 0])
            out.append(ok1 & ok3 & (side == mode))
    return np.stack(out, axis=-1)
