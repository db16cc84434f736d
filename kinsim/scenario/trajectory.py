"""Trajectories: paths in joint space, Cartesian space and a mechanism's plane, in time.

A path is a function of normalised time; a time scaling ``s(tau)`` (linear, cubic or
quintic) maps ``tau = t / duration`` in [0, 1] to the path parameter, so that the motion
starts and ends at rest (cubic: zero velocity; quintic: zero velocity and acceleration).
Everything is vectorised over the time samples.
"""

from __future__ import annotations

from collections.abc import Sequence
from enum import Enum

import numpy as np
import numpy.typing as npt
from numpy.typing import ArrayLike

from kinsim.model.transforms import FloatArray, homogeneous, rotation_exp, rotation_log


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


def _segments(
    time: FloatArray, duration: float, count: int
) -> tuple[npt.NDArray[np.intp], FloatArray]:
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
