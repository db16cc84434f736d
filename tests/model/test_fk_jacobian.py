"""Robot.fk_jacobian: one walk of the chain gives exactly what fk and jacobian give."""

import numpy as np
import pytest

from kinsim.ik.robot import load_robot
from kinsim.model.catalog import builtin_robot_names


@pytest.mark.parametrize("name", builtin_robot_names())
def test_fk_jacobian_equals_fk_and_jacobian(name: str) -> None:
    robot = load_robot(name)
    q = robot.random_q(9000, np.random.default_rng(3)).reshape(3, 3000, robot.dof)
    pose, jac = robot.fk_jacobian(q)
    assert pose.shape == (3, 3000, 4, 4)
    assert jac.shape == (3, 3000, 6, robot.dof)
    np.testing.assert_array_equal(pose, robot.fk(q))
    np.testing.assert_array_equal(jac, robot.jacobian(q))
