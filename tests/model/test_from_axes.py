"""DH rows from joint-axis lines: random tables round-trip, hand-built chains give the
rows their geometry says, the lecture's and the makers' tables come back as published."""

from __future__ import annotations

import math

import numpy as np
import pytest
from random_dh import random_table

from kinsim.errors import ParameterError
from kinsim.ik.robot import load_robot
from kinsim.model.chain import SerialChain
from kinsim.model.dh import DHTable, JointType
from kinsim.model.from_axes import AxisLine, axis_lines, dh_from_axes
from kinsim.model.transforms import pose_error, pose_from_xyz_rpy

R, P = JointType.REVOLUTE, JointType.PRISMATIC


@pytest.mark.slow
@pytest.mark.parametrize("convention", ["modified", "standard"])
def test_random_tables_round_trip_through_their_axis_lines(convention: str) -> None:
    rng = np.random.default_rng(12)
    worst = 0.0
    for _ in range(400):
        table = random_table(rng)
        chain = SerialChain(table)
        lines, tool = axis_lines(chain)
        back = SerialChain(dh_from_axes("back", lines, tool, convention))
        assert back.table.convention.value == convention
        assert back.joint_types == chain.joint_types
        np.testing.assert_array_equal(back.limits, chain.limits)
        q = chain.random_q(50, rng)
        err = pose_error(chain.fk(q), back.fk(q))
        worst = max(worst, float(err.position.max()), float(err.rotation.max()))
    assert worst <= 1e-12, worst


def test_axis_lines_at_a_configuration_are_the_moved_axes() -> None:
    rng = np.random.default_rng(3)
    for _ in range(200):
        chain = SerialChain(random_table(rng))
        q0 = chain.random_q(1, rng)[0]
        lines, tool = axis_lines(chain, q0)
        back = SerialChain(dh_from_axes("b", lines, tool))
        # The file's zero is the DH zero: the new table at 0 is the old one at q0.
        dq = chain.random_q(20, rng)
        err = pose_error(chain.fk(q0 + dq), back.fk(dq))
        assert err.position.max() <= 1e-12
        assert err.rotation.max() <= 1e-12


def rows_of(table: DHTable) -> list[tuple[str, float, float, float, float]]:
    return [
        (r.joint_type.value, math.degrees(r.alpha), r.a, r.d, math.degrees(r.theta))
        for r in table.rows
    ]


def test_the_lectures_puma_560_comes_back_as_its_table() -> None:
    # The seed lecture's table: alpha_{i-1} [deg], a_{i-1}, d_i [m], theta offsets 0.
    lines, tool = axis_lines(load_robot("puma560"))
    got = rows_of(dh_from_axes("puma", lines, tool))
    alpha = [0.0, -90.0, 0.0, -90.0, 90.0, -90.0]
    a = [0.0, 0.0, 0.43180, 0.02032, 0.0, 0.0]
    d = [0.0, 0.0, 0.12446, 0.43180, 0.0, 0.0]
    assert [g[0] for g in got] == ["R"] * 6
    assert [g[1] for g in got] == alpha
    assert [g[4] for g in got] == [0.0] * 6
    assert [g[2] for g in got] == pytest.approx(a, abs=1e-15)
    assert [g[3] for g in got] == pytest.approx(d, abs=1e-15)


def test_the_ur5e_comes_back_as_universal_robots_standard_dh() -> None:
    lines, tool = axis_lines(load_robot("ur5e"))
    table = dh_from_axes("ur", lines, tool, "standard")
    got = [(math.degrees(r.alpha), r.a, r.d, r.theta) for r in table.rows]
    published: list[tuple[float, ...]] = [
        (90.0, 0.0, 0.1625, 0.0),
        (0.0, -0.425, 0.0, 0.0),
        (0.0, -0.3922, 0.0, 0.0),
        (90.0, 0.0, 0.1333, 0.0),
        (-90.0, 0.0, 0.0997, 0.0),
        (0.0, 0.0, 0.0996, 0.0),
    ]
    assert [g[0] for g in got] == [p[0] for p in published]
    assert np.abs(np.array(got) - np.array(published)).max() <= 1e-15
    assert table.base.is_identity
    assert table.tool.is_identity


def test_planar_arm_lines_give_link_lengths() -> None:
    # Three parallel vertical axes at x = 0, 0.5, 0.9; the tip at x = 1.1.
    lines = [AxisLine(R, (x, 0.0, 0.0), (0.0, 0.0, 1.0)) for x in (0.0, 0.5, 0.9)]
    table = dh_from_axes("planar", lines, pose_from_xyz_rpy([1.1, 0, 0], [0, 0, 0]))
    assert rows_of(table) == [("R", 0.0, 0.0, 0.0, 0.0), ("R", 0.0, 0.5, 0.0, 0.0)] + [
        ("R", 0.0, 0.4, 0.0, 0.0)
    ]
    assert table.tool.translation == pytest.approx((0.2, 0.0, 0.0), abs=1e-15)
    assert table.base.is_identity


