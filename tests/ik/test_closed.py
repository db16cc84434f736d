"""Closed-form IK: FK(IK(T)) = T over 1000 seeded targets per robot, branches, families."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from kinsim.errors import ParameterError
from kinsim.ik import solve_batch
from kinsim.ik.closed_form.planar import lecture_3r
from kinsim.ik.robot import Robot, load_robot
from kinsim.model.dh import DHRow, DHTable, Frame, JointType
from kinsim.model.transforms import pose_error

N = 1000
TOL = 1e-9


def _angle_diff(robot: Robot, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Joint-wise difference, revolute joints modulo 2 pi."""
    d = a - b
    return np.where(robot.prismatic, d, np.remainder(d + np.pi, 2 * np.pi) - np.pi)


@pytest.mark.parametrize(
    ("name", "method", "k"),
    [
        ("planar_3r", "closed-form:planar_3r", 2),
        ("planar_rpr", "closed-form:planar_rpr", 2),
        ("puma560", "closed-form:spherical_wrist_parallel", 8),
        ("stanford", "closed-form:spherical_wrist_prismatic", 8),
    ],
)
def test_fk_of_ik_is_identity_and_original_is_found(name: str, method: str, k: int) -> None:
    robot = load_robot(name)
    rng = np.random.default_rng(1234)
    q = robot.random_q(N, rng)
    targets = robot.fk(q)
    batch = solve_batch(robot, targets)
    assert batch.method == method
    assert batch.q.shape == (N, k, robot.dof)
    assert len(batch.branches) == k
    assert batch.reachable.all()
    assert np.isfinite(batch.q).all()
    # Independent re-check of every reported solution by FK.
    mi, ki = np.nonzero(batch.exists)
    err = pose_error(robot.fk(batch.q[mi, ki]), targets[mi])
    assert err.position.max() <= TOL
    assert err.rotation.max() <= TOL
    assert robot.within_limits(batch.q[batch.valid]).all()
    # The configuration that made the target is among the valid solutions.
    diff = np.abs(_angle_diff(robot, batch.q, q[:, None, :])).max(axis=-1)
    found = ((diff < 1e-7) & batch.valid).any(axis=1)
    assert found.all(), f"{(~found).sum()} originals missing"


def test_puma_eight_distinct_solutions_for_generic_poses() -> None:
    robot = load_robot("puma560")
    rng = np.random.default_rng(7)
    q = robot.random_q(N, rng)
    batch = solve_batch(robot, robot.fk(q))
    generic = ~batch.singular
    assert generic.mean() > 0.99
    assert batch.exists[generic].all()
    qs = batch.q[generic]
    for i in range(8):
        for j in range(i + 1, 8):
            d = np.abs(_angle_diff(robot, qs[:, i], qs[:, j])).max(axis=-1)
            assert d.min() > 1e-6
    labels = set(batch.branches)
    assert len(labels) == 8
    for sh in ("left", "right"):
        for el in ("up", "down"):
            for fl in ("noflip", "flip"):
                assert f"{sh}/{el}/{fl}" in labels
    one = robot.ik(robot.fk(q[0]))
    assert one.all_q.shape == (8, 6)
    assert len(set(one.all_branches)) == 8


def _elbow_above_line(robot: Robot, q: np.ndarray) -> np.ndarray:
    """Elbow (frame 3) above the shoulder-wrist line, in the arm plane (independent check)."""
    frames = robot.fk_all(q)
    x1 = frames[:, 1, :3, 0]
    s, e, w = frames[:, 2, :3, 3], frames[:, 3, :3, 3], frames[:, 4, :3, 3]
    sh, eh, wh = (np.einsum("ij,ij->i", p, x1) for p in (s, e, w))
    z_line = s[:, 2] + (w[:, 2] - s[:, 2]) * (eh - sh) / (wh - sh)
    return np.asarray(e[:, 2] > z_line)


def test_puma_branch_labels_match_geometry() -> None:
    robot = load_robot("puma560")
    rng = np.random.default_rng(11)
    batch = solve_batch(robot, robot.fk(robot.random_q(500, rng)))
    for k, label in enumerate(batch.branches):
        shoulder, elbow, wrist = label.split("/")
        q = batch.q[batch.exists[:, k], k]
        assert np.array_equal(_elbow_above_line(robot, q), np.full(len(q), elbow == "up"))
        t5 = np.remainder(q[:, 4] + np.pi, 2 * np.pi) - np.pi
        assert (t5 >= -1e-12).all() if wrist == "noflip" else (t5 <= 1e-12).all()
        # Shoulder: the offset d3 (along y1) lies to the left of the reach along x1.
        frames = robot.fk_all(q)
        reach = np.einsum("ij,ij->i", frames[:, 4, :3, 3], frames[:, 1, :3, 0])
        assert ((reach > 0) == (shoulder == "left")).all()


