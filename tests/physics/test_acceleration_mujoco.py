"""Acceleration kinematics against MuJoCo's own: mj_objectAcceleration at every site."""

from __future__ import annotations

import numpy as np
import pytest

from kinsim.ik.robot import Robot, load_robot
from kinsim.model.catalog import builtin_robot_names
from kinsim.model.dh import Convention, DHTable
from kinsim.physics import serial_model as km
from kinsim.physics.engine import mujoco
from kinsim.physics.xml import to_xml

N = 1000


def _tables() -> list[DHTable]:
    """Every built-in arm, and each in the other convention (prismatic joints included)."""
    out = []
    for name in builtin_robot_names():
        table = load_robot(name).table
        out.append(table)
        other = (
            table.to_standard() if table.convention is Convention.MODIFIED else table.to_modified()
        )
        out.append(other)
    return out


@pytest.mark.parametrize("table", _tables(), ids=lambda t: f"{t.name}-{t.convention.value}")
def test_frame_and_tool_accelerations_match_mujoco(table: DHTable) -> None:
    robot = Robot(table)
    model = mujoco.MjModel.from_xml_string(to_xml(km.robot_model(robot).root))
    model.opt.gravity[:] = 0.0  # MuJoCo's cacc includes -g: kinematics only here
    data = mujoco.MjData(model)
    rng = np.random.default_rng(len(table.rows) + 100 * table.convention.value.count("s"))
    q = robot.random_q(N, rng)
    qd = rng.normal(scale=2.0, size=q.shape)
    qdd = rng.normal(scale=5.0, size=q.shape)
    acc = robot.accelerations(q, qd, qdd)
    sites = [model.site(f"frame{k}").id for k in range(robot.dof + 1)] + [model.site("tool").id]
    res = np.zeros(6)
    worst = 0.0
    for i in range(N):
        data.qpos[:], data.qvel[:] = q[i], qd[i]
        mujoco.mj_fwdPosition(model, data)
        mujoco.mj_fwdVelocity(model, data)
        data.qacc[:] = qdd[i]
        mujoco.mj_rnePostConstraint(model, data)  # cacc from the given qacc
        for k, site in enumerate(sites):
            # World-oriented [rot; lin] at the site: the classical linear acceleration.
            mujoco.mj_objectAcceleration(model, data, mujoco.mjtObj.mjOBJ_SITE, site, res, 0)
            worst = max(worst, float(np.abs(res[3:] - acc[i, k, :3]).max()))
            worst = max(worst, float(np.abs(res[:3] - acc[i, k, 3:]).max()))
    scale = float(np.abs(acc).max())
    assert worst <= 1e-12 * max(scale, 1.0), f"worst {worst:.2e} of {scale:.2e}"
