"""The names a Robotics Toolbox, pinocchio, ikpy or mink user looks for (issue 23): pose
helpers at the top level, ``print(robot)`` as a DH table, world- and tool-frame
Jacobians. Every figure is checked against an independent reference: hand-written
matrices, scipy's rotations, finite differences of FK, MuJoCo's ``mj_jacSite``.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import kinsim
from kinsim.model.dh import Convention, DHRow, DHTable, Frame, JointType

ROOT = Path(__file__).resolve().parents[1]

RNG_SEED = 2323
BUILTINS = ["panda", "planar_3r", "planar_rpr", "puma560", "stanford", "ur5e"]


# -- pose helpers ------------------------------------------------------------------------


def _rx(t: float) -> np.ndarray:
    c, s = math.cos(t), math.sin(t)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def _ry(t: float) -> np.ndarray:
    c, s = math.cos(t), math.sin(t)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def _rz(t: float) -> np.ndarray:
    c, s = math.cos(t), math.sin(t)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def test_pose_helpers_are_top_level_and_public() -> None:
    for name in ("pose", "rotx", "roty", "rotz", "rpy2r", "rpy2tr", "tr2rpy", "transl"):
        assert name in kinsim.__all__
        assert callable(getattr(kinsim, name))
    for name in ("trotx", "troty", "trotz", "trinv"):
        assert callable(getattr(kinsim, name))


def test_elementary_rotations_match_hand_written_matrices_over_a_batch() -> None:
    angles = np.random.default_rng(RNG_SEED).uniform(-2 * np.pi, 2 * np.pi, size=(40, 3))
    for fn, tfn, hand in (
        (kinsim.rotx, kinsim.trotx, _rx),
        (kinsim.roty, kinsim.troty, _ry),
        (kinsim.rotz, kinsim.trotz, _rz),
    ):
        got = fn(angles)
        assert got.shape == (40, 3, 3, 3)
        want = np.array([[hand(t) for t in row] for row in angles])
        np.testing.assert_allclose(got, want, atol=1e-15)
        t = tfn(angles)
        assert t.shape == (40, 3, 4, 4)
        np.testing.assert_allclose(t[..., :3, :3], want, atol=1e-15)
        np.testing.assert_array_equal(t[..., :3, 3], 0.0)
        np.testing.assert_array_equal(t[..., 3, :], np.broadcast_to([0, 0, 0, 1.0], (40, 3, 4)))
        np.testing.assert_allclose(fn(np.degrees(angles), unit="deg"), want, atol=1e-14)


def test_rotx_by_90_degrees_turns_y_into_z() -> None:
    np.testing.assert_allclose(kinsim.rotx(90, unit="deg") @ [0, 1, 0], [0, 0, 1], atol=1e-15)
    np.testing.assert_allclose(kinsim.rotz(math.pi / 2) @ [1, 0, 0], [0, 1, 0], atol=1e-15)
    np.testing.assert_allclose(kinsim.roty(math.pi / 2) @ [0, 0, 1], [1, 0, 0], atol=1e-15)


def test_transl_three_numbers_one_array_a_batch_and_back() -> None:
    t = kinsim.transl(0.1, -0.2, 0.3)
    want = np.eye(4)
    want[:3, 3] = [0.1, -0.2, 0.3]
    np.testing.assert_array_equal(t, want)
    np.testing.assert_array_equal(kinsim.transl([0.1, -0.2, 0.3]), want)
    p = np.random.default_rng(RNG_SEED).uniform(-1, 1, size=(5, 7, 3))
    batch = kinsim.transl(p)
    assert batch.shape == (5, 7, 4, 4)
    np.testing.assert_array_equal(batch[..., :3, 3], p)
    np.testing.assert_array_equal(batch[..., :3, :3], np.broadcast_to(np.eye(3), (5, 7, 3, 3)))
    np.testing.assert_array_equal(kinsim.transl(batch), p)  # transl(T): its translation
    np.testing.assert_array_equal(kinsim.transl(p[..., 0], p[..., 1], p[..., 2]), batch)


def test_rpy2r_is_extrinsic_xyz_as_scipy_and_robotics_toolbox() -> None:
    rpy = np.random.default_rng(RNG_SEED).uniform(-np.pi, np.pi, size=(500, 3))
    want = Rotation.from_euler("xyz", rpy).as_matrix()  # extrinsic X, Y, Z
    np.testing.assert_allclose(kinsim.rpy2r(rpy), want, atol=1e-14)
    np.testing.assert_allclose(kinsim.rpy2r(rpy[:, 0], rpy[:, 1], rpy[:, 2]), want, atol=1e-14)
    r, p, y = rpy[0]
    np.testing.assert_allclose(kinsim.rpy2r(r, p, y), _rz(y) @ _ry(p) @ _rx(r), atol=1e-15)
    np.testing.assert_allclose(kinsim.rpy2r(np.degrees(rpy), unit="deg"), want, atol=1e-14)
    t = kinsim.rpy2tr(rpy)
    np.testing.assert_allclose(t[:, :3, :3], want, atol=1e-14)
    np.testing.assert_array_equal(t[:, :3, 3], 0.0)


def test_tr2rpy_inverts_rpy2tr_away_from_gimbal_lock() -> None:
    rng = np.random.default_rng(RNG_SEED)
    rpy = np.stack(
        [
            rng.uniform(-np.pi, np.pi, 1000),
            rng.uniform(-np.pi / 2 + 1e-3, np.pi / 2 - 1e-3, 1000),
            rng.uniform(-np.pi, np.pi, 1000),
        ],
        axis=-1,
    )
    mats = Rotation.from_euler("xyz", rpy).as_matrix()
    np.testing.assert_allclose(kinsim.tr2rpy(mats), rpy, atol=1e-9)
    np.testing.assert_allclose(kinsim.tr2rpy(kinsim.rpy2tr(rpy)), rpy, atol=1e-9)
    np.testing.assert_allclose(kinsim.tr2rpy(mats, unit="deg"), np.degrees(rpy), atol=1e-7)


def test_pose_is_translation_then_rpy_as_a_model_files_tool() -> None:
    rng = np.random.default_rng(RNG_SEED)
    xyz = rng.uniform(-1, 1, size=(50, 3))
    rpy = rng.uniform(-np.pi, np.pi, size=(50, 3))
    got = kinsim.pose(xyz, rpy)
    want = np.zeros((50, 4, 4))
    want[:, :3, :3] = Rotation.from_euler("xyz", rpy).as_matrix()
    want[:, :3, 3] = xyz
    want[:, 3, 3] = 1.0
    np.testing.assert_allclose(got, want, atol=1e-14)
    for k in range(5):  # the DH table's own [tool] frame from xyz and rpy
        np.testing.assert_allclose(got[k], Frame.from_xyz_rpy(xyz[k], rpy[k]).matrix, atol=1e-15)
    np.testing.assert_array_equal(kinsim.pose([1, 2, 3]), kinsim.transl(1, 2, 3))
    np.testing.assert_allclose(
        kinsim.pose([0, 0, 0], [0, 0, 90], unit="deg")[:3, :3], _rz(math.pi / 2), atol=1e-15
    )


def test_trinv_times_the_transform_is_the_identity() -> None:
    rng = np.random.default_rng(RNG_SEED)
    t = kinsim.pose(rng.uniform(-1, 1, (100, 3)), rng.uniform(-np.pi, np.pi, (100, 3)))
    np.testing.assert_allclose(kinsim.trinv(t) @ t, np.broadcast_to(np.eye(4), t.shape), atol=1e-14)
    np.testing.assert_allclose(kinsim.trinv(t), np.linalg.inv(t), atol=1e-13)


@pytest.mark.parametrize(
    ("call", "field"),
    [
        (lambda: kinsim.transl(1, 2), "xyz"),
        (lambda: kinsim.transl([1, 2]), "xyz"),
        (lambda: kinsim.transl("a", "b", "c"), "xyz"),
        (lambda: kinsim.rotx(1.0, unit="grad"), "unit"),
        (lambda: kinsim.rotx(None), "angle"),  # type: ignore[arg-type]
        (lambda: kinsim.rotx(1j), "angle"),
        (lambda: kinsim.rpy2r([1, 2]), "rpy"),
        (lambda: kinsim.pose([1, 2, 3], [0, 0]), "rpy"),
        (lambda: kinsim.tr2rpy(np.eye(2)), "transform"),
        (lambda: kinsim.trinv(np.eye(3)), "transform"),
    ],
)
def test_pose_helpers_refuse_bad_input_naming_the_argument(call, field) -> None:  # type: ignore[no-untyped-def]
    with pytest.raises(kinsim.ParameterError) as info:
        call()
    assert info.value.field == field


# -- print(robot) and Jupyter --------------------------------------------------------------


def test_print_robot_is_the_lecture_puma_table_in_mm_and_degrees() -> None:
    # The seed lecture's PUMA 560 (modified DH): a2 = 431.8 mm, a3 = 20.32 mm,
    # d3 = 124.46 mm (the lecture's 0.1245 m, the model's 4.9 in), d4 = 431.8 mm.
    text = str(kinsim.load_robot("puma560"))
    lines = text.splitlines()
    assert lines[0] == "puma560: 6 joints RRRRRR, modified (Craig) DH"
    assert lines[1].split() == [
        "j", "name", "type", "alpha_{i-1}", "[deg]", "a_{i-1}", "[mm]", "theta_i", "[deg]",
        "d_i", "[mm]", "limits",
    ]  # fmt: skip
    rows = [line.split() for line in lines[2:8]]
    assert [r[:3] for r in rows] == [[str(i), f"joint{i}", "R"] for i in range(1, 7)]
    assert [r[3] for r in rows] == ["0", "-90", "0", "-90", "90", "-90"]  # alpha_{i-1}
    assert [r[4] for r in rows] == ["0", "0", "431.8", "20.32", "0", "0"]  # a_{i-1}
    assert [r[5] for r in rows] == [f"q{i}" for i in range(1, 7)]
    assert [r[6] for r in rows] == ["0", "0", "124.46", "431.8", "0", "0"]  # d_i
    # The lecture's PUMA joint limits [deg].
    assert rows[0][7:] == ["[-170,", "170]", "deg"]
    assert rows[1][7:] == ["[-225,", "45]", "deg"]
    assert rows[2][7:] == ["[-250,", "75]", "deg"]
    assert len(lines) == 8  # no base or tool line: both are the identity


def test_print_robot_standard_columns_prismatic_joint_offsets_and_tool() -> None:
    rows = (
        DHRow(JointType.REVOLUTE, alpha=math.pi / 2, a=0.25, d=0.1, theta=-math.pi / 6,
              lower=-math.pi / 2, upper=math.pi),
        DHRow(JointType.PRISMATIC, alpha=0.0, a=0.0, d=0.05, theta=math.pi / 2,
              lower=0.1, upper=0.6, name="slide"),
    )  # fmt: skip
    tool = Frame.from_xyz_rpy([0.0, 0.0, 0.12], [0.0, 0.0, math.pi / 2])
    robot = kinsim.Robot(DHTable("rp", Convention.STANDARD, rows, tool=tool))
    lines = str(robot).splitlines()
    assert lines[0] == "rp: 2 joints RP, standard DH"
    assert lines[1].split()[3:11] == [
        "theta_i", "[deg]", "d_i", "[mm]", "a_i", "[mm]", "alpha_i", "[deg]",
    ]  # fmt: skip
    assert lines[2].split() == ["1", "joint1", "R", "q1", "-", "30", "100", "250", "90",
                                "[-90,", "180]", "deg"]  # fmt: skip
    assert lines[3].split() == ["2", "slide", "P", "90", "q2", "+", "50", "0", "0",
                                "[100,", "600]", "mm"]  # fmt: skip
    assert lines[4] == "tool (2_T_tool): xyz = [0, 0, 120] mm, rpy = [0, 0, 90] deg"
    assert repr(robot) == "Robot('rp', dof=2, joint_types='RP')"  # repr unchanged


def test_repr_html_is_one_table_with_a_row_per_joint() -> None:
    import xml.etree.ElementTree as ET

    for name in BUILTINS:
        robot = kinsim.load_robot(name)
        page = robot._repr_html_()
        root = ET.fromstring(f"<div>{page}</div>")  # well-formed, parseable
        table = root.find("table")
        assert table is not None
        assert table.findtext("caption", "").startswith(f"{name}: {robot.dof} joints")
        body = table.findall("tbody/tr")
        assert len(body) == robot.dof
        head = [th.text for th in table.findall("thead/tr/th")]
        assert len(head) == 8
        assert [row.findall("td")[2].text for row in body] == list(robot.joint_types)


def test_print_linkage_is_its_model_file_in_mm_and_degrees() -> None:
    """``print(linkage)`` and Jupyter: every parameter of the model file, read here with
    tomllib (metres and degrees there), shown in mm and degrees."""
    import tomllib
    import xml.etree.ElementTree as ET

    five = tomllib.loads((ROOT / "models" / "fivebar" / "fivebar.toml").read_text())
    text = str(kinsim.load_mechanism("fivebar"))
    lines = text.splitlines()
    assert lines[0].startswith("fivebar: fivebar closed chain, 2 degrees of freedom, driven t1, t3")
    assert lines[1].split() == ["parameter", "value", "what"]
    table = {line.split()[0]: line.split()[1:] for line in lines[2:9]}
    for key, metres in five["links"].items():
        assert table[key][:2] == [f"{metres * 1000:g}", "mm"], key
    home = five["home"]
    assert table["home"][:3] == [f"{home['t1']:g},", f"{home['t3']:g}", "deg"]
    assert table["home"][-1] == home["mode"]
    assert lines[-1] == five["description"]

    dog = tomllib.loads((ROOT / "models" / "doggy" / "doggy.toml").read_text())
    mech = kinsim.load_mechanism("doggy")
    rows = {r[0]: r for r in mech.parameter_rows()}
    for side in ("rear", "front"):
        leg = dog[side]
        assert rows[f"{side}.thigh"][1] == f"{leg['thigh'] * 1000:g} mm"
        assert rows[f"{side}.shank"][1] == f"{leg['shank'] * 1000:g} mm"
        assert rows[f"{side}.shank"][2].endswith(f"knee {leg['knee']}")
        hx, hy = (v * 1000 for v in leg["hip"])
        assert rows[f"{side}.hip"][1] == f"({hx:g}, {hy:g}) mm"
    x, y, phi = dog["home"]["body"]
    assert rows["home"][1] == f"({x * 1000:g}, {y * 1000:g}) mm, {phi:g} deg"
    for m in (kinsim.load_mechanism("fivebar"), mech):
        root = ET.fromstring(f"<div>{m._repr_html_()}</div>")  # well-formed, parseable
        body = root.findall("table/tbody/tr")
        assert [[td.text for td in tr.findall("td")] for tr in body] == [
            list(r) for r in m.parameter_rows()
        ]


# -- Jacobians in the world and the tool frame ---------------------------------------------

H = 1e-3


def _fd(robot: kinsim.Robot, q: np.ndarray, frame: str) -> np.ndarray:
    """Five-point central differences of FK: linear rows dp/dq, angular rows from dR/dq;
    for the tool frame both taken in the tool's axes (R^T dp/dq and vee(R^T dR/dq))."""
    n = q.shape[1]
    step = H * np.eye(n)
    q_k = np.concatenate([q[:, None, :] + k * step for k in (2.0, 1.0, -1.0, -2.0)], axis=1)
    t = robot.fk(q_k).reshape(q.shape[0], 4, n, 4, 4)
    r0 = robot.fk(q)[:, None, :3, :3]
    t_dot = np.einsum("k,nkjab->njab", np.array([-1.0, 8.0, -8.0, 1.0]) / (12 * H), t)
    rt = np.swapaxes(r0, -1, -2)
    if frame == "world":
        v = t_dot[..., :3, 3]
        omega = t_dot[..., :3, :3] @ rt  # skew(w) in world axes
    else:
        v = (rt @ t_dot[..., :3, 3:4])[..., 0]
        omega = rt @ t_dot[..., :3, :3]  # skew(w) in tool axes
    w = 0.5 * np.stack(
        [
            omega[..., 2, 1] - omega[..., 1, 2],
            omega[..., 0, 2] - omega[..., 2, 0],
            omega[..., 1, 0] - omega[..., 0, 1],
        ],
        axis=-1,
    )
    return np.swapaxes(np.concatenate([v, w], axis=-1), -1, -2)