def test_lecture_planar_formulas_and_elbow_up_branch() -> None:
    l1, l2, l3 = 0.5, 0.4, 0.2
    t1, t2, t3 = math.radians(30), math.radians(45), math.radians(-20)
    x_e = l1 * math.cos(t1) + l2 * math.cos(t1 + t2) + l3 * math.cos(t1 + t2 + t3)
    y_e = l1 * math.sin(t1) + l2 * math.sin(t1 + t2) + l3 * math.sin(t1 + t2 + t3)
    phi = t1 + t2 + t3
    down, up, ok, singular = lecture_3r(
        np.array([x_e]), np.array([y_e]), np.array([phi]), l1, l2, l3
    )
    assert ok[0]
    assert not singular[0]
    np.testing.assert_allclose(down[0], [t1, t2, t3], atol=1e-12)
    # The lecture's primed branch, computed here by hand from gamma.
    x_w, y_w = x_e - l3 * math.cos(phi), y_e - l3 * math.sin(phi)
    r = math.hypot(x_w, y_w)
    gamma = math.acos((r * r + l1 * l1 - l2 * l2) / (2 * r * l1))
    np.testing.assert_allclose(up[0], [t1 + 2 * gamma, -t2, t3 + 2 * (t2 - gamma)], atol=1e-12)
    # Elbow up: the elbow lies left of (above) the line from the base to the wrist.
    ex, ey = l1 * math.cos(up[0, 0]), l1 * math.sin(up[0, 0])
    assert x_w * ey - y_w * ex > 0
    robot = load_robot("planar_3r")
    sol = robot.ik(robot.fk(np.array([t1, t2, t3])))
    assert sol.method == "closed-form:planar_3r"
    assert set(sol.branches) == {"down", "up"}
    np.testing.assert_allclose(sol.q[sol.branches.index("up")], up[0], atol=1e-12)


def test_lecture_planar_boundary_and_outside() -> None:
    down, up, ok, singular = lecture_3r(
        np.array([0.9, 2.0]), np.array([0.0, 0.0]), np.array([0.0, 0.0]), 0.5, 0.4, 0.0
    )
    assert ok.tolist() == [True, False]
    assert singular.tolist() == [True, False]
    np.testing.assert_allclose(down[0], up[0], atol=1e-12)


def _puma_like() -> Robot:
    """A PUMA-like arm with other lengths, offsets, base and tool (standard form inputs)."""
    deg = math.pi / 180
    rows = (
        DHRow(JointType.REVOLUTE, 0.0, 0.0, 0.3, 0.1, -3.0, 3.0),
        DHRow(JointType.REVOLUTE, -90 * deg, 0.0, 0.05, -0.2, -3.0, 3.0),
        DHRow(JointType.REVOLUTE, 0.0, 0.6, -0.1, 0.3, -3.0, 3.0),
        DHRow(JointType.REVOLUTE, -90 * deg, -0.05, 0.55, 0.0, -3.0, 3.0),
        DHRow(JointType.REVOLUTE, -90 * deg, 0.0, 0.0, 0.4, -3.0, 3.0),
        DHRow(JointType.REVOLUTE, -90 * deg, 0.0, 0.08, 0.0, -3.0, 3.0),
    )
    table = DHTable(
        "puma_like",
        "modified",
        rows,
        base=Frame.from_xyz_rpy([0.1, -0.2, 0.5], [0.1, 0.2, 0.3]),
        tool=Frame.from_xyz_rpy([0.01, 0.02, 0.1], [0.3, -0.2, 0.1]),
    )
    return Robot(table)


def test_user_robot_of_the_same_shape_gets_the_closed_form() -> None:
    for robot in (_puma_like(), Robot(_puma_like().table.to_standard())):
        rng = np.random.default_rng(99)
        q = robot.random_q(N, rng)
        targets = robot.fk(q)
        batch = solve_batch(robot, targets)
        assert batch.method == "closed-form:spherical_wrist_parallel"
        assert batch.reachable.all()
        diff = np.abs(_angle_diff(robot, batch.q, q[:, None, :])).max(axis=-1)
        assert ((diff < 1e-7) & batch.exists).any(axis=1).all()


