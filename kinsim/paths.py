"""Paths in joint space and in Cartesian space, sampled in time.

A path is a function of normalised time; a time scaling ``s(tau)`` (linear, cubic or
quintic) maps ``tau = t / duration`` in [0, 1] to the path parameter, so that the motion
starts and ends at rest (cubic: zero velocity; quintic: zero velocity and acceleration).
Everything is vectorised over the time samples.
"""

from __future__ import annotations

from collections.abc import Sequence
from enum import Enum

import numpy as np
from numpy.typing import ArrayLike

from kinsim.transforms import FloatArray, homogeneous


class TimeScaling(str, Enum):
    """How normalised time maps to the path parameter."""

    LINEAR = "linear"
    CUBIC = "cubic"
    QUINTIC = "quintic"


def time_scale(tau: ArrayLike, scaling: TimeScaling | str) -> FloatArray:
    """Path parameter ``s(tau)`` in [0, 1] for normalised time ``tau`` (clipped to [0, 1])."""
    t = np.clip(np.asarray(tau, dtype=float), 0.0, 1.0)
    kind = TimeScaling(scaling)
    if kind is TimeScaling.LINEAR:
        return t
    if kind is TimeScaling.CUBIC:
        return t * t * (3.0 - 2.0 * t)
    return t**3 * (10.0 + t * (-15.0 + 6.0 * t))


def sample_times(duration: float, timestep: float) -> FloatArray:
    """Sample times ``k * timestep`` for k = 0 .. round(duration / timestep) [s]."""
    n = round(duration / timestep)
    return np.arange(n + 1, dtype=np.float64) * timestep


def _segments(time: FloatArray, duration: float, count: int) -> tuple[FloatArray, FloatArray]:
    """Split ``time`` into ``count`` equal segments: (segment index, tau within segment)."""
    u = np.clip(time / duration, 0.0, 1.0) * count
    seg = np.minimum(np.floor(u), count - 1)
    return seg.astype(np.intp), u - seg


def joint_path(
    time: FloatArray, duration: float, waypoints: ArrayLike, scaling: TimeScaling | str
) -> FloatArray:
    """Joint values ``(T, n)`` through ``waypoints`` ``(m, n)``, one scaled segment each."""
    w = np.asarray(waypoints, dtype=float)
    seg, tau = _segments(time, duration, len(w) - 1)
    s = time_scale(tau, scaling)[:, None]
    return w[seg] * (1.0 - s) + w[seg + 1] * s


def rotation_log(rotation: ArrayLike) -> FloatArray:
    """Rotation vectors ``(..., 3)`` (axis * angle [rad]) of rotations ``(..., 3, 3)``."""
    r = np.asarray(rotation, dtype=float)
    skew = np.stack(
        [r[..., 2, 1] - r[..., 1, 2], r[..., 0, 2] - r[..., 2, 0], r[..., 1, 0] - r[..., 0, 1]], -1
    )
    sin2 = np.linalg.norm(skew, axis=-1)
    cos2 = r[..., 0, 0] + r[..., 1, 1] + r[..., 2, 2] - 1.0
    angle = np.arctan2(sin2, cos2)
    with np.errstate(divide="ignore", invalid="ignore"):
        scale = np.where(sin2 > 1e-12, angle / sin2, 0.5 + angle**2 / 12.0)
    out = skew * scale[..., None]
    # Near pi the skew part vanishes: take the axis from the symmetric part instead.
    near_pi = angle > np.pi - 1e-6
    if np.any(near_pi):
        sym = (r[near_pi] + np.swapaxes(r[near_pi], -1, -2)) / 2.0 - np.eye(3) * (
            (cos2[near_pi] / 2.0)[..., None, None]
        )
        k = np.argmax(np.diagonal(sym, axis1=-2, axis2=-1), axis=-1)
        axis = np.take_along_axis(sym, k[..., None, None].repeat(3, -1), -2)[..., 0, :]
        axis /= np.linalg.norm(axis, axis=-1, keepdims=True)
        sign = np.where(np.sum(axis * skew[near_pi], -1) < 0, -1.0, 1.0)
        out[near_pi] = axis * (angle[near_pi] * sign)[..., None]
    return out


