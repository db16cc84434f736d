"""Solution sets: 2 pi wrapping, limit filtering, ordering, unreachable and singular poses."""

from __future__ import annotations

import math

import numpy as np
import pytest

from kinsim.errors import KinsimError, ShapeError
from kinsim.ik import IKBatch, IKSolution, TargetError, solve_batch
from kinsim.ik.robot import load_robot
from kinsim.ik.wrap import wrap_into_limits
from kinsim.model.transforms import pose_error

DEG = math.pi / 180


def test_puma_shoulder_angle_wraps_into_its_range() -> None:
    robot = load_robot("puma560")
    # theta_2 = -200 deg is inside -225..45 deg; atan2 gives +160 deg, which is not.
    q = np.array([10, -200, 30, 20, 40, 50]) * DEG
    sol = robot.ik(robot.fk(q))
    assert isinstance(sol, IKSolution)
    assert np.abs(sol.q - q).max(axis=1).min() < 1e-9
    assert robot.within_limits(sol.q).all()
    assert (sol.q[:, 1] <= 45 * DEG + 1e-12).all()


def test_solutions_outside_limits_are_kept_with_a_mask() -> None:
    robot = load_robot("puma560")
    rng = np.random.default_rng(3)
    seen_outside = 0
    for q in robot.random_q(20, rng):
        sol = robot.ik(robot.fk(q), q_ref=q)
        assert sol.all_q.shape[0] == sol.within_limits.shape[0] == len(sol.all_branches)
        assert np.array_equal(robot.within_limits(sol.all_q), sol.within_limits)
        assert sol.q.shape[0] == int(sol.within_limits.sum()) == len(sol.branches)
        assert sol.position_error.shape == (sol.q.shape[0],)
        assert (sol.position_error <= 1e-9).all()
        assert (sol.rotation_error <= 1e-9).all()
        seen_outside += int((~sol.within_limits).sum())
        # Nearest to q_ref first: q_ref itself is a solution, so it comes first.
        np.testing.assert_allclose(sol.q[0], q, atol=1e-9)
        d = np.linalg.norm(sol.q - q, axis=1)
        assert np.all(np.diff(d) >= 0)
    assert seen_outside > 0


def test_arrays_are_read_only() -> None:
    robot = load_robot("puma560")
    sol = robot.ik(robot.fk(np.full(6, 0.3)))
    with pytest.raises(ValueError, match="read-only"):
        sol.q[0, 0] = 1.0


def test_unreachable_is_a_result_not_an_error() -> None:
    robot = load_robot("puma560")
    far = np.eye(4)
    far[:3, 3] = [3.0, 0.0, 0.0]
    sol = robot.ik(far)
    assert not sol.reachable
    assert sol.q.shape == (0, 6)
    assert sol.all_q.shape == (0, 6)
    assert sol.branches == ()
    targets = np.stack([far, robot.fk(np.full(6, 0.2))])
    batch = robot.ik_batch(targets)
    assert isinstance(batch, IKBatch)
    assert batch.reachable.tolist() == [False, True]
    assert not batch.exists[0].any()
    assert np.isfinite(batch.q).all()
    assert (batch.q[0] == 0.0).all()
    for name in ("planar_3r", "planar_rpr", "stanford", "ur5e"):
        r = load_robot(name)
        s = r.ik(far)
        assert not s.reachable
        assert s.q.shape == (0, r.dof)


def test_puma_wrist_singularity_gives_a_flagged_representative_set() -> None:
    robot = load_robot("puma560")
    q = np.array([20, -60, 10, 35, 0, -15]) * DEG
    target = robot.fk(q)
    sol = robot.ik(target, q_ref=q)
    assert sol.singular
    assert sol.reachable
    err = pose_error(robot.fk(sol.all_q), target)
    assert err.position.max() <= 1e-9
    assert err.rotation.max() <= 1e-9
    # theta_4 comes from q_ref; theta_4 + theta_6 carries the rest, so q itself is found.
    np.testing.assert_allclose(sol.q[0], q, atol=1e-9)
    # Without q_ref the documented representative shares the rotation: |theta_4| = |theta_6|.
    bare = robot.ik(target)
    assert bare.singular
    rows = [
        i
        for i, b in enumerate(bare.all_branches)
        if b.endswith("/noflip") and abs(bare.all_q[i, 4]) < 1e-9
    ]
    assert rows
    np.testing.assert_allclose(np.abs(bare.all_q[rows, 3]), np.abs(bare.all_q[rows, 5]))
    # q has theta_4 + theta_6 = 20 deg, so the shared representative is 10 deg each.
    assert np.any(np.abs(bare.all_q[rows, 3] - 10 * DEG) < 1e-9)


