"""The compiled single-target numeric path (:mod:`kinsim.ik.numeric.lm_one`) gives what the numpy
pipeline of :mod:`kinsim.ik.solve` gives for the same target in a batch."""

from __future__ import annotations

import math

import numpy as np
import pytest
from random_dh import random_tables

from kinsim.ik import solve_batch
from kinsim.ik.numeric import lm_one
from kinsim.ik.robot import Robot, load_robot
from kinsim.ik.wrap import LIMIT_SNAP, wrap_into_limits
from kinsim.model.dh import DHRow, DHTable, JointType


def _arms() -> list[Robot]:
    arms = [load_robot("panda"), load_robot("ur5e"), load_robot("planar_3r")]
    for table in random_tables(np.random.default_rng(8), 12):
        arms.append(Robot(table))
    return arms


def test_the_scalar_wrap_is_wrap_into_limits() -> None:
    """Random angles, references and ranges (narrow, wide, beyond 2 pi, values on and
    just outside the limits), revolute and prismatic, with and without a reference."""
    rng = np.random.default_rng(41)
    for trial in range(300):
        n = int(rng.integers(1, 8))
        prismatic = rng.random(n) < 0.2
        lo = rng.uniform(-7.0, 1.0, n)
        hi = lo + rng.choice([0.3, 2.0, 6.0, 9.0], n)
        rows = tuple(
            DHRow(JointType.PRISMATIC if p else JointType.REVOLUTE, 0.0, 0.1, 0.1, 0.0, a, b)
            for p, a, b in zip(prismatic, lo, hi, strict=True)
        )
        robot = Robot(DHTable("wrap", "modified", rows))
        q = rng.uniform(-15.0, 15.0, (1, 8, n))
        edge = rng.integers(0, n, 8)
        q[0, np.arange(8), edge] = np.where(
            rng.random(8) < 0.5, lo[edge] - 0.5 * LIMIT_SNAP, hi[edge] + 3 * LIMIT_SNAP
        )
        ref = rng.uniform(-10.0, 10.0, (1, n)) if trial % 2 else None
        want = wrap_into_limits(robot, q, ref)
        params = np.array([[0.0, 0.0, 0.0, 0.0, float(p)] for p in prismatic])
        limits = np.ascontiguousarray(robot.limits, dtype=float)
        for k in range(8):
            got = q[0, k].copy()
            lm_one.wrap(
                params, limits, got, np.zeros(n) if ref is None else ref[0], ref is not None
            )
            np.testing.assert_allclose(got, want[0, k], rtol=0, atol=1e-12)


@pytest.mark.parametrize("with_ref", [False, True])
def test_one_target_equals_the_batch_pipeline(with_ref: bool) -> None:
    rng = np.random.default_rng(43 + with_ref)
    for robot in _arms():
        q0 = robot.random_q(6, rng)
        targets = robot.fk(q0)
        targets[5, :3, 3] += 10.0 * robot.reach + 1.0  # out of reach
        refs = robot.random_q(6, rng)
        for m in range(6):
            ref = refs[m] if with_ref else None
            one = solve_batch(robot, targets[m : m + 1], q_ref=ref, method="numeric", restarts=4)
            pair = solve_batch(
                robot, np.stack([targets[m]] * 2), q_ref=ref, method="numeric", restarts=4
            )
            for key in ("valid", "exists", "reachable", "singular"):
                assert np.array_equal(getattr(one, key)[0], getattr(pair, key)[0]), key
            for key in ("q", "position_error", "rotation_error"):
                np.testing.assert_allclose(
                    getattr(one, key)[0], getattr(pair, key)[0], rtol=0, atol=1e-12
                )
            assert one.method == pair.method == "numeric"
            assert one.branches == ("numeric",)


def test_one_target_is_verified_by_fk() -> None:
    robot = load_robot("panda")
    rng = np.random.default_rng(47)
    q0 = robot.random_q(50, rng)
    for q, t in zip(q0, robot.fk(q0), strict=True):
        b = solve_batch(robot, t[None], q_ref=q + 0.1, method="numeric", restarts=8)
        assert b.reachable[0]
        got = robot.fk(b.q[0, 0])
        assert np.abs(got[:3, 3] - t[:3, 3]).max() <= 1e-9
        assert robot.within_limits(b.q[0, 0])
        assert abs(b.position_error[0, 0] - np.linalg.norm(got[:3, 3] - t[:3, 3])) <= 1e-12
        assert math.isfinite(b.rotation_error[0, 0])
