"""``kinsim import`` and ``kinsim export``: descriptions in and out, proven by MuJoCo.

References: the original DH table (an exported URDF imported back must be that robot),
kinsim's own generated MJCF files, hand-written URDF/MJCF files whose poses are worked
out by hand, and MuJoCo's own FK of the file (the certificate).
"""

from __future__ import annotations

import math
import tomllib
from pathlib import Path

import numpy as np
import pytest
from random_dh import random_tables

from kinsim.errors import ModelFileError, ParameterError
from kinsim.ik.robot import Robot, load_robot
from kinsim.model.catalog import builtin_robot_names, models_root
from kinsim.model.modelfile import parse_model
from kinsim.model.transforms import pose_error
from kinsim.physics import importer
from kinsim.physics.description import chain_fk, find_chain, load_description
from kinsim.physics.importer import import_robot, write_import
from kinsim.physics.rigs import rig_for
from kinsim.physics.urdf_export import export_urdf, urdf_text

ROBOTS = builtin_robot_names()


def same_robot(a: Robot, b: Robot, seed: int = 0, n: int = 2000) -> float:
    q = a.random_q(n, np.random.default_rng(seed))
    err = pose_error(a.fk(q), b.fk(q))
    return max(float(err.position.max()), float(err.rotation.max()))


@pytest.mark.parametrize("name", ROBOTS)
def test_exported_urdf_imports_back_as_the_same_robot(name: str, tmp_path: Path) -> None:
    robot = load_robot(name)
    text, cert = export_urdf(robot)
    assert cert.passed
    assert cert.samples == 10_000
    assert cert.position_error <= 1e-12
    assert cert.rotation_error <= 1e-12
    path = tmp_path / f"{name}.urdf"
    path.write_text(text)
    for convention in ("modified", "standard"):
        got = import_robot(path, tip=f"{name}_tool", convention=convention)
        assert got.certificate.passed
        back = Robot(got.table)
        assert back.joint_names == robot.joint_names
        np.testing.assert_allclose(back.limits, robot.limits, rtol=0, atol=1e-15)
        assert same_robot(robot, back) <= 1e-12


@pytest.mark.parametrize("name", ROBOTS)
def test_kinsims_own_mjcf_imports_back_at_its_tool_site(name: str) -> None:
    robot = load_robot(name)
    path = models_root() / name / f"{name}.xml"
    got = import_robot(path, tip="tool")
    assert got.kind == "mjcf"
    assert got.chain.tip_site
    assert got.certificate.passed
    assert same_robot(robot, Robot(got.table)) <= 1e-12
    # Without a tip: the last body of the one chain (the DH frame n), no tool offset.
    bare = import_robot(path)
    assert bare.chain.tip == f"link{robot.dof}"


@pytest.mark.slow
def test_random_tables_through_urdf_and_back(tmp_path: Path) -> None:
    rng = np.random.default_rng(8)
    for k, table in enumerate(random_tables(rng, 25)):
        robot = Robot(table)
        text = urdf_text(robot)
        path = tmp_path / f"r{k}.urdf"
        path.write_text(text)
        got = import_robot(path, tip=f"{table.name}_tool")
        assert got.certificate.passed
        assert same_robot(robot, Robot(got.table), seed=k) <= 1e-11


URDF_HEAD = '<robot name="{name}">\n<link name="base"/>\n'
INERTIAL = (
    '<inertial><mass value="1"/>'
    '<inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial>'
)


def urdf(tmp_path: Path, body: str, name: str = "hand") -> Path:
    path = tmp_path / f"{name}.urdf"
    path.write_text(URDF_HEAD.format(name=name) + body + "</robot>\n")
    return path


def joint(name: str, parent: str, child: str, kind: str = "revolute", extra: str = "") -> str:
    limit = '<limit lower="-1" upper="1" effort="1" velocity="1"/>' if kind != "continuous" else ""
    return (
        f'<joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/>'
        f'<origin xyz="0.5 0 0"/><axis xyz="0 0 1"/>{limit}{extra}</joint>\n'
        f'<link name="{child}">{INERTIAL}'
        '<visual><geometry><mesh filename="package://nowhere/missing.stl"/></geometry></visual>'
        '<collision><geometry><mesh filename="missing.dae"/></geometry></collision></link>\n'
    )


def test_missing_meshes_continuous_joints_and_the_joint_zero(tmp_path: Path) -> None:
    path = urdf(tmp_path, joint("j1", "base", "l1", "continuous") + joint("j2", "l1", "l2"))
    got = import_robot(path)
    assert got.certificate.passed
    assert got.table.rows[0].lower == -math.pi
    assert got.table.rows[0].upper == math.pi
    assert any("continuous" in n for n in got.notes)
    robot = Robot(got.table)
    # Hand-derived: two vertical axes at x = 0.5 and 1.0, the tip (link l2) at x = 1.0.
    q = np.array([0.3, -0.4])
    tip = np.array([0.5, 0.0]) + 0.5 * np.array([math.cos(0.3), math.sin(0.3)])
    assert robot.fk(q)[:2, 3] == pytest.approx(tip, abs=1e-15)
    assert robot.fk(np.zeros(2))[:3, 3] == pytest.approx([1.0, 0.0, 0.0], abs=1e-15)


