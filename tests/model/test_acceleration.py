"""Acceleration kinematics against finite differences of the Jacobian and of FK."""

from __future__ import annotations

import numpy as np
import pytest

from kinsim.errors import ShapeError
from kinsim.ik.robot import Robot, load_robot
from kinsim.model.catalog import builtin_robot_names
from kinsim.model.transforms import rotation_log

SERIAL = builtin_robot_names()


@pytest.mark.parametrize("name", SERIAL)
def test_tool_acceleration_is_j_qdd_plus_jdot_qd(name: str) -> None:
    robot = load_robot(name)
    rng = np.random.default_rng(3)
    q = robot.random_q(1000, rng)
    qd, qdd = rng.normal(size=q.shape), rng.normal(size=q.shape)
    acc = robot.accelerations(q, qd, qdd)[:, -1]
    h = 1e-6
    jdot = (robot.jacobian(q + h * qd) - robot.jacobian(q - h * qd)) / (2 * h)
    want = np.einsum("nij,nj->ni", robot.jacobian(q), qdd) + np.einsum("nij,nj->ni", jdot, qd)
    np.testing.assert_allclose(acc, want, atol=1e-7)
    # At rest the acceleration is J qdd exactly: no velocity terms.
    still = robot.accelerations(q, np.zeros_like(q), qdd)[:, -1]
    np.testing.assert_allclose(still, np.einsum("nij,nj->ni", robot.jacobian(q), qdd), atol=1e-12)


@pytest.mark.parametrize("name", SERIAL)
def test_every_frame_against_second_differences_of_fk(name: str) -> None:
    # Along q(t) = q + qd t + qdd t^2 / 2: positions' second difference is the classical
    # acceleration; the angular acceleration is the rate of the angular velocity.
    robot = load_robot(name)
    rng = np.random.default_rng(4)
    q = robot.random_q(300, rng)
    qd, qdd = rng.normal(size=q.shape), rng.normal(size=q.shape)
    acc = robot.accelerations(q, qd, qdd)
    t = 1e-4

    def frames(s: float) -> np.ndarray:
        qs = q + qd * s + 0.5 * qdd * s * s
        return np.concatenate([robot.fk_all(qs), robot.fk(qs)[:, None]], axis=1)

    before, now, after = frames(-t), frames(0.0), frames(t)
    lin = (after[..., :3, 3] - 2 * now[..., :3, 3] + before[..., :3, 3]) / t**2
    np.testing.assert_allclose(acc[..., :3], lin, atol=5e-6)

    def omega(s: float) -> np.ndarray:
        # World angular velocity from a central difference of the rotations at time s.
        h = 1e-5
        a, b = frames(s - h)[..., :3, :3], frames(s + h)[..., :3, :3]
        return rotation_log(b @ np.swapaxes(a, -1, -2)) / (2 * h)

    dw = (omega(t) - omega(-t)) / (2 * t)
    np.testing.assert_allclose(acc[..., 3:], dw, atol=5e-4)


def test_shapes_are_checked() -> None:
    robot = load_robot("puma560")
    assert robot.accelerations(np.zeros(6), np.zeros(6), np.zeros(6)).shape == (8, 6)
    assert robot.accelerations(np.zeros((4, 3, 6)), *[np.zeros((4, 3, 6))] * 2).shape == (
        4,
        3,
        8,
        6,
    )
    with pytest.raises(ShapeError):
        robot.accelerations(np.zeros(6), np.zeros(5), np.zeros(6))
    with pytest.raises(ShapeError):
        robot.accelerations(np.zeros(6), np.zeros((2, 6)), np.zeros(6))
    assert isinstance(robot, Robot)


@pytest.mark.parametrize(
    "name", ["puma560", "stanford", "ur5e", "panda", "planar_3r", "planar_rpr"]
)
def test_manipulability_from_the_acceleration_kernel(name: str) -> None:
    """Once the kernel is loaded, manipulability takes its Jacobian columns from it; the
    measure equals the product of the singular values of the (finite-difference tested)
    geometric Jacobian."""
    robot = load_robot(name)
    rng = np.random.default_rng(11)
    lo, hi = np.asarray(robot.limits).T
    q = rng.uniform(lo, hi, (2, 250, robot.dof))
    before = robot.manipulability(q)  # numpy Jacobian: the kernel is not loaded yet
    robot.accelerations(q[0, :1], q[0, :1], q[0, :1])
    after = robot.manipulability(q)
    reference = np.prod(np.linalg.svd(robot.jacobian(q), compute_uv=False), axis=-1)
    assert after.shape == before.shape == (2, 250)
    np.testing.assert_allclose(before, reference, rtol=0, atol=1e-15)
    np.testing.assert_allclose(after, reference, rtol=1e-12, atol=1e-15)
    assert robot.manipulability(np.zeros((0, robot.dof))).shape == (0,)
