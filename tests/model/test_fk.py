"""Robot.fk / fk_all against the lecture's closed forms and hand-written link products.

References are independent of kinsim: the lecture's planar formulas, its closed-form
Stanford pose, the lecture's link matrix ``i-1_T_i`` written out by hand for the PUMA 560,
and a naive per-joint product computed straight from each model file's TOML.
"""

from __future__ import annotations

import math
import tomllib
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import kinsim
from kinsim.errors import KinsimError, ShapeError
from kinsim.model.catalog import builtin_robot_names, models_root

N = 2000
BUILTINS = ["panda", "planar_3r", "planar_rpr", "puma560", "stanford", "ur5e"]


def toml_of(name: str) -> dict[str, Any]:
    return tomllib.loads((models_root() / name / f"{name}.toml").read_text())


def uniform_q(robot: kinsim.Robot, rng: np.random.Generator, shape: tuple[int, ...]) -> Any:
    return rng.uniform(robot.limits[:, 0], robot.limits[:, 1], size=(*shape, robot.dof))


def lecture_link(alpha: float, a: float, theta: Any, d: Any) -> np.ndarray:
    """The lecture's i-1_T_i, entry by entry, batched over theta / d."""
    theta, d = np.broadcast_arrays(np.asarray(theta, float), np.asarray(d, float))
    ct, st = np.cos(theta), np.sin(theta)
    ca, sa = math.cos(alpha), math.sin(alpha)
    m = np.zeros((*theta.shape, 4, 4))
    m[..., 0, 0], m[..., 0, 1], m[..., 0, 2], m[..., 0, 3] = ct, -st, 0.0, a
    m[..., 1, 0], m[..., 1, 1], m[..., 1, 2], m[..., 1, 3] = st * ca, ct * ca, -sa, -sa * d
    m[..., 2, 0], m[..., 2, 1], m[..., 2, 2], m[..., 2, 3] = st * sa, ct * sa, ca, ca * d
    m[..., 3, 3] = 1.0
    return m


def test_builtin_names() -> None:
    assert builtin_robot_names() == BUILTINS


# ---------------------------------------------------------------------------------------
# The lecture's closed forms


def test_planar_3r_matches_lecture_formulas() -> None:
    data = toml_of("planar_3r")
    l1, l2 = data["joints"][1]["a"], data["joints"][2]["a"]
    l3 = data["tool"]["xyz"][0]
    assert (l1, l2, l3) == (0.5, 0.4, 0.2)
    robot = kinsim.load_robot("planar_3r")
    rng = np.random.default_rng(1)
    # More than one kernel block (8192), so block boundaries are crossed.
    q = rng.uniform(-np.pi, np.pi, size=(20000, 3))
    t1, t2, t3 = q.T
    x_e = l1 * np.cos(t1) + l2 * np.cos(t1 + t2) + l3 * np.cos(t1 + t2 + t3)
    y_e = l1 * np.sin(t1) + l2 * np.sin(t1 + t2) + l3 * np.sin(t1 + t2 + t3)
    phi_e = t1 + t2 + t3
    t = robot.fk(q)
    np.testing.assert_allclose(t[:, 0, 3], x_e, rtol=0, atol=1e-14)
    np.testing.assert_allclose(t[:, 1, 3], y_e, rtol=0, atol=1e-14)
    np.testing.assert_allclose(t[:, 2, 3], 0.0, atol=1e-15)
    # Orientation: a rotation by phi_e about the plane normal z0.
    c, s = np.cos(phi_e), np.sin(phi_e)
    rot = np.zeros((len(q), 3, 3))
    rot[:, 0, 0], rot[:, 0, 1], rot[:, 1, 0], rot[:, 1, 1], rot[:, 2, 2] = c, -s, s, c, 1.0
    np.testing.assert_allclose(t[:, :3, :3], rot, rtol=0, atol=1e-14)
    np.testing.assert_array_equal(t[:, 3], np.broadcast_to([0.0, 0, 0, 1], (len(q), 4)))