def rotation_exp(rotvec: ArrayLike) -> FloatArray:
    """Rotations ``(..., 3, 3)`` of rotation vectors ``(..., 3)`` (Rodrigues)."""
    v = np.asarray(rotvec, dtype=float)
    angle = np.linalg.norm(v, axis=-1)
    with np.errstate(divide="ignore", invalid="ignore"):
        a = np.where(angle > 1e-12, np.sin(angle) / angle, 1.0 - angle**2 / 6.0)
        b = np.where(angle > 1e-12, (1.0 - np.cos(angle)) / angle**2, 0.5 - angle**2 / 24.0)
    k = np.zeros(v.shape[:-1] + (3, 3))
    k[..., 0, 1], k[..., 0, 2] = -v[..., 2], v[..., 1]
    k[..., 1, 0], k[..., 1, 2] = v[..., 2], -v[..., 0]
    k[..., 2, 0], k[..., 2, 1] = -v[..., 1], v[..., 0]
    return np.eye(3) + a[..., None, None] * k + b[..., None, None] * (k @ k)


def slerp(r0: ArrayLike, r1: ArrayLike, s: ArrayLike) -> FloatArray:
    """Geodesic interpolation of rotations: ``r0 exp(s log(r0^T r1))``, batched over ``s``."""
    a = np.asarray(r0, dtype=float)
    b = np.asarray(r1, dtype=float)
    step = rotation_log(np.swapaxes(a, -1, -2) @ b)
    return a @ rotation_exp(np.asarray(s, dtype=float)[..., None] * step)


def pose_path(
    time: FloatArray,
    duration: float,
    poses: Sequence[FloatArray],
    scaling: TimeScaling | str,
    interpolate_orientation: bool,
) -> FloatArray:
    """Straight-line poses ``(T, 4, 4)`` through ``poses`` (each 4x4), one segment each.

    Position moves on straight lines; orientation is slerped from one waypoint to the next,
    or held at the first waypoint's when ``interpolate_orientation`` is false.
    """
    w = np.asarray(poses, dtype=float)
    seg, tau = _segments(time, duration, len(w) - 1)
    s = time_scale(tau, scaling)
    p = w[seg, :3, 3] * (1.0 - s[:, None]) + w[seg + 1, :3, 3] * s[:, None]
    if interpolate_orientation:
        rot = slerp(w[seg, :3, :3], w[seg + 1, :3, :3], s)
    else:
        rot = np.broadcast_to(w[0, :3, :3], (len(time), 3, 3))
    return homogeneous(rot, p)


def plane_axes(normal: ArrayLike) -> tuple[FloatArray, FloatArray]:
    """Unit axes ``u, v`` spanning the plane normal to ``normal`` (u from world x, else y)."""
    n = np.asarray(normal, dtype=float)
    n = n / np.linalg.norm(n)
    ref = np.array([1.0, 0.0, 0.0]) if abs(n[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    u = ref - n * (ref @ n)
    u /= np.linalg.norm(u)
    return u, np.cross(n, u)


def circle_path(
    time: FloatArray,
    duration: float,
    center: ArrayLike,
    radius: float,
    normal: ArrayLike,
    rotation: ArrayLike,
    scaling: TimeScaling | str,
    turns: float = 1.0,
    start_angle: float = 0.0,
) -> FloatArray:
    """Poses ``(T, 4, 4)`` around a circle [m] at a fixed tool orientation ``rotation``."""
    u, v = plane_axes(normal)
    phi = start_angle + 2.0 * np.pi * turns * time_scale(time / duration, scaling)
    p = np.asarray(center, dtype=float) + radius * (
        np.cos(phi)[:, None] * u + np.sin(phi)[:, None] * v
    )
    rot = np.broadcast_to(np.asarray(rotation, dtype=float), (len(time), 3, 3))
    return homogeneous(rot, p)


def lissajous(
    time: FloatArray,
    duration: float,
    center: ArrayLike,
    amplitude: ArrayLike,
    frequency: ArrayLike,
    phase: ArrayLike,
    scaling: TimeScaling | str,
) -> FloatArray:
    """Points ``(T, d)``: ``center + amplitude * sin(2 pi frequency s + phase)``.

    With frequency (1, 2) in two dimensions this is a figure eight; ``s`` is the scaled
    time, so the motion starts and ends at rest.
    """
    s = time_scale(time / duration, scaling)[:, None]
    c = np.asarray(center, dtype=float)
    a = np.asarray(amplitude, dtype=float)
    f = np.asarray(frequency, dtype=float)
    ph = np.asarray(phase, dtype=float)
    return c + a * np.sin(2.0 * np.pi * f * s + ph)