@pytest.mark.parametrize("name", BUILTINS)
@pytest.mark.parametrize("frame", ["world", "tool"])
def test_jacobian_in_each_frame_matches_finite_differences(name: str, frame: str) -> None:
    robot = kinsim.load_robot(name)
    q = robot.random_q(400, np.random.default_rng(RNG_SEED))
    got = robot.jacobian(q, frame=frame)
    assert got.shape == (400, 6, robot.dof)
    np.testing.assert_allclose(got, _fd(robot, q, frame), atol=1e-11)


def test_default_jacobian_is_the_world_frame_and_tool_rows_have_the_same_norms() -> None:
    robot = kinsim.load_robot("ur5e")
    q = robot.random_q(200, np.random.default_rng(RNG_SEED)).reshape(10, 20, 6)
    world = robot.jacobian(q)
    np.testing.assert_array_equal(world, robot.jacobian(q, frame="world"))
    tool = robot.jacobian(q, frame="tool")
    assert tool.shape == (10, 20, 6, 6)
    # A rotation keeps each column's linear and angular norms.
    for rows in (slice(0, 3), slice(3, 6)):
        np.testing.assert_allclose(
            np.linalg.norm(tool[..., rows, :], axis=-2),
            np.linalg.norm(world[..., rows, :], axis=-2),
            atol=1e-12,
        )
    with pytest.raises(kinsim.ParameterError, match="'world' or 'tool'"):
        robot.jacobian(q, frame="base")