def test_planar_rpr_matches_lecture_formulas() -> None:
    data = toml_of("planar_rpr")
    l3 = data["tool"]["xyz"][0]
    robot = kinsim.load_robot("planar_rpr")
    assert robot.joint_types == "RPR"
    np.testing.assert_allclose(robot.limits[1], data["joints"][1]["limits"])
    rng = np.random.default_rng(2)
    q = uniform_q(robot, rng, (N,))
    t1, d, t3 = q.T
    x_e = d * np.cos(t1) + l3 * np.cos(t1 + t3)
    y_e = d * np.sin(t1) + l3 * np.sin(t1 + t3)
    phi_e = t1 + t3
    t = robot.fk(q)
    np.testing.assert_allclose(t[:, 0, 3], x_e, rtol=0, atol=1e-14)
    np.testing.assert_allclose(t[:, 1, 3], y_e, rtol=0, atol=1e-14)
    np.testing.assert_allclose(t[:, 2, 3], 0.0, atol=1e-15)
    np.testing.assert_allclose(t[:, 0, 0], np.cos(phi_e), atol=1e-14)
    np.testing.assert_allclose(t[:, 1, 0], np.sin(phi_e), atol=1e-14)
    np.testing.assert_allclose(t[:, 2, 2], 1.0, atol=1e-14)


def test_stanford_matches_lecture_closed_form() -> None:
    """The lecture's 12-row vector x = (p, r1, r2, r3): position and rotation columns."""
    d2 = toml_of("stanford")["joints"][1]["d"]
    robot = kinsim.load_robot("stanford")
    assert robot.joint_types == "RRPRRR"
    rng = np.random.default_rng(3)
    q = uniform_q(robot, rng, (N,))
    t1, t2, d3, t4, t5, t6 = q.T
    C1, S1, C2, S2 = np.cos(t1), np.sin(t1), np.cos(t2), np.sin(t2)
    C4, S4, C5, S5 = np.cos(t4), np.sin(t4), np.cos(t5), np.sin(t5)
    C6, S6 = np.cos(t6), np.sin(t6)
    x = np.stack(
        [
            C1 * S2 * d3 - S1 * d2,
            S1 * S2 * d3 + C1 * d2,
            C2 * d3,
            C1 * (C2 * (C4 * C5 * C6 - S4 * S6) - S2 * S5 * C6) - S1 * (S4 * C5 * C6 + C4 * S6),
            S1 * (C2 * (C4 * C5 * C6 - S4 * S6) - S2 * S5 * C6) + C1 * (S4 * C5 * C6 + C4 * S6),
            -S2 * (C4 * C5 * C6 - S4 * S6) - C2 * S5 * C6,
            C1 * (-C2 * (C4 * C5 * S6 + S4 * C6) + S2 * S5 * S6) - S1 * (-S4 * C5 * S6 + C4 * C6),
            S1 * (-C2 * (C4 * C5 * S6 + S4 * C6) + S2 * S5 * S6) + C1 * (-S4 * C5 * S6 + C4 * C6),
            S2 * (C4 * C5 * S6 + S4 * C6) + C2 * S5 * S6,
            C1 * (C2 * C4 * S5 + S2 * C5) - S1 * S4 * S5,
            S1 * (C2 * C4 * S5 + S2 * C5) + C1 * S4 * S5,
            -S2 * C4 * S5 + C2 * C5,
        ],
        axis=-1,
    )
    t = robot.fk(q)
    got = np.concatenate([t[:, :3, 3], t[:, :3, 0], t[:, :3, 1], t[:, :3, 2]], axis=-1)
    np.testing.assert_allclose(got, x, rtol=0, atol=1e-14)


# The lecture's PUMA 560 table: alpha_{i-1} [deg], a_{i-1} [m], d_i [m]; and its limits.
PUMA_ALPHA = [0.0, -90.0, 0.0, -90.0, 90.0, -90.0]
PUMA_A = [0.0, 0.0, 0.43180, 0.02032, 0.0, 0.0]
PUMA_D = [0.0, 0.0, 0.12446, 0.43180, 0.0, 0.0]
PUMA_LIMITS_DEG = [(-170, 170), (-225, 45), (-250, 75), (-135, 135), (-100, 100), (-180, 180)]


