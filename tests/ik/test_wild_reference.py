"""A reference configuration far outside the joint range (degrees given for radians) still
finds every solution within the limits: the ones found for the reference clipped into them."""

from __future__ import annotations

import numpy as np
import pytest

from kinsim.ik.robot import load_robot


@pytest.mark.parametrize("name", ["puma560", "stanford", "planar_3r"])
def test_a_reference_in_degrees_still_finds_the_solutions(name: str) -> None:
    robot = load_robot(name)
    rng = np.random.default_rng(7)
    for q in robot.random_q(40, rng):
        target = robot.fk(q)
        wild = np.where(robot.prismatic, q, np.degrees(q))
        got = robot.ik(target, q_ref=wild)
        plain = robot.ik(target, q_ref=np.clip(wild, robot.limits[:, 0], robot.limits[:, 1]))
        assert got.reachable
        assert robot.within_limits(got.q).all()
        # The same solutions (ordered by distance to the reference as given).
        assert sorted(map(tuple, got.q)) == sorted(map(tuple, plain.q))
        # The configuration the target came from is among the solutions.
        assert np.abs(got.q - q).max(axis=1).min() <= 1e-7
