"""``robot.ik_one`` (one answer, nearest to a reference, with ``success``) and
position-only IK (``position_only=True``, ``robot.ik_position``), checked by FK of the
answer and by hand-derived closed forms, over many seeded random targets (issue 23)."""

from __future__ import annotations

import math

import numpy as np
import pytest

import kinsim
from kinsim.errors import ParameterError, ShapeError, TargetError

SEED = 2323
BUILTINS = ["panda", "planar_3r", "planar_rpr", "puma560", "stanford", "ur5e"]
SPATIAL = ["panda", "puma560", "stanford", "ur5e"]  # reach 3-D positions
CLOSED = ["puma560", "stanford", "ur5e"]  # six joints, closed form
TOL = 1e-9  # the verification's own bound [m], [rad]


def _rotation_angle(r_a: np.ndarray, r_b: np.ndarray) -> float:
    d = r_a.T @ r_b
    return math.acos(min(1.0, max(-1.0, (np.trace(d) - 1.0) / 2.0)))


def _wrapped_gap(robot: kinsim.Robot, a: np.ndarray, b: np.ndarray) -> float:
    gap = a - b
    gap = np.where(robot.prismatic, gap, (gap + np.pi) % (2 * np.pi) - np.pi)
    return float(np.abs(gap).max())


@pytest.mark.parametrize("name", BUILTINS)
def test_ik_one_of_a_reachable_pose_is_verified_by_fk_and_within_limits(name: str) -> None:
    robot = kinsim.load_robot(name)
    rng = np.random.default_rng(SEED)
    q_true = robot.random_q(60, rng)
    for q in q_true:
        target = robot.fk(q)
        ref = robot.random_q(1, rng)[0]
        res = robot.ik_one(target, q_ref=ref)
        assert res.success, res.reason
        assert res.q.shape == (robot.dof,)
        assert not res.q.flags.writeable
        assert robot.within_limits(res.q)
        t = robot.fk(res.q)
        pos = float(np.linalg.norm(t[:3, 3] - target[:3, 3]))
        assert pos <= TOL
        assert _rotation_angle(t[:3, :3], target[:3, :3]) <= 1e-7  # acos: ~sqrt(eps)
        assert res.position_error == pytest.approx(pos, abs=1e-15)
        assert res.rotation_error <= TOL
        assert res.solutions >= 1
        assert res.reason == ""


@pytest.mark.parametrize("name", CLOSED + ["panda"])
def test_ik_one_from_the_true_configuration_returns_it(name: str) -> None:
    """The nearest solution to a configuration that solves the target is itself."""
    robot = kinsim.load_robot(name)
    q_true = robot.random_q(80, np.random.default_rng(SEED))
    worst = 0.0
    for q in q_true:
        res = robot.ik_one(robot.fk(q), q_ref=q)
        assert res.success
        worst = max(worst, _wrapped_gap(robot, res.q, q))
    assert worst <= 1e-6


def test_ik_one_of_the_puma_takes_a_lecture_shoulder_angle() -> None:
    """The seed lecture's (Craig's) closed form: theta_1 = atan2(p_y, p_x) - atan2(d3, +-rho)
    with ``rho = sqrt(p_x^2 + p_y^2 - d3^2)``, ``d3 = d_2 + d_3`` = 0.12446 m (PUMA 560),
    ``p`` the wrist centre; the answer's q1 is one of the two."""
    robot = kinsim.load_robot("puma560")
    rng = np.random.default_rng(SEED)
    d3 = 0.12446
    for q in robot.random_q(100, rng):
        target = robot.fk(q)
        # The wrist centre: the common origin of frames 4-6 (the tool is frame 6 here).
        p = target[:3, 3]
        np.testing.assert_allclose(robot.fk_all(q)[4, :3, 3], p, atol=1e-12)
        rho = math.sqrt(p[0] ** 2 + p[1] ** 2 - d3**2)
        lecture = [math.atan2(p[1], p[0]) - math.atan2(d3, s * rho) for s in (1.0, -1.0)]
        res = robot.ik_one(target, q_ref=robot.random_q(1, rng)[0])
        assert res.success
        gaps = [abs((res.q[0] - t + np.pi) % (2 * np.pi) - np.pi) for t in lecture]
        assert min(gaps) <= 1e-9


def test_ik_one_is_the_nearest_of_every_solution() -> None:
    robot = kinsim.load_robot("puma560")
    rng = np.random.default_rng(SEED)
    for q in robot.random_q(40, rng):
        target = robot.fk(q)
        ref = robot.random_q(1, rng)[0]
        every = robot.ik(target, q_ref=ref)
        res = robot.ik_one(target, q_ref=ref)
        dist = np.linalg.norm(every.q - ref, axis=1)
        assert np.linalg.norm(res.q - ref) == pytest.approx(dist.min(), abs=1e-12)
        assert res.solutions == len(every.q)


def test_ik_one_defaults_to_the_home_configuration() -> None:
    robot = kinsim.load_robot("ur5e")
    home = robot.home_config()
    for q in robot.random_q(20, np.random.default_rng(SEED)):
        target = robot.fk(q)
        assert np.array_equal(robot.ik_one(target).q, robot.ik_one(target, q_ref=home).q)