def puma_hand_product(q: np.ndarray) -> np.ndarray:
    t = lecture_link(math.radians(PUMA_ALPHA[0]), PUMA_A[0], q[..., 0], PUMA_D[0])
    for i in range(1, 6):
        t = t @ lecture_link(math.radians(PUMA_ALPHA[i]), PUMA_A[i], q[..., i], PUMA_D[i])
    return t


def test_puma560_matches_lecture_link_product() -> None:
    robot = kinsim.load_robot("puma560")
    np.testing.assert_allclose(np.degrees(robot.limits), PUMA_LIMITS_DEG, rtol=0, atol=1e-12)
    rng = np.random.default_rng(4)
    q = uniform_q(robot, rng, (N,))
    np.testing.assert_allclose(robot.fk(q), puma_hand_product(q), rtol=0, atol=1e-14)
    # Intermediate frames 0T_k too.
    frames = robot.fk_all(q[:200])
    t = np.broadcast_to(np.eye(4), (200, 4, 4))
    np.testing.assert_allclose(frames[:, 0], t, atol=0)
    for k in range(6):
        t = t @ lecture_link(math.radians(PUMA_ALPHA[k]), PUMA_A[k], q[:200, k], PUMA_D[k])
        np.testing.assert_allclose(frames[:, k + 1], t, rtol=0, atol=1e-14)


@pytest.mark.parametrize("magnitude", [10.0, 1e3, 1e4])
def test_puma560_multi_turn_angles(magnitude: float) -> None:
    """Joint values of many turns (a continuous joint's odometer) keep full accuracy."""
    robot = kinsim.load_robot("puma560")
    q = np.random.default_rng(41).uniform(-magnitude, magnitude, size=(N, 6))
    np.testing.assert_allclose(robot.fk(q), puma_hand_product(q), rtol=0, atol=2e-15)


def test_puma560_zero_pose_by_hand() -> None:
    # q = 0: x = a2 + a3, y = d3, z = -d4; the twists sum to -180 deg, so R = Rx(-180).
    t = kinsim.load_robot("puma560").fk(np.zeros(6))
    ref = np.array(
        [[1, 0, 0, 0.43180 + 0.02032], [0, -1, 0, 0.12446], [0, 0, -1, -0.43180], [0, 0, 0, 1]]
    )
    np.testing.assert_allclose(t, ref, rtol=0, atol=1e-15)


def test_published_zero_poses() -> None:
    # UR5e (standard DH): flange at (a2 + a3, -(d4 + d6), d1 - d5), z along -y.
    ur = kinsim.load_robot("ur5e").fk(np.zeros(6))
    np.testing.assert_allclose(
        ur,
        np.array([[1, 0, 0, -0.8172], [0, 0, -1, -0.2329], [0, 1, 0, 0.0628], [0, 0, 0, 1]]),
        rtol=0,
        atol=1e-12,
    )
    # Panda (modified DH): flange at (a4 + a7 ... = 0.088, 0, 0.333 + 0.316 + 0.384 - 0.107).
    panda = kinsim.load_robot("panda").fk(np.zeros(7))
    np.testing.assert_allclose(
        panda,
        np.array([[1, 0, 0, 0.088], [0, -1, 0, 0], [0, 0, -1, 0.926], [0, 0, 0, 1]]),
        rtol=0,
        atol=1e-12,
    )


# ---------------------------------------------------------------------------------------
# Every built-in model against a naive product computed straight from its TOML


