"""Torques against an independent reference: a recursive Newton–Euler written here, in
Craig's modified-DH form, from the model file's link masses, centres of mass and inertias
(plus the rotor inertia and viscous friction each joint carries), against MuJoCo's
``mj_inverse`` of the generated model, to 1e-9 N m on seeded random states."""

from __future__ import annotations

import numpy as np
import pytest

import kinsim
from kinsim.physics.harness import Simulation

G = np.array([0.0, 0.0, -9.81])


def _rot_x(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def _rot_z(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def rnea(table: object, base: np.ndarray, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray):
    """Joint torques of a revolute modified-DH arm (Craig 2005, section 6.5)."""
    rows = table.to_modified().rows  # type: ignore[attr-defined]
    n = len(rows)
    z = np.array([0.0, 0.0, 1.0])
    rot, pos = [], []
    for i, r in enumerate(rows):
        rot.append(_rot_x(r.alpha) @ _rot_z(r.theta + q[i]))  # parent_R_i
        pos.append(_rot_x(r.alpha) @ np.array([r.a, 0.0, 0.0]) + rot[-1] @ np.array([0, 0, r.d]))
    w = np.zeros(3)
    dw = np.zeros(3)
    dv = -base[:3, :3].T @ G  # base frame: gravity as an upward acceleration
    forces, moments, coms = [], [], []
    for i, r in enumerate(rows):
        rt = rot[i].T
        w_new = rt @ w + qd[i] * z
        dw_new = rt @ dw + np.cross(rt @ w, qd[i] * z) + qdd[i] * z
        dv = rt @ (np.cross(dw, pos[i]) + np.cross(w, np.cross(w, pos[i])) + dv)
        w, dw = w_new, dw_new
        link = r.link
        c = np.array(link.com)
        inertia = np.asarray(link.matrix)
        dvc = np.cross(dw, c) + np.cross(w, np.cross(w, c)) + dv
        forces.append(link.mass * dvc)
        moments.append(inertia @ dw + np.cross(w, inertia @ w))
        coms.append(c)
    tau = np.zeros(n)
    f = np.zeros(3)
    m = np.zeros(3)
    for i in reversed(range(n)):
        if i + 1 < n:
            r_next, p_next = rot[i + 1], pos[i + 1]
            f_next, m_next = f, m
        else:
            r_next, p_next = np.eye(3), np.zeros(3)
            f_next, m_next = np.zeros(3), np.zeros(3)
        f = r_next @ f_next + forces[i]
        m = moments[i] + r_next @ m_next + np.cross(coms[i], forces[i])
        m += np.cross(p_next, r_next @ f_next)
        row = rows[i]
        armature = row.armature or 0.0
        tau[i] = m[2] + armature * qdd[i] + row.damping * qd[i]
    return tau


@pytest.mark.slow
@pytest.mark.parametrize("name", ["ur5e", "panda", "puma560"])
def test_inverse_dynamics_equals_newton_euler(name: str) -> None:
    robot = kinsim.load_robot(name)
    table = robot.table
    assert table.has_dynamics
    sim = Simulation(robot)
    rng = np.random.default_rng(3)
    q = robot.random_q(50, rng)
    qd = rng.uniform(-1.5, 1.5, q.shape)
    qdd = rng.uniform(-3.0, 3.0, q.shape)
    got = sim.inverse_dynamics(q, qd, qdd)
    base = table.base.matrix
    want = np.array([rnea(table, base, *state) for state in zip(q, qd, qdd, strict=True)])
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-9)
    # Gravity alone is a sizeable part of it: the comparison sees the masses.
    assert np.abs(want).max() > 1.0


@pytest.mark.slow
def test_motor_limit_is_enforced_in_mujoco() -> None:
    """The joint's limit clamps servo, feed-forward and gravity together."""
    robot = kinsim.load_robot("ur5e")
    sim = Simulation(robot)
    np.testing.assert_array_equal(sim.torque_limits, [150, 150, 150, 28, 28, 28])
    t = np.arange(200) * sim.settings.timestep
    q0 = np.array([0.0, -1.57, 0.0, -1.57, 0.0, 0.0])
    q = np.tile(q0, (len(t), 1))
    q[:, 1] += 0.5 * np.sin(40 * t)  # far beyond what 150 N m can drive
    trace = sim.run(t, q)
    assert trace.torque is not None
    assert trace.torque_needed is not None
    assert np.abs(trace.torque).max() <= 150.0 + 1e-9
    assert np.abs(trace.torque_needed[:, 1]).max() > 150.0
