"""kinsim.model.transforms against independent references (Rodrigues' formula, hand matrices).

Every check runs over many seeded random samples and carries leading batch shapes.
"""

from __future__ import annotations

import numpy as np
import pytest

from kinsim.model.transforms import (
    homogeneous,
    inverse,
    matrix_to_quat,
    matrix_to_rpy,
    pose_error,
    pose_from_xyz_rpy,
    quat_to_matrix,
    rot_x,
    rot_y,
    rot_z,
    rotation_angle,
    rotation_log,
    rpy_to_matrix,
)

N = 2000


def rodrigues(axis: np.ndarray, angle: np.ndarray) -> np.ndarray:
    """Rotation by ``angle`` about unit ``axis`` (..., 3): I + sin K + (1 - cos) K^2."""
    k = np.zeros((*axis.shape[:-1], 3, 3))
    k[..., 0, 1], k[..., 0, 2] = -axis[..., 2], axis[..., 1]
    k[..., 1, 0], k[..., 1, 2] = axis[..., 2], -axis[..., 0]
    k[..., 2, 0], k[..., 2, 1] = -axis[..., 1], axis[..., 0]
    s = np.sin(angle)[..., None, None]
    c = np.cos(angle)[..., None, None]
    out: np.ndarray = np.eye(3) + s * k + (1 - c) * (k @ k)
    return out


def random_axes(rng: np.random.Generator, shape: tuple[int, ...]) -> np.ndarray:
    v = rng.normal(size=(*shape, 3))
    out: np.ndarray = v / np.linalg.norm(v, axis=-1, keepdims=True)
    return out


def random_rotations(rng: np.random.Generator, shape: tuple[int, ...]) -> np.ndarray:
    return rodrigues(random_axes(rng, shape), rng.uniform(0, np.pi, size=shape))


def test_elementary_rotations_match_rodrigues() -> None:
    rng = np.random.default_rng(1)
    t = rng.uniform(-4 * np.pi, 4 * np.pi, size=(N,))
    for fn, axis in ((rot_x, [1.0, 0, 0]), (rot_y, [0, 1.0, 0]), (rot_z, [0, 0, 1.0])):
        ref = rodrigues(np.broadcast_to(np.array(axis), (N, 3)), t)
        np.testing.assert_allclose(fn(t), ref, rtol=0, atol=1e-14)


def test_elementary_rotations_keep_batch_shape_and_scalars() -> None:
    t = np.linspace(-3, 3, 24).reshape(2, 3, 4)
    for fn in (rot_x, rot_y, rot_z):
        assert fn(t).shape == (2, 3, 4, 3, 3)
        assert fn(0.3).shape == (3, 3)
        np.testing.assert_allclose(fn(t)[1, 2, 3], fn(float(t[1, 2, 3])), atol=0)
    # Hand-written rot_z(90 deg).
    np.testing.assert_allclose(rot_z(np.pi / 2), [[0, -1, 0], [1, 0, 0], [0, 0, 1]], atol=1e-16)


def test_rpy_to_matrix_is_fixed_xyz() -> None:
    rng = np.random.default_rng(2)
    rpy = rng.uniform(-np.pi, np.pi, size=(N, 3))
    ex = np.broadcast_to(np.array([1.0, 0, 0]), (N, 3))
    ey = np.broadcast_to(np.array([0, 1.0, 0]), (N, 3))
    ez = np.broadcast_to(np.array([0, 0, 1.0]), (N, 3))
    ref = rodrigues(ez, rpy[:, 2]) @ rodrigues(ey, rpy[:, 1]) @ rodrigues(ex, rpy[:, 0])
    np.testing.assert_allclose(rpy_to_matrix(rpy), ref, rtol=0, atol=1e-14)


def test_rpy_round_trip() -> None:
    rng = np.random.default_rng(3)
    rpy = np.stack(
        [
            rng.uniform(-np.pi, np.pi, N),
            rng.uniform(-np.pi / 2 + 1e-6, np.pi / 2 - 1e-6, N),
            rng.uniform(-np.pi, np.pi, N),
        ],
        axis=-1,
    ).reshape(40, 50, 3)
    back = matrix_to_rpy(rpy_to_matrix(rpy))
    assert back.shape == (40, 50, 3)
    # Angle differences modulo 2 pi (roll or yaw may come back as -pi for +pi).
    diff = np.angle(np.exp(1j * (back - rpy)))
    assert np.max(np.abs(diff)) < 1e-9
    # And the matrix round trip over arbitrary rotations.
    r = random_rotations(rng, (N,))
    np.testing.assert_allclose(rpy_to_matrix(matrix_to_rpy(r)), r, rtol=0, atol=1e-13)
    pitch = matrix_to_rpy(r)[:, 1]
    assert np.all(np.abs(pitch) <= np.pi / 2)