def naive_from_toml(data: dict[str, Any], q: np.ndarray) -> np.ndarray:
    ang = math.pi / 180 if data["angle_unit"] == "deg" else 1.0
    length = 1e-3 if data["length_unit"] == "mm" else 1.0

    def rot(axis: int, t: Any) -> np.ndarray:
        t = np.asarray(t, float)
        c, s = np.cos(t), np.sin(t)
        i, j = [(1, 2), (2, 0), (0, 1)][axis]
        m = np.zeros((*t.shape, 4, 4))
        m[..., range(4), range(4)] = 1.0
        m[..., i, i], m[..., i, j], m[..., j, i], m[..., j, j] = c, -s, s, c
        return m

    def trans(axis: int, v: Any) -> np.ndarray:
        v = np.asarray(v, float)
        m = np.zeros((*v.shape, 4, 4))
        m[..., range(4), range(4)] = 1.0
        m[..., axis, 3] = v
        return m

    def fixed(key: str) -> np.ndarray:
        f = data.get(key, {})
        xyz = np.array(f.get("xyz", [0, 0, 0]), float) * length
        r, p, y = np.array(f.get("rpy", [0, 0, 0]), float) * ang
        m: np.ndarray = trans(0, xyz[0]) @ trans(1, xyz[1]) @ trans(2, xyz[2])
        return np.asarray(m @ rot(2, y) @ rot(1, p) @ rot(0, r))

    t = np.broadcast_to(fixed("base"), (*q.shape[:-1], 4, 4))
    for i, j in enumerate(data["joints"]):
        prismatic = j["type"] == "P"
        theta = j["theta"] * ang + (0.0 if prismatic else q[..., i])
        d = j["d"] * length + (q[..., i] if prismatic else 0.0)
        alpha, a = j["alpha"] * ang, j["a"] * length
        if data["convention"] == "modified":
            link = rot(0, alpha) @ trans(0, a) @ rot(2, theta) @ trans(2, d)
        else:
            link = rot(2, theta) @ trans(2, d) @ trans(0, a) @ rot(0, alpha)
        t = t @ link
    out: np.ndarray = t @ fixed("tool")
    return out


@pytest.mark.parametrize("name", BUILTINS)
def test_builtin_fk_matches_naive_toml_product(name: str) -> None:
    robot = kinsim.load_robot(name)
    data = toml_of(name)
    rng = np.random.default_rng(5)
    q = uniform_q(robot, rng, (1000,))
    np.testing.assert_allclose(robot.fk(q), naive_from_toml(data, q), rtol=0, atol=1e-13)


@pytest.mark.parametrize("name", BUILTINS)
def test_fk_all_frames(name: str) -> None:
    robot = kinsim.load_robot(name)
    rng = np.random.default_rng(6)
    q = uniform_q(robot, rng, (300,))
    frames = robot.fk_all(q)
    assert frames.shape == (300, robot.dof + 1, 4, 4)
    np.testing.assert_allclose(
        frames[:, 0], np.broadcast_to(robot.table.base.matrix, (300, 4, 4)), atol=0
    )
    # The last DH frame followed by the fixed tool transform is the tool pose.
    np.testing.assert_allclose(
        frames[:, -1] @ robot.table.tool.matrix, robot.fk(q), rtol=0, atol=1e-14
    )
    # Every frame is a proper rigid transform.
    r = frames[..., :3, :3]
    eye = np.broadcast_to(np.eye(3), r.shape)
    np.testing.assert_allclose(np.swapaxes(r, -1, -2) @ r, eye, atol=1e-14)
    np.testing.assert_allclose(np.linalg.det(r), 1.0, atol=1e-14)


def test_fk_all_across_blocks() -> None:
    """A batch larger than the kernel's block gives the same frames as small batches."""
    robot = kinsim.load_robot("ur5e")
    q = uniform_q(robot, np.random.default_rng(10), (20000,))
    frames = robot.fk_all(q)
    for start in (0, 8191, 8192, 16383, 16384, 19999):
        np.testing.assert_array_equal(frames[start], robot.fk_all(q[start]))
    np.testing.assert_array_equal(robot.fk(q)[8190:8195], robot.fk(q[8190:8195]))


def test_base_and_tool_frames_apply() -> None:
    rng = np.random.default_rng(7)
    robot = kinsim.load_robot("puma560")
    base = kinsim.Frame.from_xyz_rpy(rng.uniform(-1, 1, 3), rng.uniform(-3, 3, 3))
    tool = kinsim.Frame.from_xyz_rpy(rng.uniform(-1, 1, 3), rng.uniform(-3, 3, 3))
    import dataclasses

    moved = kinsim.Robot(dataclasses.replace(robot.table, base=base, tool=tool))
    q = uniform_q(robot, rng, (500,))
    np.testing.assert_allclose(
        moved.fk(q), base.matrix @ puma_hand_product(q) @ tool.matrix, rtol=0, atol=1e-13
    )
    np.testing.assert_allclose(moved.fk_all(q)[:, 0], np.broadcast_to(base.matrix, (500, 4, 4)))


# ---------------------------------------------------------------------------------------
# Batching and argument checking


