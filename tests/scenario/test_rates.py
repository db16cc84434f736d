"""Rates along a run: differences against analytic derivatives, MuJoCo-style Euler
states, the tool's rates against differences of FK, and the limits' breaches."""

from __future__ import annotations

import math

import numpy as np
import pytest

from kinsim.ik.robot import load_robot
from kinsim.scenario.rates import (
    breaches,
    commanded_joint_rates,
    simulated_joint_rates,
    tool_rates,
)
from kinsim.scenario.trajectory import TimeScaling, joint_path, sample_times


def test_commanded_rates_of_a_quintic_joint_path_match_the_analytic_ones() -> None:
    # q = q0 + dq s(t / T), s = 10 u^3 - 15 u^4 + 6 u^5: s' = 30 u^2 (1 - u)^2 / T,
    # s'' = 60 u (1 - u) (1 - 2 u) / T^2, s''' = 60 (1 - 6 u + 6 u^2) / T^3 (by hand).
    dt, duration = 1e-3, 2.0
    t = sample_times(duration, dt)
    q0, q1 = np.array([0.1, -0.4, 0.9]), np.array([1.2, 0.3, -0.5])
    q = joint_path(t, duration, [q0, q1], TimeScaling.QUINTIC)
    qd, qdd, qddd = commanded_joint_rates(q, dt)
    u = t / duration
    dq = q1 - q0
    want = (
        np.outer(30 * u**2 * (1 - u) ** 2 / duration, dq),
        np.outer(60 * u * (1 - u) * (1 - 2 * u) / duration**2, dq),
        np.outer(60 * (1 - 6 * u + 6 * u**2) / duration**3, dq),
    )
    inner = slice(3, -3)
    # Central differences err by dt^2 / 6 times the next derivative (a first difference),
    # each nested difference adding its own; the 4th and 5th derivatives of s are
    # 60 (12 u - 6) / T^4 and 720 / T^5.
    d4 = 360.0 / duration**4 * np.abs(dq).max()
    d5 = 720.0 / duration**5 * np.abs(dq).max()
    bounds = (
        dt**2 / 6 * np.abs(want[2]).max(),
        dt**2 * (1 / 6 + 1 / 6) * d4,
        dt**2 * (1 / 6 + 1 / 6 + 1 / 6) * d5,
    )
    # Plus the samples' rounding, amplified by dt^-k in a k-th difference.
    rounding = 8 * np.finfo(float).eps * np.abs(q).max()
    for k, (got, exact, bound) in enumerate(zip((qd, qdd, qddd), want, bounds, strict=True)):
        assert np.abs(got[inner] - exact[inner]).max() <= bound + rounding / dt ** (k + 1)


def test_a_jump_has_no_finite_rate_and_breaks_the_limit_there() -> None:
    dt = 0.01
    t = sample_times(1.0, dt)
    q = np.zeros((len(t), 2))
    q[60:, 1] = 1.0  # a step: a branch switch in joint space
    rates = commanded_joint_rates(q, dt)
    assert np.isinf(rates[0][59:61, 1]).all()
    assert np.isfinite(rates[0][:, 0]).all()
    limits = np.array([[1.0, 10.0, 100.0], [1.0, math.inf, math.inf]])
    found = breaches(rates, limits, t, ("a", "b"), np.array([False, False]))
    assert [(b.kind, b.joint) for b in found] == [("velocity", "b")]
    assert found[0].time == t[59]
    assert "b at t = 0.59 s" in found[0].reason()
    assert "rad/s" in found[0].reason()


def test_simulated_rates_recover_an_euler_integrators_accelerations() -> None:
    dt = 2e-3
    rng = np.random.default_rng(3)
    qacc = rng.normal(size=(500, 4))
    qvel = np.vstack([np.zeros((1, 4)), np.cumsum(qacc[:-1] * dt, axis=0)])
    qd, qdd, qddd = simulated_joint_rates(qvel, dt)
    np.testing.assert_array_equal(qd, qvel)
    np.testing.assert_allclose(qdd[:-1], qacc[:-1], atol=1e-9)
    assert np.isfinite(qddd).all()


