"""DH rows and tables: immutability, validation, and exact convention conversion.

The conversion is checked against a naive, independent implementation of BOTH conventions
(one 4x4 matrix product per joint, written from the textbook definitions) over random
tables with random twists, lengths, offsets, R and P joints, and random base and tool.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from kinsim.errors import ParameterError
from kinsim.ik.robot import Robot
from kinsim.model.dh import Convention, DHRow, DHTable, Frame, JointType


def rx(t: float) -> np.ndarray:
    c, s = math.cos(t), math.sin(t)
    return np.array([[1, 0, 0, 0], [0, c, -s, 0], [0, s, c, 0], [0, 0, 0, 1.0]])


def rz(t: float) -> np.ndarray:
    c, s = math.cos(t), math.sin(t)
    return np.array([[c, -s, 0, 0], [s, c, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1.0]])


def dx(v: float) -> np.ndarray:
    m = np.eye(4)
    m[0, 3] = v
    return m


def dz(v: float) -> np.ndarray:
    m = np.eye(4)
    m[2, 3] = v
    return m


def naive_link(row: DHRow, convention: Convention, qi: float) -> np.ndarray:
    """One link transform straight from the definitions, variable added per joint type."""
    theta = row.theta + (0.0 if row.is_prismatic else qi)
    d = row.d + (qi if row.is_prismatic else 0.0)
    if convention is Convention.MODIFIED:
        out: np.ndarray = rx(row.alpha) @ dx(row.a) @ rz(theta) @ dz(d)
    else:
        out = rz(theta) @ dz(d) @ dx(row.a) @ rx(row.alpha)
    return out


def naive_frames(table: DHTable, q: np.ndarray) -> list[np.ndarray]:
    """World poses of DH frames 0..n: base @ A1 @ ... @ Ak."""
    frames = [table.base.matrix]
    for row, qi in zip(table.rows, q, strict=True):
        frames.append(frames[-1] @ naive_link(row, table.convention, float(qi)))
    return frames


def naive_fk(table: DHTable, q: np.ndarray) -> np.ndarray:
    return naive_frames(table, q)[-1] @ table.tool.matrix


def random_frame(rng: np.random.Generator) -> Frame:
    return Frame.from_xyz_rpy(rng.uniform(-1, 1, 3), rng.uniform(-np.pi, np.pi, 3))


def random_table(rng: np.random.Generator, convention: Convention) -> DHTable:
    n = int(rng.integers(1, 8))
    rows = []
    for _ in range(n):
        # Mix the common twists (0, +-90 deg, exact cos/sin) with arbitrary ones.
        alpha = float(rng.choice([0.0, np.pi / 2, -np.pi / 2, rng.uniform(-np.pi, np.pi)]))
        rows.append(
            DHRow(
                joint_type=JointType.PRISMATIC if rng.random() < 0.3 else JointType.REVOLUTE,
                alpha=alpha,
                a=float(rng.choice([0.0, rng.uniform(-1, 1)])),
                d=float(rng.choice([0.0, rng.uniform(-1, 1)])),
                theta=float(rng.choice([0.0, rng.uniform(-np.pi, np.pi)])),
                lower=-1.0,
                upper=1.0,
            )
        )
    base = random_frame(rng) if rng.random() < 0.7 else Frame()
    tool = random_frame(rng) if rng.random() < 0.7 else Frame()
    return DHTable("random", convention, tuple(rows), base=base, tool=tool)


def random_q(rng: np.random.Generator, table: DHTable, n: int) -> np.ndarray:
    return rng.uniform(-np.pi, np.pi, size=(n, table.dof))


# ---------------------------------------------------------------------------------------
# Rows, tables, frames


def test_row_and_table_are_frozen() -> None:
    row = DHRow(JointType.REVOLUTE, 0.1, 0.2, 0.3, 0.4)
    table = DHTable("t", Convention.MODIFIED, (row,))
    with pytest.raises(dataclasses.FrozenInstanceError):
        row.alpha = 1.0  # type: ignore[misc]
    with pytest.raises(dataclasses.FrozenInstanceError):
        table.rows = ()  # type: ignore[misc]
    with pytest.raises(dataclasses.FrozenInstanceError):
        table.base.translation = (1.0, 0.0, 0.0)  # type: ignore[misc]
    assert isinstance(table.rows, tuple)
    assert hash(row) == hash(DHRow(JointType.REVOLUTE, 0.1, 0.2, 0.3, 0.4))
    # The matrix property hands out a fresh array: mutating it cannot change the frame.
    m = table.base.matrix
    m[0, 3] = 5.0
    assert table.base.matrix[0, 3] == 0.0


def test_row_coerces_strings_and_defaults() -> None:
    row = DHRow("P", 0.0, 0.0, 0.0, 0.0)  # type: ignore[arg-type]
    assert row.joint_type is JointType.PRISMATIC
    assert row.is_prismatic
    assert (row.lower, row.upper) == (-math.pi, math.pi)
    table = DHTable("t", "standard", [row, DHRow("R", 0, 0, 0, 0)])  # type: ignore[arg-type]
    assert table.convention is Convention.STANDARD
    assert table.rows == (row, DHRow(JointType.REVOLUTE, 0, 0, 0, 0))
    assert table.dof == 2
    assert table.joint_types == "PR"
    assert table.joint_names == ("joint1", "joint2")


@pytest.mark.parametrize("key", ["alpha", "a", "d", "theta", "lower", "upper"])
@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_row_rejects_non_finite(key: str, bad: float) -> None:
    values = {"alpha": 0.0, "a": 0.0, "d": 0.0, "theta": 0.0, "lower": -1.0, "upper": 1.0}
    values[key] = bad
    with pytest.raises(ValueError, match=f"DHRow.{key}: expected a finite number"):
        DHRow(JointType.REVOLUTE, **values)  # type: ignore[arg-type]


def test_row_rejects_inverted_limits_and_table_needs_joints() -> None:
    with pytest.raises(
        ValueError, match=r"DHRow\.lower: expected lower <= upper, got 1\.0 > -1\.0"
    ):
        DHRow(JointType.REVOLUTE, 0, 0, 0, 0, lower=1.0, upper=-1.0)
    with pytest.raises(ParameterError, match=r"DHRow\.joint_type: expected 'R' or 'P', got 'X'"):
        DHRow("X", 0, 0, 0, 0)  # type: ignore[arg-type]
    with pytest.raises(ParameterError, match="at least one joint"):
        DHTable("t", Convention.MODIFIED, ())
    with pytest.raises(ParameterError, match="sideways"):
        DHTable("t", "sideways", (DHRow(JointType.REVOLUTE, 0, 0, 0, 0),))  # type: ignore[arg-type]


def test_frame_construction_and_composition() -> None:
    rng = np.random.default_rng(20)
    for _ in range(200):
        xyz, rpy = rng.uniform(-1, 1, 3), rng.uniform(-np.pi, np.pi, 3)
        f = Frame.from_xyz_rpy(xyz, rpy)
        ref = (
            rz(rpy[2])
            @ np.array(
                [
                    [math.cos(rpy[1]), 0, math.sin(rpy[1]), 0],
                    [0, 1, 0, 0],
                    [-math.sin(rpy[1]), 0, math.cos(rpy[1]), 0],
                    [0, 0, 0, 1],
                ]
            )
            @ rx(rpy[0])
        )
        ref[:3, 3] = xyz
        np.testing.assert_allclose(f.matrix, ref, atol=1e-15)
        assert Frame.from_matrix(f.matrix) == f
        # rpy of the frame reproduces its rotation.
        np.testing.assert_allclose(Frame.from_xyz_rpy(xyz, f.rpy).matrix, f.matrix, atol=1e-14)
        g = random_frame(rng)
        np.testing.assert_allclose((f @ g).matrix, f.matrix @ g.matrix, atol=1e-15)
        assert all(isinstance(v, float) for v in f.rotation + f.translation)
    assert Frame().is_identity
    assert not Frame.from_xyz_rpy([0, 0, 1e-9], [0, 0, 0]).is_identity
    np.testing.assert_array_equal(Frame().matrix, np.eye(4))


# ---------------------------------------------------------------------------------------
# Conversion between conventions


def test_naive_references_agree_on_a_hand_example() -> None:
    # One standard row Rz(t) Dz(d) Dx(a) Rx(al) written out by hand (Spong's A_i matrix).
    t, d, a, al = 0.3, 0.2, 0.5, -0.7
    ct, st, ca, sa = math.cos(t), math.sin(t), math.cos(al), math.sin(al)
    a_std = np.array(
        [
            [ct, -st * ca, st * sa, a * ct],
            [st, ct * ca, -ct * sa, a * st],
            [0, sa, ca, d],
            [0, 0, 0, 1],
        ]
    )
    row = DHRow(JointType.REVOLUTE, al, a, d, 0.0)
    np.testing.assert_allclose(naive_link(row, Convention.STANDARD, t), a_std, atol=1e-16)
    # And the lecture's (Craig's) modified link matrix i-1_T_i.
    a_mod = np.array(
        [
            [ct, -st, 0, a],
            [st * ca, ct * ca, -sa, -sa * d],
            [st * sa, ct * sa, ca, ca * d],
            [0, 0, 0, 1],
        ]
    )
    np.testing.assert_allclose(naive_link(row, Convention.MODIFIED, t), a_mod, atol=1e-16)


@pytest.mark.parametrize("seed", range(40))
def test_standard_to_modified_keeps_tool_pose(seed: int) -> None:
    rng = np.random.default_rng(100 + seed)
    std = random_table(rng, Convention.STANDARD)
    mod = std.to_modified()
    assert mod.convention is Convention.MODIFIED
    assert mod.joint_types == std.joint_types
    assert [(r.d, r.theta, r.lower, r.upper) for r in mod.rows] == [
        (r.d, r.theta, r.lower, r.upper) for r in std.rows
    ]
    for q in random_q(rng, std, 25):
        np.testing.assert_allclose(naive_fk(mod, q), naive_fk(std, q), rtol=0, atol=1e-12)


@pytest.mark.parametrize("seed", range(40))
def test_modified_to_standard_keeps_tool_pose(seed: int) -> None:
    rng = np.random.default_rng(200 + seed)
    mod = random_table(rng, Convention.MODIFIED)
    std = mod.to_standard()
    assert std.convention is Convention.STANDARD
    assert std.joint_types == mod.joint_types
    for q in random_q(rng, mod, 25):
        np.testing.assert_allclose(naive_fk(std, q), naive_fk(mod, q), rtol=0, atol=1e-12)
    # A round trip lands on the same robot again.
    again = std.to_modified()
    for q in random_q(rng, mod, 10):
        np.testing.assert_allclose(naive_fk(again, q), naive_fk(mod, q), rtol=0, atol=1e-12)


@pytest.mark.parametrize("seed", range(10))
def test_conversion_keeps_joint_axes(seed: int) -> None:
    """Joint i's axis (z of the frame it turns about) is the same line in both tables."""
    rng = np.random.default_rng(300 + seed)
    std = random_table(rng, Convention.STANDARD)
    mod = std.to_modified()
    for q in random_q(rng, std, 10):
        f_std, f_mod = naive_frames(std, q), naive_frames(mod, q)
        for i in range(std.dof):
            # Standard: joint i+1 moves about z_i of frame i; modified: about z of frame i+1.
            z_std, o_std = f_std[i][:3, 2], f_std[i][:3, 3]
            z_mod, o_mod = f_mod[i + 1][:3, 2], f_mod[i + 1][:3, 3]
            np.testing.assert_allclose(z_mod, z_std, atol=1e-12)
            off = o_mod - o_std
            np.testing.assert_allclose(off - np.dot(off, z_std) * z_std, 0.0, atol=1e-12)


def test_conversion_to_same_convention_is_identity() -> None:
    rng = np.random.default_rng(400)
    mod = random_table(rng, Convention.MODIFIED)
    std = random_table(rng, Convention.STANDARD)
    assert mod.to_modified() is mod
    assert std.to_standard() is std


@pytest.mark.parametrize("seed", range(30))
@pytest.mark.parametrize("convention", list(Convention))
def test_robot_fk_matches_naive_product(seed: int, convention: Convention) -> None:
    rng = np.random.default_rng(500 + seed)
    table = random_table(rng, convention)
    robot = Robot(table)
    q = random_q(rng, table, 50)
    ref = np.array([naive_fk(table, qi) for qi in q])
    np.testing.assert_allclose(robot.fk(q), ref, rtol=0, atol=1e-12)
    # The converted table drives the same robot.
    other = table.to_standard() if convention is Convention.MODIFIED else table.to_modified()
    np.testing.assert_allclose(Robot(other).fk(q), ref, rtol=0, atol=1e-12)
    # Every DH frame in the table's own convention.
    ref_all = np.array([naive_frames(table, qi) for qi in q])
    np.testing.assert_allclose(robot.fk_all(q), ref_all, rtol=0, atol=1e-12)