def test_boundary_pose_is_flagged_singular() -> None:
    robot = load_robot("planar_3r")
    # Fully stretched: l1 + l2 reach, the two elbow branches coincide.
    q = np.array([0.4, 0.0, 0.3])
    sol = robot.ik(robot.fk(q))
    assert sol.reachable
    assert sol.singular
    assert sol.all_q.shape[0] == 1  # duplicates removed
    np.testing.assert_allclose(sol.all_q[0], q, atol=1e-7)


def test_batch_q_ref_shapes_and_branch_columns() -> None:
    robot = load_robot("puma560")
    rng = np.random.default_rng(8)
    q = robot.random_q(50, rng)
    targets = robot.fk(q)
    a = solve_batch(robot, targets)
    b = solve_batch(robot, targets, q_ref=q)
    c = solve_batch(robot, targets, q_ref=q[0])
    assert a.branches == b.branches == c.branches
    assert np.array_equal(a.exists, b.exists)
    with pytest.raises(ShapeError):
        solve_batch(robot, targets, q_ref=np.zeros(5))
    with pytest.raises(ShapeError):
        solve_batch(robot, targets[:, :3])
    bad = targets.copy()
    bad[0, 0, 0] = np.nan
    with pytest.raises(TargetError):
        solve_batch(robot, bad)
    with pytest.raises(ShapeError):
        robot.ik(targets)
    with pytest.raises(KinsimError, match="no closed-form"):
        solve_batch(
            load_robot("panda"), load_robot("panda").fk(np.zeros((1, 7))), method="closed-form"
        )


def _wrap_reference(q: float, lo: float, hi: float, centre: float | None) -> float:
    """Brute force: every q + 2 pi k, the in-range one nearest the centre, else least violation."""
    cands = [q + 2 * math.pi * k for k in range(-4, 5)]
    inside = [c for c in cands if lo <= c <= hi]
    if inside:
        c0 = q if centre is None else centre
        return min(inside, key=lambda c: abs(c - c0))
    return min(cands, key=lambda c: max(lo - c, 0.0) + max(c - hi, 0.0))


def test_wrap_into_limits_against_brute_force() -> None:
    robot = load_robot("puma560")
    rng = np.random.default_rng(13)
    q = rng.uniform(-9.0, 9.0, size=(40, 3, 6))
    ref = robot.random_q(40, rng)
    plain = wrap_into_limits(robot, q, None)
    towards = wrap_into_limits(robot, q, ref)
    lo, hi = robot.limits[:, 0], robot.limits[:, 1]
    for m in range(40):
        for k in range(3):
            for j in range(6):
                want = _wrap_reference(q[m, k, j], lo[j], hi[j], None)
                assert plain[m, k, j] == pytest.approx(want, abs=1e-12)
                want = _wrap_reference(q[m, k, j], lo[j], hi[j], ref[m, j])
                assert towards[m, k, j] == pytest.approx(want, abs=1e-12)
    # UR5e: +-360 deg, two in-range values, the nearer one wins; the elbow's +-180 deg
    # admits only one.
    ur5e = load_robot("ur5e")
    w = wrap_into_limits(ur5e, np.full((1, 1, 6), -2.0), np.full((1, 6), 3.5))
    up = -2.0 + 2 * math.pi
    np.testing.assert_allclose(w[0, 0], [up, up, -2.0, up, up, up])
    assert wrap_into_limits(ur5e, np.full((1, 1, 6), 0.5), np.full((1, 6), 5.5))[0, 0, 0] == 0.5
    stanford = load_robot("stanford")  # prismatic joints never wrap
    qs = np.full((1, 1, 6), 7.0)
    assert wrap_into_limits(stanford, qs, np.zeros((1, 6)))[0, 0, 2] == 7.0