def test_tool_rates_match_differences_of_fk() -> None:
    robot = load_robot("ur5e")
    dt = 1e-3
    t = sample_times(1.0, dt)
    rng = np.random.default_rng(8)
    a, b = robot.random_q(2, rng)
    q = joint_path(t, 1.0, [a, b], TimeScaling.QUINTIC)
    qd, qdd, _ = commanded_joint_rates(q, dt)
    speed, acc, jerk = tool_rates(robot, q, qd, qdd, dt)
    p = robot.fk(q)[:, :3, 3]
    v = np.gradient(p, dt, axis=0)
    acc_fd = np.gradient(v, dt, axis=0)
    inner = slice(5, -5)
    scale_v, scale_a = np.abs(speed).max(), np.abs(acc).max()
    assert np.abs(np.linalg.norm(v, axis=1) - speed)[inner].max() <= 1e-4 * scale_v
    assert np.abs(np.linalg.norm(acc_fd, axis=1) - acc)[inner].max() <= 1e-3 * scale_a
    assert np.isfinite(jerk).all()


def test_nan_rates_are_breaches_and_unlimited_kinds_are_not_judged() -> None:
    t = np.arange(5) * 0.1
    rate = np.zeros((5, 1))
    rate[2] = np.nan
    rates = (rate, np.full((5, 1), 1e9), np.zeros((5, 1)))
    found = breaches(rates, np.array([[1.0, math.inf, 1.0]]), t, ("j",), np.array([True]))
    assert [(b.kind, b.time) for b in found] == [("velocity", 0.2)]
    assert "m/s" in found[0].reason()


@pytest.mark.parametrize("name", ["puma560", "stanford", "ur5e", "panda", "planar_rpr"])
def test_tool_velocity_is_the_derivative_of_the_tool_point(name: str) -> None:
    """The velocity of the one-call helper (an acceleration at rest) against central
    differences of FK along qd, and its acceleration against robot.accelerations."""
    from kinsim.scenario.rates import tool_velocity_acceleration

    robot = load_robot(name)
    rng = np.random.default_rng(7)
    lo, hi = np.asarray(robot.limits).T
    q = rng.uniform(lo, hi, (1000, robot.dof))
    qd, qdd = rng.normal(size=q.shape), rng.normal(size=q.shape)
    v, a = tool_velocity_acceleration(robot, q, qd, qdd)
    h = 1e-6
    fd = (robot.fk(q + h * qd)[:, :3, 3] - robot.fk(q - h * qd)[:, :3, 3]) / (2 * h)
    assert np.abs(v - fd).max() <= 1e-7
    np.testing.assert_array_equal(a, robot.accelerations(q, qd, qdd)[:, -1, :3])


@pytest.mark.parametrize("name", ["puma560", "stanford", "ur5e", "panda", "planar_rpr"])
@pytest.mark.parametrize("n", [7, 1030, 5000])  # one thread, and threaded past 2,048
def test_tool_motion_is_two_acceleration_walks_bit_for_bit(name: str, n: int) -> None:
    """The one-walk kernel a run's rates use gives the numbers of robot.accelerations
    called twice (at rest with qdd = qd, then qd, qdd), signs of zeros included."""
    from kinsim.scenario.rates import tool_velocity_acceleration

    robot = load_robot(name)
    rng = np.random.default_rng(11)
    q = robot.random_q(n, rng)
    qd, qdd = 3.0 * rng.normal(size=q.shape), 30.0 * rng.normal(size=q.shape)
    qd[::5] = 0.0
    v, a = tool_velocity_acceleration(robot, q, qd, qdd)
    v_ref = robot.accelerations(q, np.zeros_like(qd), qd)[:, -1, :3]
    a_ref = robot.accelerations(q, qd, qdd)[:, -1, :3]
    for got, ref in ((v, v_ref), (a, a_ref)):
        np.testing.assert_array_equal(got, ref)
        np.testing.assert_array_equal(np.signbit(got), np.signbit(ref))
