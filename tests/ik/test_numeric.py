"""Numeric IK: solve rate and FK(IK(T)) = T for the UR5e (asked for numeric: it has a
closed form) and the 7-DOF Panda, seeding, boundary targets."""

from __future__ import annotations

import numpy as np
import pytest

from kinsim.ik import solve, solve_batch
from kinsim.ik.robot import load_robot
from kinsim.ik.solve import Method
from kinsim.model.transforms import pose_error

N = 1000


@pytest.mark.parametrize("name", ["ur5e", "panda"])
def test_numeric_batch_solves_random_reachable_targets(name: str) -> None:
    robot = load_robot(name)
    rng = np.random.default_rng(2024)
    q = robot.random_q(N, rng)
    targets = robot.fk(q)
    batch = solve_batch(robot, targets, method="numeric")
    assert batch.method == "numeric"
    assert batch.branches == ("numeric",)
    rate = batch.valid[:, 0].mean()
    assert rate >= 0.995, f"solve rate {rate:.4f}"
    ok = batch.valid[:, 0]
    err = pose_error(robot.fk(batch.q[ok, 0]), targets[ok])
    assert err.position.max() <= 1e-9
    assert err.rotation.max() <= 1e-9
    assert robot.within_limits(batch.q[ok, 0]).all()
    assert np.isfinite(batch.q).all()


def test_q_ref_is_the_first_seed_so_paths_stay_continuous() -> None:
    robot = load_robot("panda")
    rng = np.random.default_rng(4)
    q = robot.random_q(200, rng)
    nearby = q + rng.normal(scale=1e-3, size=q.shape)
    batch = solve_batch(robot, robot.fk(nearby), q_ref=q)
    ok = batch.valid[:, 0]
    assert ok.mean() > 0.99
    # Redundant arm: the solution found from q_ref stays next to it.
    assert np.abs(batch.q[ok, 0] - q[ok]).max() < 0.05


def test_single_target_returns_distinct_solutions_and_is_reproducible() -> None:
    robot = load_robot("ur5e")
    q = np.array([0.3, -1.2, 1.4, -0.5, 1.1, 0.2])
    target = robot.fk(q)
    a = solve(robot, target, method="numeric")
    b = solve(robot, target, method="numeric")
    assert a.method == "numeric"
    assert a.reachable
    assert a.q.shape[0] >= 2
    assert np.array_equal(a.q, b.q)
    for i in range(a.q.shape[0]):
        for j in range(i + 1, a.q.shape[0]):
            assert np.abs(a.q[i] - a.q[j]).max() > 1e-7
    err = pose_error(robot.fk(a.q), target)
    assert err.position.max() <= 1e-9
    assert err.rotation.max() <= 1e-9
    near = solve(robot, target, q_ref=q, method="numeric")
    np.testing.assert_allclose(near.q[0], q, atol=1e-8)


def test_closed_form_robots_can_be_solved_numerically_too() -> None:
    robot = load_robot("puma560")
    rng = np.random.default_rng(6)
    q = robot.random_q(300, rng)
    batch = solve_batch(robot, robot.fk(q), method="numeric")
    assert batch.method == "numeric"
    assert batch.valid[:, 0].mean() >= 0.99


@pytest.mark.parametrize("method", ["numeric", "closed-form"])
def test_boundary_targets_of_the_ur5e_converge(method: Method) -> None:
    # theta_3 = 0: the arm is stretched, the target on the workspace boundary, J singular;
    # on a 45 deg grid many also have theta_5 = 0 (axis 6 parallel to 2-4: a free angle).
    robot = load_robot("ur5e")
    rng = np.random.default_rng(31)
    q = np.round(robot.random_q(60, rng) / (np.pi / 4)) * (np.pi / 4)
    q[:, 2] = 0.0
    targets = robot.fk(q)
    batch = solve_batch(robot, targets, method=method)
    assert batch.reachable.all()
    mi, ki = np.nonzero(batch.valid)
    err = pose_error(robot.fk(batch.q[mi, ki]), targets[mi])
    assert err.position.max() <= 1e-9
    assert err.rotation.max() <= 1e-9