@pytest.mark.parametrize("shape", [(), (1,), (5,), (2, 3), (2, 1, 4), (0,), (3, 0)])
@pytest.mark.parametrize("name", ["puma560", "planar_rpr", "ur5e"])
def test_batching_over_leading_shapes(name: str, shape: tuple[int, ...]) -> None:
    robot = kinsim.load_robot(name)
    rng = np.random.default_rng(8)
    q = uniform_q(robot, rng, shape)
    flat = q.reshape(-1, robot.dof)
    t, frames, jac = robot.fk(q), robot.fk_all(q), robot.jacobian(q)
    assert t.shape == (*shape, 4, 4)
    assert frames.shape == (*shape, robot.dof + 1, 4, 4)
    assert jac.shape == (*shape, 6, robot.dof)
    assert t.dtype == np.float64
    # One configuration at a time gives the same numbers as the batch.
    for k, qk in enumerate(flat):
        np.testing.assert_allclose(t.reshape(-1, 4, 4)[k], robot.fk(qk), rtol=0, atol=1e-15)
        np.testing.assert_allclose(
            jac.reshape(-1, 6, robot.dof)[k], robot.jacobian(qk), rtol=0, atol=1e-15
        )


def test_lists_tuples_and_integers_accepted() -> None:
    robot = kinsim.load_robot("puma560")
    q = [0.1, -0.4, 0.3, 1.0, -0.5, 2.0]
    ref = puma_hand_product(np.array(q))
    np.testing.assert_allclose(robot.fk(q), ref, atol=1e-15)
    np.testing.assert_allclose(robot.fk(tuple(q)), ref, atol=1e-15)
    np.testing.assert_allclose(robot.fk([q, q]), np.stack([ref, ref]), atol=1e-15)
    np.testing.assert_allclose(
        robot.fk([0, 0, 0, 0, 0, 0]), puma_hand_product(np.zeros(6)), atol=1e-15
    )
    assert robot.fk_all([q]).shape == (1, 7, 4, 4)
    assert robot.jacobian(q).shape == (6, 6)


def test_input_not_modified_and_outputs_fresh() -> None:
    robot = kinsim.load_robot("stanford")
    q = uniform_q(robot, np.random.default_rng(9), (10,))
    q_copy = q.copy()
    a = robot.fk(q)
    robot.fk_all(q)
    robot.jacobian(q)
    np.testing.assert_array_equal(q, q_copy)
    a[...] = 0.0
    assert np.all(robot.fk(q)[:, 3, 3] == 1.0)


@pytest.mark.parametrize("method", ["fk", "fk_all", "jacobian"])
@pytest.mark.parametrize(
    ("q", "got"),
    [
        ([0.0] * 5, "(5,)"),
        ([0.0] * 7, "(7,)"),
        (np.zeros((4, 5)), "(4, 5)"),
        (np.zeros((6, 1)), "(6, 1)"),
        (0.5, "()"),
        ([], "(0,)"),
    ],
)
def test_wrong_length_q_is_a_clear_error(method: str, q: Any, got: str) -> None:
    robot = kinsim.load_robot("puma560")
    with pytest.raises(ShapeError) as info:
        getattr(robot, method)(q)
    assert str(info.value) == f"q: expected shape (..., 6) for puma560, got {got}"
    assert isinstance(info.value, KinsimError)
    assert isinstance(info.value, ValueError)
    assert info.value.argument == "q"


def test_load_robot_from_path_and_unknown_name(tmp_path: Path) -> None:
    src = models_root() / "planar_3r" / "planar_3r.toml"
    copy = tmp_path / "mine.toml"
    copy.write_text(src.read_text())
    robot = kinsim.load_robot(copy)
    assert robot.name == "planar_3r"
    assert robot.source == copy
    np.testing.assert_array_equal(
        robot.fk([0.1, 0.2, 0.3]), kinsim.load_robot("planar_3r").fk([0.1, 0.2, 0.3])
    )
    with pytest.raises(kinsim.UnknownRobotError, match="nosuchbot: no such robot"):
        kinsim.load_robot("nosuchbot")
    with pytest.raises(kinsim.ModelFileError, match="file not found"):
        kinsim.load_robot(tmp_path / "missing.toml")