@pytest.mark.parametrize("pitch", [np.pi / 2, -np.pi / 2])
def test_rpy_gimbal_lock(pitch: float) -> None:
    rng = np.random.default_rng(4)
    rpy = np.stack(
        [rng.uniform(-np.pi, np.pi, 200), np.full(200, pitch), rng.uniform(-np.pi, np.pi, 200)],
        -1,
    )
    r = rpy_to_matrix(rpy)
    back = matrix_to_rpy(r)
    assert np.all(np.isfinite(back))
    np.testing.assert_allclose(back[:, 0], 0.0, atol=0)
    np.testing.assert_allclose(back[:, 1], pitch, atol=1e-7)
    np.testing.assert_allclose(rpy_to_matrix(back), r, rtol=0, atol=1e-12)


def test_quat_to_matrix_matches_axis_angle() -> None:
    rng = np.random.default_rng(5)
    axis = random_axes(rng, (N,))
    angle = rng.uniform(-2 * np.pi, 2 * np.pi, N)
    q = np.concatenate([np.cos(angle / 2)[:, None], np.sin(angle / 2)[:, None] * axis], -1)
    np.testing.assert_allclose(quat_to_matrix(q), rodrigues(axis, angle), rtol=0, atol=1e-14)
    # Not normalised on input: the function normalises.
    np.testing.assert_allclose(quat_to_matrix(3.5 * q), rodrigues(axis, angle), atol=1e-14)


def test_quat_round_trip_and_sign() -> None:
    rng = np.random.default_rng(6)
    q = rng.normal(size=(30, 100, 4))
    q /= np.linalg.norm(q, axis=-1, keepdims=True)
    q = np.where(q[..., :1] < 0, -q, q)
    back = matrix_to_quat(quat_to_matrix(q))
    assert back.shape == (30, 100, 4)
    np.testing.assert_allclose(back, q, rtol=0, atol=1e-14)
    np.testing.assert_allclose(np.linalg.norm(back, axis=-1), 1.0, atol=1e-15)
    assert np.all(back[..., 0] >= 0)
    r = random_rotations(rng, (N,))
    np.testing.assert_allclose(quat_to_matrix(matrix_to_quat(r)), r, rtol=0, atol=1e-14)


@pytest.mark.parametrize("angle", [0.0, 1e-12, 1e-8, np.pi - 1e-8, np.pi - 1e-12, np.pi])
def test_quat_near_identity_and_half_turn(angle: float) -> None:
    rng = np.random.default_rng(7)
    axis = random_axes(rng, (500,))
    r = rodrigues(axis, np.full(500, angle))
    q = matrix_to_quat(r)
    assert np.all(np.isfinite(q))
    np.testing.assert_allclose(np.linalg.norm(q, axis=-1), 1.0, atol=1e-15)
    np.testing.assert_allclose(quat_to_matrix(q), r, rtol=0, atol=1e-14)
    # |w| = cos(angle / 2) and the vector part is along the axis (up to the sign flip).
    np.testing.assert_allclose(q[:, 0], np.cos(angle / 2), atol=1e-14)
    dots = np.abs(np.sum(q[:, 1:] * axis, -1))
    np.testing.assert_allclose(dots, np.sin(angle / 2), atol=1e-14)


