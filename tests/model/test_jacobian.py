"""The geometric Jacobian against central finite differences of FK, for R and P joints.

Linear rows: d(p_tool)/dq. Angular rows: vee(dR/dq R^T). Both in the world frame, at the
tool point. Many seeded random configurations per built-in robot and random DH tables.
"""

from __future__ import annotations

import numpy as np
import pytest

import kinsim
from kinsim.model.dh import Convention, DHRow, DHTable, Frame, JointType

H = 1e-3
# Five-point central differences: truncation ~H^4/30 |d5f/dq5| ~ 3e-14 and rounding
# ~1.5 eps/H ~ 3e-13, both per metre of reach; the random tables reach up to ~10 m.
TOL = 1e-11
BUILTINS = ["panda", "planar_3r", "planar_rpr", "puma560", "stanford", "ur5e"]


def fd_jacobian(robot: kinsim.Robot, q: np.ndarray) -> np.ndarray:
    """Five-point central-difference geometric Jacobian, ``(N, 6, n)``, in one FK call."""
    n = q.shape[1]
    step = H * np.eye(n)
    offsets = (2.0, 1.0, -1.0, -2.0)
    q_k = np.concatenate([q[:, None, :] + k * step for k in offsets], axis=1)
    t = robot.fk(q_k).reshape(q.shape[0], 4, n, 4, 4)
    t0 = robot.fk(q)
    weights = np.array([-1.0, 8.0, -8.0, 1.0]) / (12 * H)
    t_dot = np.einsum("k,nkjab->njab", weights, t)  # dT/dq_j, (N, n, 4, 4)
    v = t_dot[..., :3, 3]
    omega = t_dot[..., :3, :3] @ np.swapaxes(t0[:, None, :3, :3], -1, -2)  # skew(w) per joint
    w = 0.5 * np.stack(
        [
            omega[..., 2, 1] - omega[..., 1, 2],
            omega[..., 0, 2] - omega[..., 2, 0],
            omega[..., 1, 0] - omega[..., 0, 1],
        ],
        axis=-1,
    )
    return np.swapaxes(np.concatenate([v, w], axis=-1), -1, -2)


def random_table(rng: np.random.Generator, convention: Convention) -> DHTable:
    n = int(rng.integers(1, 8))
    rows = tuple(
        DHRow(
            JointType.PRISMATIC if rng.random() < 0.35 else JointType.REVOLUTE,
            alpha=float(rng.choice([0.0, np.pi / 2, -np.pi / 2, rng.uniform(-np.pi, np.pi)])),
            a=float(rng.uniform(-1, 1)),
            d=float(rng.uniform(-1, 1)),
            theta=float(rng.uniform(-np.pi, np.pi)),
            lower=-1.0,
            upper=1.0,
        )
        for _ in range(n)
    )
    base = Frame.from_xyz_rpy(rng.uniform(-1, 1, 3), rng.uniform(-np.pi, np.pi, 3))
    tool = Frame.from_xyz_rpy(rng.uniform(-1, 1, 3), rng.uniform(-np.pi, np.pi, 3))
    return DHTable("random", convention, rows, base=base, tool=tool)


@pytest.mark.parametrize("name", BUILTINS)
def test_builtin_jacobian_matches_finite_differences(name: str) -> None:
    robot = kinsim.load_robot(name)
    rng = np.random.default_rng(11)
    q = robot.random_q(1000, rng)
    jac = robot.jacobian(q)
    assert jac.shape == (1000, 6, robot.dof)
    err = np.abs(jac - fd_jacobian(robot, q))
    assert err.max() < TOL, f"{name}: max |J - J_fd| = {err.max():.3g}"


@pytest.mark.parametrize("seed", range(25))
@pytest.mark.parametrize("convention", list(Convention))
def test_random_table_jacobian_matches_finite_differences(
    seed: int, convention: Convention
) -> None:
    rng = np.random.default_rng(1000 + seed)
    robot = kinsim.Robot(random_table(rng, convention))
    q = rng.uniform(-np.pi, np.pi, size=(200, robot.dof))
    err = np.abs(robot.jacobian(q) - fd_jacobian(robot, q))
    assert err.max() < TOL, f"{robot.joint_types}: max |J - J_fd| = {err.max():.3g}"


def test_prismatic_columns_are_pure_translation_along_the_axis() -> None:
    robot = kinsim.load_robot("stanford")
    rng = np.random.default_rng(12)
    q = robot.random_q(1000, rng)
    jac = robot.jacobian(q)
    frames = robot.fk_all(q)
    # Joint 3 slides along z of DH frame 3 (modified convention) and turns nothing.
    np.testing.assert_array_equal(jac[:, 3:, 2], 0.0)
    np.testing.assert_allclose(jac[:, :3, 2], frames[:, 3, :3, 2], rtol=0, atol=1e-15)
    # Revolute columns: angular part is the joint axis, linear part z x (p_tool - o_joint).
    p = robot.fk(q)[:, :3, 3]
    for j in (0, 1, 3, 4, 5):
        z, o = frames[:, j + 1, :3, 2], frames[:, j + 1, :3, 3]
        np.testing.assert_allclose(jac[:, 3:, j], z, rtol=0, atol=1e-15)
        np.testing.assert_allclose(jac[:, :3, j], np.cross(z, p - o), rtol=0, atol=1e-14)


def test_planar_3r_jacobian_by_hand() -> None:
    """Differentiating the lecture's x_e, y_e, phi_e by hand."""
    robot = kinsim.load_robot("planar_3r")
    l1, l2, l3 = 0.5, 0.4, 0.2
    rng = np.random.default_rng(13)
    # More than one kernel block (8192 configurations), so block boundaries are crossed.
    n = 20000
    q = robot.random_q(n, rng)
    t1, t12, t123 = q[:, 0], q[:, 0] + q[:, 1], q.sum(axis=1)
    s1, s12, s123 = np.sin(t1), np.sin(t12), np.sin(t123)
    c1, c12, c123 = np.cos(t1), np.cos(t12), np.cos(t123)
    ref = np.zeros((n, 6, 3))
    ref[:, 0] = np.stack(
        [-l1 * s1 - l2 * s12 - l3 * s123, -l2 * s12 - l3 * s123, -l3 * s123], axis=-1
    )
    ref[:, 1] = np.stack([l1 * c1 + l2 * c12 + l3 * c123, l2 * c12 + l3 * c123, l3 * c123], -1)
    ref[:, 5] = 1.0
    np.testing.assert_allclose(robot.jacobian(q), ref, rtol=0, atol=1e-14)


def test_jacobian_batched_shapes_and_lists() -> None:
    robot = kinsim.load_robot("ur5e")
    rng = np.random.default_rng(14)
    q = robot.random_q(24, rng).reshape(2, 3, 4, 6)
    jac = robot.jacobian(q)
    assert jac.shape == (2, 3, 4, 6, 6)
    np.testing.assert_allclose(jac.reshape(24, 6, 6), robot.jacobian(q.reshape(24, 6)), atol=0)
    single = robot.jacobian(q[1, 2, 3].tolist())
    assert single.shape == (6, 6)
    np.testing.assert_allclose(single, jac[1, 2, 3], atol=1e-15)