def test_intersecting_skew_parallel_coincident_and_antiparallel_axes() -> None:
    tip = np.eye(4)
    z, y = (0.0, 0.0, 1.0), (0.0, 1.0, 0.0)
    # Intersecting at right angles: a = 0, twist 90 deg.
    t = dh_from_axes("i", [AxisLine(R, (0, 0, 0), z), AxisLine(R, (0, 0, 0.3), y)], tip)
    assert t.rows[1].a == 0.0
    assert abs(t.rows[1].alpha) == pytest.approx(math.pi / 2)
    assert t.rows[0].d == pytest.approx(0.3, abs=1e-15)
    # Skew: axis 2 along y through (0.2, 0, 0.3): the common normal is 0.2 m long along x.
    t = dh_from_axes("s", [AxisLine(R, (0, 0, 0), z), AxisLine(R, (0.2, 0, 0.3), y)], tip)
    assert abs(t.rows[1].a) == pytest.approx(0.2, abs=1e-15)
    assert abs(t.rows[1].alpha) == pytest.approx(math.pi / 2, abs=1e-15)
    assert t.rows[1].d == pytest.approx(0.0, abs=1e-15)
    # Coincident: a = 0, twist 0, d = 0 (the second origin where the first normal meets it).
    t = dh_from_axes("c", [AxisLine(R, (0, 0, 0), z), AxisLine(R, (0, 0, 0.7), z)], tip)
    assert (t.rows[1].a, t.rows[1].alpha, t.rows[1].d) == (0.0, 0.0, 0.0)
    # Antiparallel, 0.3 m apart: twist 180 deg.
    down = (0.0, 0.0, -1.0)
    t = dh_from_axes("a", [AxisLine(R, (0, 0, 0), z), AxisLine(R, (0.3, 0, 0), down)], tip)
    assert abs(t.rows[1].alpha) == pytest.approx(math.pi)
    assert t.rows[1].a == pytest.approx(0.3)


def test_a_slide_line_is_placed_on_the_parallel_next_axis() -> None:
    # A slide along z anchored off to the side, then a revolute joint on the z axis: only
    # the slide's direction matters, so its line moves onto the next axis (a = 0).
    lines = [
        AxisLine(R, (0, 0, 0), (0, 1, 0)),
        AxisLine(P, (5.0, 5.0, 0.0), (0, 0, 1), 0.0, 1.0),
        AxisLine(R, (0, 0, 0.4), (0, 0, 1)),
    ]
    table = dh_from_axes("slide", lines, pose_from_xyz_rpy([0, 0, 0.5], [0, 0, 0]))
    assert [r.a for r in table.rows] == [0.0, 0.0, 0.0]
    chain = SerialChain(table)
    q = np.array([[0.3, 0.2, -0.4]])
    # Hand-derived: Ry(0.3) then travel 0.2 up z, the tip 0.5 above the origin: the tip is at
    # Ry(0.3) (0, 0, 0.7).
    assert chain.fk(q)[0, :3, 3] == pytest.approx([0.7 * math.sin(0.3), 0, 0.7 * math.cos(0.3)])


def test_urdf_rounding_of_pi_over_2_is_snapped_and_a_coarse_one_is_not() -> None:
    tip = np.eye(4)
    for written, exact in ((1.57079632679, True), (1.5708, False)):
        c, s = math.cos(written), math.sin(written)
        lines = [AxisLine(R, (0, 0, 0), (0, 0, 1)), AxisLine(R, (0, 0, 0), (0, -s, c))]
        alpha = dh_from_axes("x", lines, tip).rows[1].alpha
        assert (alpha == math.pi / 2) is exact, alpha
        assert alpha == pytest.approx(written if not exact else math.pi / 2, abs=1e-15)


def test_bad_axes_are_refused() -> None:
    tip = np.eye(4)
    with pytest.raises(ParameterError, match="at least one joint"):
        dh_from_axes("x", [], tip)
    with pytest.raises(ParameterError, match="non-zero direction"):
        dh_from_axes("x", [AxisLine(R, (0, 0, 0), (0, 0, 0))], tip)
    with pytest.raises(ParameterError, match="finite"):
        dh_from_axes("x", [AxisLine(R, (math.nan, 0, 0), (0, 0, 1))], tip)
    far = [AxisLine(R, (0, 0, 0), (0, 0, 1)), AxisLine(R, (0, 0, 1e4), (1, 0, 0))]
    with pytest.raises(ParameterError, match=r"DHRow\.d"):
        dh_from_axes("x", far, tip)


@pytest.mark.parametrize("angle", [1.2e-9, 3e-9, 1e-8])
def test_axes_just_above_the_parallel_threshold_give_a_table_or_a_clear_refusal(
    angle: float,
) -> None:
    """Found by fuzzing ``kinsim import`` (an axis ``xyz="1e9 1 0"``): for directions
    1e-9 to 1e-8 rad apart ``1 - cos^2`` rounds to 0, which divided the common normal's
    foot by zero. Such axes meet ~1e8 m away: the table is refused by its bounds, or,
    with the points on a common perpendicular, built; never an exception of Python."""
    tip = np.eye(4)
    near = (math.cos(angle), math.sin(angle), 0.0)
    skew = [AxisLine(R, (0, 0, 0), (1, 0, 0)), AxisLine(R, (0, 0.1, 0.2), near)]
    with pytest.raises(ParameterError, match=r"DHRow\."):
        dh_from_axes("x", skew, tip)
    meeting = [AxisLine(R, (0, 0, 0), (1, 0, 0)), AxisLine(R, (0, 0, 0.2), near)]
    table = dh_from_axes("x", meeting, tip)
    assert all(math.isfinite(v) for r in table.rows for v in (r.alpha, r.a, r.d, r.theta))