def test_homogeneous_and_inverse() -> None:
    rng = np.random.default_rng(8)
    r = random_rotations(rng, (10, 20))
    p = rng.uniform(-2, 2, size=(10, 20, 3))
    t = homogeneous(r, p)
    assert t.shape == (10, 20, 4, 4)
    np.testing.assert_array_equal(t[..., :3, :3], r)
    np.testing.assert_array_equal(t[..., :3, 3], p)
    np.testing.assert_array_equal(t[..., 3, :], np.broadcast_to([0.0, 0, 0, 1], (10, 20, 4)))
    ti = inverse(t)
    np.testing.assert_allclose(ti @ t, np.broadcast_to(np.eye(4), t.shape), atol=1e-14)
    np.testing.assert_allclose(t @ ti, np.broadcast_to(np.eye(4), t.shape), atol=1e-14)
    np.testing.assert_allclose(ti, np.linalg.inv(t), atol=1e-13)
    # One rotation broadcast against many positions.
    assert homogeneous(np.eye(3), p).shape == (10, 20, 4, 4)


def test_pose_from_xyz_rpy() -> None:
    rng = np.random.default_rng(9)
    xyz = rng.uniform(-1, 1, (N, 3))
    rpy = rng.uniform(-np.pi, np.pi, (N, 3))
    t = pose_from_xyz_rpy(xyz, rpy)
    np.testing.assert_array_equal(t[:, :3, 3], xyz)
    np.testing.assert_allclose(t[:, :3, :3], rpy_to_matrix(rpy), atol=0)


@pytest.mark.parametrize(
    "angle", [0.0, 1e-15, 1e-12, 1e-9, 1e-6, 0.5, 2.0, np.pi - 1e-6, np.pi - 1e-9, np.pi]
)
def test_rotation_angle_accurate_near_zero_and_pi(angle: float) -> None:
    rng = np.random.default_rng(10)
    r_a = random_rotations(rng, (1000,))
    r_b = r_a @ rodrigues(random_axes(rng, (1000,)), np.full(1000, angle))
    got = rotation_angle(r_a, r_b)
    # arccos((trace - 1) / 2) would be off by ~1e-8 here; the atan2 form stays at rounding.
    np.testing.assert_allclose(got, angle, rtol=0, atol=5e-15)
    np.testing.assert_allclose(rotation_angle(r_b, r_a), angle, rtol=0, atol=5e-15)


def test_pose_error() -> None:
    rng = np.random.default_rng(11)
    shape = (7, 300)
    r = random_rotations(rng, shape)
    p = rng.uniform(-1, 1, (*shape, 3))
    dp = random_axes(rng, shape) * rng.uniform(0, 0.1, shape)[..., None]
    angle = rng.uniform(0, np.pi, shape)
    t_a = homogeneous(r, p)
    t_b = homogeneous(r @ rodrigues(random_axes(rng, shape), angle), p + dp)
    err = pose_error(t_a, t_b)
    assert err.position.shape == shape
    assert err.rotation.shape == shape
    np.testing.assert_allclose(err.position, np.linalg.norm(dp, axis=-1), rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(err.rotation, angle, rtol=0, atol=1e-13)
    same = pose_error(t_a, t_a)
    np.testing.assert_array_equal(same.position, 0.0)
    np.testing.assert_allclose(same.rotation, 0.0, atol=1e-15)
    position, rotation = pose_error(t_a[0, 0], t_b[0, 0])
    assert np.ndim(position) == 0
    assert np.ndim(rotation) == 0


def test_rotation_log_against_axis_angle() -> None:
    rng = np.random.default_rng(1)
    axis = rng.normal(size=(500, 3))
    axis /= np.linalg.norm(axis, axis=1, keepdims=True)
    angle = rng.uniform(0, np.pi, size=500)
    angle[:5] = np.pi
    angle[5:10] = 1e-9
    k = np.zeros((500, 3, 3))
    k[:, 0, 1], k[:, 0, 2], k[:, 1, 2] = -axis[:, 2], axis[:, 1], -axis[:, 0]
    k -= np.swapaxes(k, 1, 2)
    s, c = np.sin(angle)[:, None, None], np.cos(angle)[:, None, None]
    r = np.eye(3) + s * k + (1 - c) * (k @ k)  # Rodrigues, an independent construction
    v = rotation_log(r)
    np.testing.assert_allclose(np.linalg.norm(v, axis=1), angle, atol=1e-9)
    same = np.abs(np.einsum("ij,ij->i", v, axis) - angle) < 1e-7
    flipped = np.abs(np.einsum("ij,ij->i", v, axis) + angle) < 1e-7
    assert (same | (flipped & (angle > np.pi - 1e-9))).all()
    assert rot_x(0.0).shape == rot_y(0.0).shape == rot_z(0.0).shape == (3, 3)