def test_stanford_branches_follow_the_stroke() -> None:
    robot = load_robot("stanford")
    rng = np.random.default_rng(5)
    batch = solve_batch(robot, robot.fk(robot.random_q(200, rng)))
    for k, label in enumerate(batch.branches):
        if "boom-" in label:
            # The stroke 0.3048..1.27 m allows no boom reaching through the shoulder.
            assert batch.exists[:, k].all()
            assert not batch.valid[:, k].any()
    # A stroke that includes negative extension admits those branches too.
    rows = [replace(r, lower=-math.pi, upper=math.pi) for r in robot.table.rows]
    rows[2] = DHRow(JointType.PRISMATIC, rows[2].alpha, 0.0, 0.0, 0.0, -1.27, 1.27)
    wide = Robot(DHTable("stanford_wide", "modified", tuple(rows)))
    q = wide.random_q(200, rng)
    b2 = solve_batch(wide, wide.fk(q))
    assert b2.method == "closed-form:spherical_wrist_prismatic"
    assert b2.valid[~b2.singular].all()


@pytest.mark.parametrize("name", ["planar_3r", "planar_rpr", "stanford"])
@pytest.mark.parametrize("variant", ["standard", "base_tool"])
def test_families_survive_convention_base_and_tool(name: str, variant: str) -> None:
    table = load_robot(name).table
    if variant == "standard":
        table = table.to_standard()
    else:
        table = replace(
            table,
            base=Frame.from_xyz_rpy([0.1, 0.2, 0.3], [1.2, 0.3, -0.4]),
            tool=Frame.from_xyz_rpy([0.05, -0.02, 0.03], [0.0, 0.0, 0.7]),
        )
    robot = Robot(table)
    q = robot.random_q(300, np.random.default_rng(17))
    batch = solve_batch(robot, robot.fk(q))
    assert batch.method.startswith("closed-form:")
    diff = np.abs(_angle_diff(robot, batch.q, q[:, None, :])).max(axis=-1)
    assert ((diff < 1e-7) & batch.valid).any(axis=1).all()


def test_other_geometries_get_no_closed_form() -> None:
    """The PUMA with a wrist offset: no family fits; the general 6R method (read round the
    loop) or, on request, the numeric solver answers, and finds the configuration."""
    table = load_robot("puma560").table
    rows = list(table.rows)
    rows[4] = replace(rows[4], a=0.01)  # wrist axes no longer intersect
    robot = Robot(replace(table, rows=tuple(rows)))
    q = robot.random_q(20, np.random.default_rng(13))
    targets = robot.fk(q)
    with pytest.raises(ParameterError, match="no closed-form IK"):
        solve_batch(robot, targets, method="closed-form")
    for method, name in (("auto", "algebraic:general_6r"), ("numeric", "numeric")):
        batch = solve_batch(robot, targets, method=method)
        assert batch.method == name
    batch = solve_batch(robot, targets)
    diff = np.abs(_angle_diff(robot, batch.q, q[:, None, :])).max(axis=-1)
    assert ((diff < 1e-7) & batch.exists).any(axis=1).all()


def test_planar_rpr_against_hand_solution() -> None:
    # Model file: x_e = d c1 + l3 c13, y_e = d s1 + l3 s13, phi_e = theta_1 + theta_3.
    robot = load_robot("planar_rpr")
    l3 = 0.2
    rng = np.random.default_rng(12)
    for q in robot.random_q(50, rng):
        t = robot.fk(q)
        x_e, y_e, phi = t[0, 3], t[1, 3], math.atan2(t[1, 0], t[0, 0])
        x_w, y_w = x_e - l3 * math.cos(phi), y_e - l3 * math.sin(phi)
        hand = np.array([math.atan2(y_w, x_w), math.hypot(x_w, y_w), 0.0])
        hand[2] = math.remainder(phi - hand[0], 2 * math.pi)
        sol = robot.ik(t)
        assert sol.branches == ("d+",)
        np.testing.assert_allclose(_angle_diff(robot, sol.q[0], hand), 0.0, atol=1e-9)


def test_stanford_branch_labels_match_geometry() -> None:
    robot = load_robot("stanford")
    rows = [replace(r, lower=-math.pi, upper=math.pi) for r in robot.table.rows]
    rows[2] = replace(rows[2], lower=-1.27, upper=1.27)
    wide = Robot(DHTable("stanford_wide", "modified", tuple(rows)))
    batch = solve_batch(wide, wide.fk(wide.random_q(300, np.random.default_rng(23))))
    for k, label in enumerate(batch.branches):
        shoulder, boom, wrist = label.split("/")
        q = batch.q[batch.exists[:, k], k]
        frames = wide.fk_all(q)
        # The shoulder offset d2 = 0.154 m points left of the reach along x1.
        reach = np.einsum("ij,ij->i", frames[:, 4, :3, 3], frames[:, 1, :3, 0])
        assert ((reach > 0) == (shoulder == "left")).all()
        assert ((q[:, 2] > 0) == (boom == "boom+")).all()
        t5 = np.remainder(q[:, 4] + np.pi, 2 * np.pi) - np.pi
        assert (t5 >= -1e-12).all() if wrist == "noflip" else (t5 <= 1e-12).all()