def test_an_mjcf_joint_reference_is_not_the_zero(tmp_path: Path) -> None:
    # MuJoCo measures a hinge from its ref: at qpos = 0 the child is turned by -ref.
    path = tmp_path / "ref.xml"
    path.write_text(
        '<mujoco model="ref"><compiler angle="radian"/><worldbody><body name="a">'
        '<joint name="j" axis="0 0 1" ref="0.3" range="-1 1"/><geom size="0.1"/>'
        '<body name="b" pos="1 0 0"><geom size="0.1"/>'
        "</body></body></worldbody></mujoco>"
    )
    got = import_robot(path, tip="b")
    assert got.certificate.passed
    pose = Robot(got.table).fk(np.zeros(1))
    assert pose[:2, 3] == pytest.approx([math.cos(-0.3), math.sin(-0.3)], abs=1e-15)


def test_two_hinges_in_one_mjcf_body_are_two_rows(tmp_path: Path) -> None:
    path = tmp_path / "two.xml"
    path.write_text(
        '<mujoco model="two"><compiler angle="radian"/><worldbody><body name="a">'
        '<joint name="j1" axis="0 0 1" range="-2 2"/><joint name="j2" axis="0 1 0" '
        'range="-2 2"/><geom size="0.1"/><site name="tip" pos="0.4 0 0"/></body>'
        "</worldbody></mujoco>"
    )
    got = import_robot(path, tip="tip")
    assert got.table.dof == 2
    assert got.certificate.passed


def test_fixed_joints_fold_into_the_tool_and_names_are_made_safe(tmp_path: Path) -> None:
    fixed = (
        '<joint name="flange fix" type="fixed"><parent link="l1"/><child link="flange"/>'
        '<origin xyz="0 0 0.1" rpy="0 1.57079632679 0"/></joint><link name="flange"/>\n'
    )
    path = urdf(
        tmp_path,
        joint("my joint/1", "base", "l1")
        + joint("ärm\x07", "l1", "l2")
        + fixed.replace('"l1"', '"l2"'),
        name="ärm",
    )
    got = import_robot(path)
    assert got.chain.tip == "flange"
    assert got.table.joint_names == ("my_joint_1", "_rm_")
    assert got.table.name == "_rm"
    assert "joint my joint/1 named my_joint_1" in got.notes
    assert "joint '\\xe4rm\\x07' named _rm_" in got.notes
    assert got.certificate.passed
    parse_model(tomllib.loads(got.text), "back.toml")


def test_write_import_writes_what_kinsim_build_would(tmp_path: Path) -> None:
    path = urdf(tmp_path, joint("j1", "base", "l1") + joint("j2", "l1", "l2"))
    got = import_robot(path, name="handmade")
    files = write_import(got, tmp_path / "models")
    assert [p.name for p in files] == ["handmade.toml", "handmade.xml", "scene.xml"]
    table = parse_model(tomllib.loads(files[0].read_text()), files[0])
    rig = rig_for(Robot(table))
    assert files[1].read_text() == rig.model_xml()
    assert files[2].read_text() == rig.scene_xml()
    with pytest.raises(ParameterError, match="--force"):
        write_import(got, tmp_path / "models")
    assert write_import(got, tmp_path / "models", force=True) == files


