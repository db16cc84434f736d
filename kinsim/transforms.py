"""Homogeneous transforms, rotations, quaternions (``wxyz``) and pose errors.

Every function takes a batch: leading dimensions are carried through. Roll-pitch-yaw
angles are fixed-axis X-Y-Z (``R = Rz(yaw) @ Ry(pitch) @ Rx(roll)``), in radians.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

FloatArray = NDArray[np.float64]


def rot_x(angle: ArrayLike) -> FloatArray:
    """Rotation matrices about x, shape ``(..., 3, 3)``; ``angle`` [rad]."""
    t = np.asarray(angle, dtype=float)
    c, s = np.cos(t), np.sin(t)
    out = np.zeros(t.shape + (3, 3))
    out[..., 0, 0] = 1.0
    out[..., 1, 1] = c
    out[..., 1, 2] = -s
    out[..., 2, 1] = s
    out[..., 2, 2] = c
    return out


def rot_y(angle: ArrayLike) -> FloatArray:
    """Rotation matrices about y, shape ``(..., 3, 3)``; ``angle`` [rad]."""
    t = np.asarray(angle, dtype=float)
    c, s = np.cos(t), np.sin(t)
    out = np.zeros(t.shape + (3, 3))
    out[..., 1, 1] = 1.0
    out[..., 0, 0] = c
    out[..., 0, 2] = s
    out[..., 2, 0] = -s
    out[..., 2, 2] = c
    return out


def rot_z(angle: ArrayLike) -> FloatArray:
    """Rotation matrices about z, shape ``(..., 3, 3)``; ``angle`` [rad]."""
    t = np.asarray(angle, dtype=float)
    c, s = np.cos(t), np.sin(t)
    out = np.zeros(t.shape + (3, 3))
    out[..., 2, 2] = 1.0
    out[..., 0, 0] = c
    out[..., 0, 1] = -s
    out[..., 1, 0] = s
    out[..., 1, 1] = c
    return out


def homogeneous(rotation: ArrayLike, position: ArrayLike) -> FloatArray:
    """Stack ``(..., 3, 3)`` rotations and ``(..., 3)`` positions into ``(..., 4, 4)``."""
    r = np.asarray(rotation, dtype=float)
    p = np.asarray(position, dtype=float)
    shape = np.broadcast_shapes(r.shape[:-2], p.shape[:-1])
    out = np.zeros(shape + (4, 4))
    out[..., :3, :3] = r
    out[..., :3, 3] = p
    out[..., 3, 3] = 1.0
    return out


def rpy_to_matrix(rpy: ArrayLike) -> FloatArray:
    """Fixed-axis X-Y-Z roll, pitch, yaw ``(..., 3)`` [rad] to rotation ``(..., 3, 3)``."""
    a = np.asarray(rpy, dtype=float)
    return rot_z(a[..., 2]) @ rot_y(a[..., 1]) @ rot_x(a[..., 0])


def matrix_to_rpy(rotation: ArrayLike) -> FloatArray:
    """Rotation ``(..., 3, 3)`` to roll, pitch, yaw ``(..., 3)`` [rad].

    Pitch lies in [-pi/2, pi/2]. At gimbal lock (pitch = +-pi/2) roll is set to 0 and the
    whole rotation about z is reported as yaw.
    """
    r = np.asarray(rotation, dtype=float)
    pitch = np.arctan2(-r[..., 2, 0], np.hypot(r[..., 0, 0], r[..., 1, 0]))
    lock = np.hypot(r[..., 0, 0], r[..., 1, 0]) < 1e-12
    roll = np.where(lock, 0.0, np.arctan2(r[..., 2, 1], r[..., 2, 2]))
    yaw = np.where(
        lock,
        np.arctan2(-r[..., 0, 1], r[..., 1, 1]),
        np.arctan2(r[..., 1, 0], r[..., 0, 0]),
    )
    return np.stack([roll, pitch, yaw], axis=-1)


def matrix_to_quat(rotation: ArrayLike) -> FloatArray:
    """Rotation ``(..., 3, 3)`` to unit quaternion ``(..., 4)`` in ``wxyz`` order, w >= 0."""
    r = np.asarray(rotation, dtype=float)
    m00, m11, m22 = r[..., 0, 0], r[..., 1, 1], r[..., 2, 2]
    # Shepperd's method: take the largest of the four squared components for stability.
    cand = np.stack(
        [
            1.0 + m00 + m11 + m22,
            1.0 + m00 - m11 - m22,
            1.0 - m00 + m11 - m22,
            1.0 - m00 - m11 + m22,
        ],
        axis=-1,
    )
    k = np.argmax(cand, axis=-1)
    s = np.sqrt(np.maximum(np.take_along_axis(cand, k[..., None], -1)[..., 0], 0.0)) * 2.0
    d21 = r[..., 2, 1] - r[..., 1, 2]
    d02 = r[..., 0, 2] - r[..., 2, 0]
    d10 = r[..., 1, 0] - r[..., 0, 1]
    s01 = r[..., 0, 1] + r[..., 1, 0]
    s02 = r[..., 0, 2] + r[..., 2, 0]
    s12 = r[..., 1, 2] + r[..., 2, 1]
    with np.errstate(divide="ignore", invalid="ignore"):
        choices = [
            np.stack([s / 4, d21 / s, d02 / s, d10 / s], -1),
            np.stack([d21 / s, s / 4, s01 / s, s02 / s], -1),
            np.stack([d02 / s, s01 / s, s / 4, s12 / s], -1),
            np.stack([d10 / s, s02 / s, s12 / s, s / 4], -1),
        ]
    q = choices[0]
    for i in range(1, 4):
        q = np.where((k == i)[..., None], choices[i], q)
    q = q / np.linalg.norm(q, axis=-1, keepdims=True)
    return np.where(q[..., :1] < 0, -q, q)


def quat_to_matrix(quat: ArrayLike) -> FloatArray:
    """Quaternion ``(..., 4)`` in ``wxyz`` order (normalised here) to rotation ``(..., 3, 3)``."""
    q = np.asarray(quat, dtype=float)
    q = q / np.linalg.norm(q, axis=-1, keepdims=True)
    w, x, y, z = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    out = np.empty(q.shape[:-1] + (3, 3))
    out[..., 0, 0] = 1 - 2 * (y * y + z * z)
    out[..., 0, 1] = 2 * (x * y - w * z)
    out[..., 0, 2] = 2 * (x * z + w * y)
    out[..., 1, 0] = 2 * (x * y + w * z)
    out[..., 1, 1] = 1 - 2 * (x * x + z * z)
    out[..., 1, 2] = 2 * (y * z - w * x)
    out[..., 2, 0] = 2 * (x * z - w * y)
    out[..., 2, 1] = 2 * (y * z + w * x)
    out[..., 2, 2] = 1 - 2 * (x * x + y * y)
    return out


def pose_from_xyz_rpy(xyz: ArrayLike, rpy: ArrayLike) -> FloatArray:
    """Homogeneous transform ``(..., 4, 4)`` from position [m] and roll-pitch-yaw [rad]."""
    return homogeneous(rpy_to_matrix(rpy), xyz)


def inverse(transform: ArrayLike) -> FloatArray:
    """Inverse of rigid transforms ``(..., 4, 4)``."""
    t = np.asarray(transform, dtype=float)
    r_t = np.swapaxes(t[..., :3, :3], -1, -2)
    return homogeneous(r_t, -(r_t @ t[..., :3, 3:4])[..., 0])


def rotation_angle(r_a: ArrayLike, r_b: ArrayLike) -> FloatArray:
    """Angle [rad] of the rotation taking ``r_a`` to ``r_b``, both ``(..., 3, 3)``.

    Computed from the skew and symmetric parts together (``atan2``), so it stays accurate
    near 0 and near pi, unlike ``arccos((trace - 1) / 2)``.
    """
    a = np.asarray(r_a, dtype=float)
    b = np.asarray(r_b, dtype=float)
    d = np.swapaxes(a, -1, -2) @ b
    skew = np.stack(
        [d[..., 2, 1] - d[..., 1, 2], d[..., 0, 2] - d[..., 2, 0], d[..., 1, 0] - d[..., 0, 1]], -1
    )
    sin2 = np.linalg.norm(skew, axis=-1)
    cos2 = d[..., 0, 0] + d[..., 1, 1] + d[..., 2, 2] - 1.0
    return np.arctan2(sin2, cos2)


class PoseError(NamedTuple):
    """Distance between two batches of poses."""

    position: FloatArray
    """Euclidean distance between the origins [m], shape ``(...)``."""
    rotation: FloatArray
    """Angle of the relative rotation [rad], shape ``(...)``."""


def pose_error(t_a: ArrayLike, t_b: ArrayLike) -> PoseError:
    """Position [m] and rotation [rad] distance between transforms ``(..., 4, 4)``."""
    a = np.asarray(t_a, dtype=float)
    b = np.asarray(t_b, dtype=float)
    return PoseError(
        position=np.linalg.norm(a[..., :3, 3] - b[..., :3, 3], axis=-1),
        rotation=rotation_angle(a[..., :3, :3], b[..., :3, :3]),
    )