@pytest.mark.slow
@pytest.mark.parametrize("name", ["puma560", "stanford", "ur5e", "panda"])
def test_tool_jacobian_matches_mj_jacsite_in_the_sites_axes(name: str) -> None:
    from kinsim.physics import serial_model
    from kinsim.physics.engine import mujoco
    from kinsim.physics.xml import to_xml

    robot = kinsim.load_robot(name)
    model = mujoco.MjModel.from_xml_string(to_xml(serial_model.robot_model(robot).root))
    data = mujoco.MjData(model)
    site = model.site("tool").id
    q = robot.random_q(200, np.random.default_rng(RNG_SEED))
    tool = robot.jacobian(q, frame="tool")
    world = robot.jacobian(q, frame="world")
    jacp, jacr = np.zeros((3, model.nv)), np.zeros((3, model.nv))
    worst_world = worst_tool = 0.0
    for i in range(q.shape[0]):
        data.qpos[:] = q[i]
        mujoco.mj_kinematics(model, data)
        mujoco.mj_comPos(model, data)
        mujoco.mj_jacSite(model, data, jacp, jacr, site)
        r = data.site_xmat[site].reshape(3, 3)  # MuJoCo's world_R_site
        mj_tool = np.vstack([r.T @ jacp, r.T @ jacr])
        worst_tool = max(worst_tool, float(np.abs(mj_tool - tool[i]).max()))
        worst_world = max(worst_world, float(np.abs(np.vstack([jacp, jacr]) - world[i]).max()))
    assert worst_world <= 1e-9
    assert worst_tool <= 1e-9
