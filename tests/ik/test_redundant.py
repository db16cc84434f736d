"""7-joint arms as families of closed forms: completeness at the own q7, independent
counts by the numeric solver, the tool fixed along the self-motion, bad input."""

from __future__ import annotations

import math

import numpy as np
import pytest

from kinsim.errors import ParameterError, TargetError
from kinsim.ik import solve
from kinsim.ik.redundancy.redundant import redundancy
from kinsim.ik.robot import Robot, load_robot
from kinsim.model.dh import DHRow, DHTable, JointType
from kinsim.model.transforms import pose_error


def _gap(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    d = np.remainder(a - b + np.pi, 2 * np.pi) - np.pi
    return np.abs(d).max(axis=-1)


def test_panda_original_is_among_the_solutions_at_its_own_q7() -> None:
    robot = load_robot("panda")
    red = redundancy(robot)
    assert red is not None
    assert red.joint == 6
    assert red.method == "closed-form:spherical_wrist_intersecting-reversed|q7"
    rng = np.random.default_rng(2024)
    q = robot.random_q(10_000, rng)
    targets = robot.fk(q)
    found = 0
    worst = 0.0
    for i in range(len(q)):
        sm = robot.ik_redundant(targets[i], q[i, 6])
        found += bool(((_gap(sm.q[0], q[i]) < 1e-6) & sm.valid[0]).any())
        if i % 10 == 0 and sm.exists.any():
            # An independent check: the table's numpy FK.
            err = pose_error(robot.fk(sm.q[0][sm.exists[0]]), targets[i])
            worst = max(worst, float(err.position.max()), float(err.rotation.max()))
    assert found / len(q) >= 0.999, f"{len(q) - found} of {len(q)} originals missing"
    assert worst <= 1e-9


def test_every_numeric_solution_lies_on_the_self_motion() -> None:
    # The numeric solver, from 72 seeds, finds solutions anywhere on the self-motion: each
    # one must be among the closed-form solutions at its own q7.
    robot = load_robot("panda")
    rng = np.random.default_rng(5)
    checked = 0
    for q in robot.random_q(8, rng):
        target = robot.fk(q)
        numeric = solve(robot, target, method="numeric")
        for sol in numeric.q:
            sm = robot.ik_redundant(target, sol[6])
            assert (_gap(sm.q[0][sm.exists[0]], sol) < 1e-6).any()
            checked += 1
    assert checked >= 16


def test_self_motion_holds_the_tool_and_spans_the_range() -> None:
    robot = load_robot("panda")
    q = robot.random_q(1, np.random.default_rng(9))[0]
    target = robot.fk(q)
    sm = robot.self_motion(target, samples=181)
    lo, hi = robot.limits[6]
    np.testing.assert_allclose(sm.values[[0, -1]], [lo, hi])
    assert sm.q.shape == (181, 8, 7)
    assert sm.valid.any()
    v, k = np.nonzero(sm.valid)
    err = pose_error(robot.fk(sm.q[v, k]), target)
    assert max(err.position.max(), err.rotation.max()) <= 1e-9
    assert robot.within_limits(sm.q[v, k]).all()
    np.testing.assert_array_equal(sm.q[v, k, 6], sm.values[v])
    assert len(set(sm.branches)) == 8


def _seven_joint_arm(rng: np.random.Generator) -> Robot:
    """A random spherical-wrist arm with one more joint after the wrist (random line)."""
    deg = math.pi / 180
    r = JointType.REVOLUTE
    geo = [
        (0.0, 0.0, rng.uniform(0.1, 0.4)),
        (-90 * deg, 0.0, 0.0),
        (rng.uniform(30, 150) * deg, rng.uniform(0.2, 0.5), rng.uniform(-0.1, 0.1)),
        (rng.uniform(30, 150) * deg, rng.uniform(-0.1, 0.1), rng.uniform(0.2, 0.5)),
        (90 * deg, 0.0, 0.0),
        (-90 * deg, 0.0, rng.uniform(0.0, 0.1)),
        (rng.uniform(20, 160) * deg, rng.uniform(0.02, 0.1), rng.uniform(0.0, 0.1)),
    ]
    rows = tuple(
        DHRow(r, alpha=al, a=a, d=d, theta=rng.uniform(-1, 1), lower=-math.pi, upper=math.pi)
        for al, a, d in geo
    )
    return Robot(DHTable("seven", "modified", rows))


@pytest.mark.slow
def test_random_seven_joint_arms_are_complete() -> None:
    rng = np.random.default_rng(31)
    found = total = 0
    for _ in range(60):
        robot = _seven_joint_arm(rng)
        red = redundancy(robot)
        assert red is not None
        q = robot.random_q(20, rng)
        for qi, target in zip(q, robot.fk(q), strict=True):
            sm = robot.ik_redundant(target, qi[red.joint])
            found += bool(((_gap(sm.q[0], qi) < 1e-6) & sm.valid[0]).any())
            total += 1
    assert found / total >= 0.999


def test_bad_input() -> None:
    panda = load_robot("panda")
    target = panda.fk(np.zeros(7))
    with pytest.raises(ParameterError, match="no closed form"):
        load_robot("puma560").ik_redundant(np.eye(4), 0.0)
    with pytest.raises(ParameterError, match="finite"):
        panda.ik_redundant(target, [0.0, math.nan])
    bad = target.copy()
    bad[0, 0] = 2.0
    with pytest.raises(TargetError):
        panda.ik_redundant(bad, 0.0)
    with pytest.raises(ParameterError, match="at least 2"):
        panda.self_motion(target, samples=1)
    with pytest.raises(ParameterError, match="q_ref"):
        panda.ik_redundant(target, 0.0, q_ref=np.zeros(6))
    outside = panda.ik_redundant(target, panda.limits[6, 1] + 0.5)
    assert not outside.valid.any()  # a value beyond the joint's range is never valid


def test_paths_over_the_self_motion() -> None:
    from kinsim.ik.redundant_path import RedundantRobot, sweep

    panda = load_robot("panda")
    q = np.array([0.0, -0.5, 0.0, -2.0, 0.0, 1.6, 0.8])
    target = panda.fk(q)
    values = np.linspace(-2.5, 2.5, 200)
    ps = sweep(panda, target, values)
    assert ps.q.shape == (200, 8, 7)
    t, k = np.nonzero(ps.valid)
    np.testing.assert_allclose(ps.q[t, k, 6], values[t])
    err = pose_error(panda.fk(ps.q[t, k]), target)
    assert max(err.position.max(), err.rotation.max()) <= 1e-9
    grid = np.radians(np.arange(-160.0, 161.0, 20.0))
    arm = RedundantRobot(panda.table, grid)
    line = np.repeat(target[None], 50, axis=0)
    line[:, 0, 3] += np.linspace(0.0, 0.1, 50)
    sol = arm.solve_path(line, q)
    assert sol.q.shape == (50, len(grid) * 8, 7)
    assert sol.valid.any(axis=1).all()
    assert len(sol.labels) == len(grid) * 8
    assert sol.labels[0].startswith("joint7=-160deg/")
    t, k = np.nonzero(sol.valid)
    err = pose_error(panda.fk(sol.q[t, k]), line[t])
    assert max(err.position.max(), err.rotation.max()) <= 1e-9
    with pytest.raises(ParameterError):
        RedundantRobot(load_robot("puma560").table, grid)
