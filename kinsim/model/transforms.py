"""Homogeneous transforms, rotations, quaternions (``wxyz``), the DH link transform and
pose errors: the one home of each.

Every batched function takes leading dimensions and carries them through. Roll-pitch-yaw
angles are fixed-axis X-Y-Z (``R = Rz(yaw) @ Ry(pitch) @ Rx(roll)``), in radians.

* the DH link transform: :func:`x_screw` ``Rx(alpha) Dx(a)``, :func:`z_screw`
  ``Rz(theta) Dz(d)`` and :func:`dh_link` (modified: ``x_screw @ z_screw``), exact at
  multiples of 90 deg (:func:`exact_cos_sin`);
* the rotation log and exp maps: :func:`rotation_log`, :func:`rotation_exp`;
* the rotation error: :func:`rotation_angle` (atan2 of the skew and symmetric parts,
  accurate at 0 and at pi); :func:`pose_error` builds on it.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from kinsim.errors import ParameterError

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


# ---------------------------------------------------------------------------------------
# Pose helpers under the names Robotics Toolbox (spatialmath) users know, exported at the
# top level of kinsim. Each takes a batch: ``(...)`` angles give ``(..., 3, 3)`` or
# ``(..., 4, 4)``; ``unit="deg"`` reads angles in degrees.

_UNITS = {"rad": 1.0, "deg": math.pi / 180.0}


def _real(value: ArrayLike, name: str) -> FloatArray:
    """``value`` as floats; text, None, complex or ragged input is a ParameterError."""
    try:
        arr = np.asarray(value)
        if arr.dtype.kind not in "iuf":
            raise TypeError(arr.dtype)
        return arr.astype(float, copy=False)
    except (TypeError, ValueError):
        raise ParameterError(name, f"expected real numbers, got {value!r:.60}") from None


def _angles(angle: ArrayLike, unit: str, name: str = "angle") -> FloatArray:
    scale = _UNITS.get(unit)
    if scale is None:
        raise ParameterError("unit", f"expected 'rad' or 'deg', got {unit!r}")
    return _real(angle, name) * scale


def _xyz(args: tuple[ArrayLike, ...], name: str) -> FloatArray:
    """Three numbers given as one ``(..., 3)`` array or as three (broadcast) arrays."""
    if len(args) == 1:
        v = _real(args[0], name)
        if v.ndim == 0 or v.shape[-1] != 3:
            raise ParameterError(name, f"expected (..., 3) numbers, got shape {v.shape}")
        return v
    if len(args) == 3:
        parts = np.broadcast_arrays(*(_real(a, name) for a in args))
        return np.stack(parts, axis=-1)
    raise ParameterError(name, f"expected one (..., 3) array or three numbers, got {len(args)}")


def rotx(angle: ArrayLike, unit: str = "rad") -> FloatArray:
    """Rotation ``(..., 3, 3)`` about x by ``angle`` [rad, or deg with ``unit="deg"``]."""
    return rot_x(_angles(angle, unit))


def roty(angle: ArrayLike, unit: str = "rad") -> FloatArray:
    """Rotation ``(..., 3, 3)`` about y by ``angle`` [rad, or deg with ``unit="deg"``]."""
    return rot_y(_angles(angle, unit))


def rotz(angle: ArrayLike, unit: str = "rad") -> FloatArray:
    """Rotation ``(..., 3, 3)`` about z by ``angle`` [rad, or deg with ``unit="deg"``]."""
    return rot_z(_angles(angle, unit))


def trotx(angle: ArrayLike, unit: str = "rad") -> FloatArray:
    """:func:`rotx` as a homogeneous transform ``(..., 4, 4)`` (no translation)."""
    r = rotx(angle, unit)
    return homogeneous(r, np.zeros(r.shape[:-2] + (3,)))


def troty(angle: ArrayLike, unit: str = "rad") -> FloatArray:
    """:func:`roty` as a homogeneous transform ``(..., 4, 4)`` (no translation)."""
    r = roty(angle, unit)
    return homogeneous(r, np.zeros(r.shape[:-2] + (3,)))


def trotz(angle: ArrayLike, unit: str = "rad") -> FloatArray:
    """:func:`rotz` as a homogeneous transform ``(..., 4, 4)`` (no translation)."""
    r = rotz(angle, unit)
    return homogeneous(r, np.zeros(r.shape[:-2] + (3,)))


def transl(*xyz: ArrayLike) -> FloatArray:
    """A pure translation ``(..., 4, 4)``: ``transl(x, y, z)`` or ``transl([x, y, z])`` [m].

    Given one ``(..., 4, 4)`` transform instead, its translation ``(..., 3)`` [m] (as
    Robotics Toolbox's ``transl(T)``).
    """
    if len(xyz) == 1:
        t = _real(xyz[0], "xyz")
        if t.ndim >= 2 and t.shape[-2:] == (4, 4):
            return t[..., :3, 3].copy()
    p = _xyz(xyz, "xyz")
    return homogeneous(np.broadcast_to(np.eye(3), p.shape[:-1] + (3, 3)), p)


def rpy2r(*rpy: ArrayLike, unit: str = "rad") -> FloatArray:
    """Rotation ``(..., 3, 3)`` of fixed-axis X-Y-Z roll, pitch, yaw: ``Rz(yaw) @ Ry(pitch)
    @ Rx(roll)`` (Robotics Toolbox's default ``order="zyx"``). ``rpy2r(roll, pitch, yaw)``
    or ``rpy2r([roll, pitch, yaw])`` [rad, or deg with ``unit="deg"``]."""
    return rpy_to_matrix(_angles(_xyz(rpy, "rpy"), unit, "rpy"))


def rpy2tr(*rpy: ArrayLike, unit: str = "rad") -> FloatArray:
    """:func:`rpy2r` as a homogeneous transform ``(..., 4, 4)`` (no translation)."""
    r = rpy2r(*rpy, unit=unit)
    return homogeneous(r, np.zeros(r.shape[:-2] + (3,)))


def tr2rpy(transform: ArrayLike, unit: str = "rad") -> FloatArray:
    """Roll, pitch, yaw ``(..., 3)`` of rotations ``(..., 3, 3)`` or transforms
    ``(..., 4, 4)``, the inverse of :func:`rpy2r` (pitch in [-90, 90] deg; at gimbal lock
    roll is 0, see :func:`matrix_to_rpy`); [rad, or deg with ``unit="deg"``]."""
    t = _real(transform, "transform")
    if t.ndim < 2 or t.shape[-2:] not in ((3, 3), (4, 4)):
        raise ParameterError("transform", f"expected (..., 3, 3) or (..., 4, 4), got {t.shape}")
    return matrix_to_rpy(t[..., :3, :3]) / _angles(1.0, unit, "unit")


def pose(xyz: ArrayLike, rpy: ArrayLike = (0.0, 0.0, 0.0), unit: str = "rad") -> FloatArray:
    """A target pose ``(..., 4, 4)`` from a position ``(..., 3)`` [m] and fixed-axis X-Y-Z
    roll, pitch, yaw ``(..., 3)`` [rad, or deg with ``unit="deg"``] (as a model file's
    ``[tool]`` and ``kinsim ik --pose``): ``transl(xyz) @ rpy2tr(rpy)``."""
    return homogeneous(rpy2r(rpy, unit=unit), _xyz((xyz,), "xyz"))


def trinv(transform: ArrayLike) -> FloatArray:
    """Inverse of rigid transforms ``(..., 4, 4)`` (:func:`inverse`)."""
    t = _real(transform, "transform")
    if t.ndim < 2 or t.shape[-2:] != (4, 4):
        raise ParameterError("transform", f"expected (..., 4, 4), got {t.shape}")
    return inverse(t)


def inverse(transform: ArrayLike) -> FloatArray:
    """Inverse of rigid transforms ``(..., 4, 4)``."""
    t = np.asarray(transform, dtype=float)
    r_t = np.swapaxes(t[..., :3, :3], -1, -2)
    return homogeneous(r_t, -(r_t @ t[..., :3, 3:4])[..., 0])


RIGID_TOLERANCE = 1e-9
"""How far a rotation may be from orthonormal, ``|R^T R - I|`` entrywise [-]."""


def rigid_problem(transforms: ArrayLike, tol: float = RIGID_TOLERANCE) -> tuple[int, str] | None:
    """The first of ``(M, 4, 4)`` that is not a rigid transform, and why; None if all are.

    A rigid transform is finite, its rotation orthonormal to ``tol`` with determinant +1,
    and its bottom row exactly ``[0, 0, 0, 1]``.
    """
    t = np.asarray(transforms, dtype=float)
    finite = np.isfinite(t).all(axis=(-1, -2))
    bottom = np.all(t[..., 3, :] == np.array([0.0, 0.0, 0.0, 1.0]), axis=-1)
    r = np.where(finite[..., None, None], t[..., :3, :3], np.eye(3))
    gram = np.abs(np.swapaxes(r, -1, -2) @ r - np.eye(3)).max(axis=(-1, -2))
    det = np.linalg.det(r)
    checks = (
        (finite, "expected finite numbers, got NaN or inf"),
        (bottom, "expected the bottom row exactly [0, 0, 0, 1]"),
        (gram <= tol, f"expected an orthonormal rotation (|R^T R - I| <= {tol:g})"),
        (det > 0.0, "expected a proper rotation (determinant +1), got a reflection"),
    )
    for ok, reason in checks:
        if not np.all(ok):
            k = int(np.argmax(~np.asarray(ok).reshape(-1)))
            return k, reason
    return None


def rotation_angle(r_a: ArrayLike, r_b: ArrayLike) -> FloatArray:
    """Angle [rad] of the rotation taking ``r_a`` to ``r_b``, both ``(..., 3, 3)``.

    With ``D = r_a^T r_b``: ``angle = atan2(|vee(D - D^T)|, trace(D) - 1)``, from the skew
    and symmetric parts together, so it stays accurate near 0 and near pi, unlike
    ``arccos((trace - 1) / 2)``. The entries of ``D`` it needs are formed directly from
    the columns, without the full matrix product.
    """
    a = np.asarray(r_a, dtype=float)
    b = np.asarray(r_b, dtype=float)
    # D_ij = sum_k a_ki b_kj: only the trace and the three skew differences are needed.
    ca = [a[..., :, i] for i in range(3)]
    cb = [b[..., :, j] for j in range(3)]

    def d(i: int, j: int) -> FloatArray:
        return np.einsum("...k,...k->...", ca[i], cb[j])

    sx = d(2, 1) - d(1, 2)
    sy = d(0, 2) - d(2, 0)
    sz = d(1, 0) - d(0, 1)
    sin2 = np.sqrt(sx * sx + sy * sy + sz * sz)
    cos2 = d(0, 0) + d(1, 1) + d(2, 2) - 1.0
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
    dp = a[..., :3, 3] - b[..., :3, 3]
    return PoseError(
        position=np.sqrt(np.einsum("...i,...i->...", dp, dp)),
        rotation=rotation_angle(a[..., :3, :3], b[..., :3, :3]),
    )


def rotation_log(rotation: ArrayLike) -> FloatArray:
    """Rotation vectors ``(..., 3)`` (axis * angle [rad], angle in [0, pi]) of rotations.

    Accurate over the whole range: the angle comes from :func:`rotation_angle`'s atan2,
    the axis from the skew part, and within 1e-6 rad of pi (where the skew part vanishes)
    from the symmetric part, its sign taken from what remains of the skew part.
    """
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
    near_pi = angle > np.pi - 1e-6
    if np.any(near_pi):
        # (R + R^T) / 2 - cos(angle) I = (1 - cos(angle)) n n^T: its largest column is the axis.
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


# ---------------------------------------------------------------------------------------
# The DH link transform (constant parameters: plain floats, exact at multiples of 90 deg)


def exact_cos_sin(angle: float) -> tuple[float, float]:
    """cos and sin, exact at multiples of pi/2 (DH twists are usually 0 or +-90 deg)."""
    quarter = angle / (math.pi / 2)
    k = round(quarter)
    if abs(quarter - k) < 1e-14:
        return [(1.0, 0.0), (0.0, 1.0), (-1.0, 0.0), (0.0, -1.0)][k % 4]
    return math.cos(angle), math.sin(angle)


def x_screw(alpha: float, a: float) -> FloatArray:
    """``Rx(alpha) Dx(a)`` (they commute) as a 4x4 transform; ``alpha`` [rad], ``a`` [m]."""
    c, s = exact_cos_sin(alpha)
    return np.array([[1.0, 0, 0, a], [0, c, -s, 0], [0, s, c, 0], [0, 0, 0, 1]])


def z_screw(theta: float, d: float) -> FloatArray:
    """``Rz(theta) Dz(d)`` (they commute) as a 4x4 transform; ``theta`` [rad], ``d`` [m]."""
    c, s = exact_cos_sin(theta)
    return np.array([[c, -s, 0, 0], [s, c, 0, 0], [0, 0, 1.0, d], [0, 0, 0, 1]])


def dh_link(alpha: float, a: float, theta: float, d: float) -> FloatArray:
    """Modified-DH link transform ``Rx(alpha) Dx(a) Rz(theta) Dz(d)`` (4x4).

    The standard convention's ``Rz(theta) Dz(d) Dx(a) Rx(alpha)`` is
    ``z_screw(theta, d) @ x_screw(alpha, a)``.
    """
    return x_screw(alpha, a) @ z_screw(theta, d)