@pytest.mark.parametrize("name", BUILTINS)
def test_an_unreachable_target_is_a_result_not_an_exception(name: str) -> None:
    robot = kinsim.load_robot(name)
    target = kinsim.transl(0.0, 3.0 * robot.reach + 1.0, 0.0)
    ref = robot.home_config()
    for position_only in (False, True):
        res = robot.ik_one(target, position_only=position_only)
        assert not res.success
        assert res.solutions == 0
        np.testing.assert_array_equal(res.q, ref)  # the reference itself, never NaN
        gap = float(np.linalg.norm(robot.fk(ref)[:3, 3] - target[:3, 3]))
        assert res.position_error == pytest.approx(gap, rel=1e-12)
        assert res.reason
    assert "outside the workspace" in robot.ik_one(target, position_only=True).reason


@pytest.mark.parametrize("name", BUILTINS)  # a planar arm's targets: points of its plane
def test_position_only_answers_are_verified_by_fk(name: str) -> None:
    robot = kinsim.load_robot(name)
    rng = np.random.default_rng(SEED)
    q_true = robot.random_q(300, rng)
    points = robot.fk(q_true)[:, :3, 3]
    got = robot.ik_position(points)
    assert got.q.shape == (300, robot.dof)
    assert got.success.all()
    assert robot.within_limits(got.q).all()
    fk_points = robot.fk(got.q)[:, :3, 3]
    err = np.linalg.norm(fk_points - points, axis=-1)
    assert err.max() <= TOL
    np.testing.assert_allclose(got.position_error, err, atol=1e-15)
    # One at a time, through ik_one: the same answers.
    for k in range(0, 300, 30):
        one = robot.ik_one(points[k], position_only=True)
        assert one.success
        assert math.isnan(one.rotation_error)
        assert one.method == "numeric:position"
        np.testing.assert_array_equal(one.q, got.q[k])


@pytest.mark.parametrize("name", SPATIAL)
def test_position_only_stays_near_its_reference(name: str) -> None:
    """From a reference 0.05 rad (or m) from a configuration that reaches the point, the
    answer is, for most targets, no farther from the reference than that configuration."""
    robot = kinsim.load_robot(name)
    rng = np.random.default_rng(SEED)
    q_true = robot.random_q(300, rng)
    ref = np.clip(q_true + rng.normal(0.0, 0.05, q_true.shape), *robot.limits.T)
    got = robot.ik_position(robot.fk(q_true)[:, :3, 3], q_ref=ref)
    assert got.success.all()
    nearer = np.linalg.norm(got.q - ref, axis=1) <= np.linalg.norm(q_true - ref, axis=1) + 1e-12
    assert nearer.mean() >= 0.9


def test_position_only_of_a_pose_takes_its_translation_and_frees_the_orientation() -> None:
    robot = kinsim.load_robot("puma560")
    rng = np.random.default_rng(SEED)
    for q in robot.random_q(20, rng):
        target = robot.fk(q) @ kinsim.rpy2tr(rng.uniform(-np.pi, np.pi, 3))
        a = robot.ik_one(target, position_only=True)
        b = robot.ik_one(target[:3, 3], position_only=True)
        np.testing.assert_array_equal(a.q, b.q)
        assert a.success


def test_position_only_batches_keep_their_shape() -> None:
    robot = kinsim.load_robot("panda")
    q = robot.random_q(12, np.random.default_rng(SEED)).reshape(3, 4, 7)
    points = robot.fk(q)[..., :3, 3]
    got = robot.ik_position(points, q_ref=q + 0.01)
    assert got.q.shape == (3, 4, 7)
    assert got.success.shape == (3, 4)
    assert got.success.all()
    assert got.position_error.shape == (3, 4)


def test_position_only_of_a_planar_arm_off_its_plane_fails_honestly() -> None:
    robot = kinsim.load_robot("planar_3r")
    plane_normal = robot.fk(np.zeros(3))[:3, 2]  # the joint axes' common direction
    point = robot.fk(np.array([0.3, -0.4, 0.2]))[:3, 3] + 0.05 * plane_normal
    res = robot.ik_one(point, position_only=True)
    assert not res.success
    assert res.position_error > 0.04


@pytest.mark.parametrize(
    ("call", "error"),
    [
        (lambda r: r.ik_one(np.eye(3)), ShapeError),
        (lambda r: r.ik_one([0.1, 0.2], position_only=True), ShapeError),
        (lambda r: r.ik_one(np.zeros((2, 3)), position_only=True), ShapeError),
        (lambda r: r.ik_one([np.nan, 0, 0], position_only=True), TargetError),
        (lambda r: r.ik_one([1e9, 0, 0], position_only=True), ParameterError),
        (lambda r: r.ik_one(np.eye(4), q_ref=[0.0, 1.0]), ShapeError),
        (lambda r: r.ik_one(np.eye(4), q_ref="home"), ParameterError),
        (lambda r: r.ik_position([0.3, 0.1, 0.2], q_ref=[np.nan] * 6), TargetError),
    ],
)
def test_bad_input_raises_a_kinsim_error_naming_the_argument(call, error) -> None:  # type: ignore[no-untyped-def]
    robot = kinsim.load_robot("puma560")
    with pytest.raises(error):
        call(robot)


def test_ik_result_is_exported_and_frozen() -> None:
    robot = kinsim.load_robot("puma560")
    res = robot.ik_one(robot.fk(np.zeros(6)))
    assert isinstance(res, kinsim.IKResult)
    with pytest.raises(AttributeError):
        res.success = False  # type: ignore[misc]