def test_a_failed_certificate_writes_nothing(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    path = urdf(tmp_path, joint("j1", "base", "l1") + joint("j2", "l1", "l2"))
    real = importer.dh_from_axes

    def off_by_a_micron(*args: object, **kwargs: object) -> object:
        table = real(*args, **kwargs)  # type: ignore[arg-type]
        rows = list(table.rows)
        rows[1] = type(rows[1])(**{**rows[1].__dict__, "a": rows[1].a + 1e-6})
        return type(table)(**{**table.__dict__, "rows": tuple(rows)})

    monkeypatch.setattr(importer, "dh_from_axes", off_by_a_micron)
    got = import_robot(path)
    assert not got.certificate.passed
    assert got.certificate.position_error == pytest.approx(1e-6, rel=1e-6)
    with pytest.raises(ParameterError, match="nothing is written"):
        write_import(got, tmp_path / "models")
    assert not (tmp_path / "models").exists()


@pytest.mark.parametrize(
    ("body", "tip", "fragment"),
    [
        (
            joint("j0", "base", "l0") + joint("j", "l0", "l1", extra='<mimic joint="j0"/>'),
            None,
            "mimics another joint",
        ),
        (joint("j", "base", "l1", "planar"), None, "planar"),
        (joint("j", "base", "l1", "floating"), None, "free"),
        (
            joint("j", "base", "l1", "prismatic").replace("<limit", "<nolimit"),
            None,
            "without limits",
        ),
        (joint("a", "base", "l1") + joint("b", "base", "l2"), None, "branches"),
        (joint("a", "base", "l1"), "nowhere", "no link"),
        (
            '<joint name="f" type="fixed"><parent link="base"/><child link="c"/></joint>'
            '<link name="c"/>',
            None,
            "no joints",
        ),
    ],
)
def test_chains_kinsim_cannot_hold_are_refused(
    tmp_path: Path, body: str, tip: str | None, fragment: str
) -> None:
    path = urdf(tmp_path, body)
    with pytest.raises(ModelFileError, match=fragment) as info:
        import_robot(path, tip=tip)
    assert str(path) in str(info.value)
    assert "\n" not in str(info.value)


def test_mjcf_ball_and_free_joints_and_closed_loops_are_refused(tmp_path: Path) -> None:
    for kind, fragment in (("ball", "ball"), ("free", "free")):
        path = tmp_path / f"{kind}.xml"
        path.write_text(
            f'<mujoco><worldbody><body name="a"><joint type="{kind}" name="j"/><geom size="0.1"/>'
            "</body></worldbody></mujoco>"
        )
        with pytest.raises(ModelFileError, match=fragment):
            import_robot(path, tip="a")
    fivebar = models_root() / "fivebar" / "fivebar.xml"
    with pytest.raises(ModelFileError, match="branches"):
        import_robot(fivebar)
    desc = load_description(fivebar)
    left = [desc.model.body(i).name for i in range(desc.model.nbody)][-1]
    with pytest.raises(ModelFileError, match="closes a loop"):
        find_chain(desc, None, left)


def test_base_must_lie_above_the_tip_and_the_frame_is_the_base(tmp_path: Path) -> None:
    path = urdf(tmp_path, joint("j1", "base", "l1") + joint("j2", "l1", "l2"))
    with pytest.raises(ModelFileError, match="not on the way"):
        import_robot(path, base="l2", tip="l1")
    desc = load_description(path)
    chain = find_chain(desc, "l1", "l2")
    got = import_robot(path, base="l1", tip="l2")
    assert got.table.dof == 1
    q = np.array([[0.7]])
    assert chain_fk(desc, chain, q)[0] == pytest.approx(Robot(got.table).fk(q)[0], abs=1e-15)


@pytest.mark.parametrize(
    ("text", "fragment"),
    [
        ("not xml at all", "expected a URDF"),
        ("<html></html>", "<html>"),
        ("<robot name='x'><link name='a'/><joint name='j' type='revolute'>", "MuJoCo cannot"),
        (
            "<mujoco><worldbody><body><joint type='spiral'/></body></worldbody></mujoco>",
            "MuJoCo cannot",
        ),
    ],
)
def test_files_mujoco_cannot_read_are_one_line(tmp_path: Path, text: str, fragment: str) -> None:
    path = tmp_path / "bad.urdf"
    path.write_text(text)
    with pytest.raises(ModelFileError, match=fragment) as info:
        import_robot(path)
    assert "\n" not in str(info.value)


def test_an_mjcf_with_missing_assets_includes_and_sensors_imports(tmp_path: Path) -> None:
    # Meshes, textures and materials whose files do not exist, an included file, a sensor
    # and a contact pair on the mesh geom: kinematics only, none of it blocks the import.
    (tmp_path / "parts.xml").write_text(
        '<mujoco><worldbody><geom name="box" type="box" size="0.1 0.1 0.1" pos="1 1 0"/>'
        "</worldbody></mujoco>"
    )
    (tmp_path / "arm.xml").write_text(
        '<mujoco model="meshy"><compiler meshdir="nowhere" texturedir="nowhere" '
        'angle="radian"/><asset><mesh name="m1" file="link1.stl"/>'
        '<texture name="t" type="2d" file="wood.png"/><material name="mat" texture="t"/>'
        '</asset><include file="parts.xml"/><worldbody><body name="l1" pos="0 0 0.2">'
        '<joint name="j1" axis="0 0 1" range="-2 2"/><geom type="mesh" mesh="m1" '
        'material="mat" name="g1"/><body name="l2" pos="0.3 0 0"><joint name="j2" '
        'axis="0 1 0" range="-2 2"/><site name="tcp" pos="0.3 0 0" '
        'quat="0.7071067811865476 0 0.7071067811865476 0"/></body></body></worldbody>'
        '<sensor><framepos objtype="geom" objname="g1"/></sensor>'
        '<contact><pair geom1="g1" geom2="box"/></contact></mujoco>'
    )
    got = import_robot(tmp_path / "arm.xml", tip="tcp")
    assert got.certificate.passed
    assert got.table.dof == 2
    # Hand-derived: at q = 0 the site is 0.3 + 0.3 m along x at 0.2 m height, its z axis
    # turned onto x (90 deg about y).
    pose = Robot(got.table).fk(np.zeros(2))
    assert pose[:3, 3] == pytest.approx([0.6, 0.0, 0.2], abs=1e-15)
    assert pose[:3, 2] == pytest.approx([1.0, 0.0, 0.0], abs=1e-15)
