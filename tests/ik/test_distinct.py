"""IK solution sets hold distinct arm configurations: none two equal modulo 2 pi."""

import numpy as np
import pytest

from kinsim.ik.robot import load_robot


@pytest.mark.parametrize("name", ["ur5e", "puma560", "panda"])
def test_no_two_solutions_are_the_same_configuration(name: str) -> None:
    robot = load_robot(name)
    rng = np.random.default_rng(11)
    revolute = ~robot.prismatic
    for q in robot.random_q(6, rng):
        sol = robot.ik(robot.fk(q), q_ref=q)
        assert len(sol.q) >= 1
        # The original configuration is found (as itself: it is nearest to q_ref).
        np.testing.assert_allclose(sol.q[0], q, atol=1e-7)
        gap = sol.all_q[:, None, :] - sol.all_q[None, :, :]
        gap = np.where(revolute, np.abs((gap + np.pi) % (2 * np.pi) - np.pi), np.abs(gap))
        far = gap.max(axis=-1) + np.eye(len(sol.all_q)) * 1e9
        assert far.min() > 1e-6, f"{name}: two solutions differ only by 2 pi"
