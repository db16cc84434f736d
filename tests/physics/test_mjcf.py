"""MJCF generation: compiles, matches the committed files, qpos = DH variables."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from kinsim.cli import main
from kinsim.errors import BuildCheckError, SettingsError
from kinsim.ik.robot import Robot, load_robot
from kinsim.model.catalog import builtin_robot_names, models_root
from kinsim.model.dh import Convention, DHRow, DHTable, Frame, JointType
from kinsim.model.transforms import pose_error
from kinsim.physics import rig_serial
from kinsim.physics import serial_model as km
from kinsim.physics.build import build
from kinsim.physics.check import check
from kinsim.physics.engine import mujoco
from kinsim.physics.settings import SimSettings
from kinsim.physics.xml import to_xml

ROBOTS = builtin_robot_names()


def _compile(robot: Robot, settings: SimSettings | None = None) -> mujoco.MjModel:
    return mujoco.MjModel.from_xml_string(to_xml(km.robot_model(robot, settings).root))


R, P = JointType.REVOLUTE, JointType.PRISMATIC


def _custom_tables() -> list[DHTable]:
    """Tables of our own: both conventions, R and P joints, odd twists, base and tool."""
    base = Frame.from_xyz_rpy([0.3, -0.2, 0.5], [0.3, -0.7, 1.9])
    tool = Frame.from_xyz_rpy([0.05, 0.02, 0.11], [-1.1, 0.4, 2.5])
    rows = (
        DHRow(R, 0.0, 0.0, 0.25, 0.3, -2.5, 2.5),
        DHRow(P, -math.pi / 2, 0.1, 0.2, 0.4, 0.1, 0.6),
        DHRow(R, 0.7, 0.35, -0.05, -0.2, -3.0, 3.0),
        DHRow(R, math.pi / 2, 0.0, 0.3, 1.0, -2.0, 2.0),
        DHRow(P, -1.2, 0.05, 0.0, 0.0, -0.2, 0.3),
        DHRow(R, math.pi / 3, 0.02, 0.07, 0.0, -math.pi, math.pi),
    )
    return [
        DHTable("custom_modified", Convention.MODIFIED, rows, base=base, tool=tool),
        DHTable("custom_standard", Convention.STANDARD, rows, base=base, tool=tool),
    ]


@pytest.mark.parametrize("name", ROBOTS)
def test_committed_models_compile_and_match_fk(name: str) -> None:
    robot = load_robot(name)
    folder = models_root() / name
    model = mujoco.MjModel.from_xml_path(str(folder / f"{name}.xml"))
    scene = mujoco.MjModel.from_xml_path(str(folder / "scene.xml"))
    assert scene.nbody == model.nbody
    assert model.nq == robot.dof
    assert model.nactuator == robot.dof
    np.testing.assert_array_equal(model.jnt_range, robot.limits)
    np.testing.assert_array_equal(model.actuator_ctrlrange, robot.limits)
    assert model.nkey == 1
    # The committed text (read back from disk) keeps full precision.
    data = mujoco.MjData(model)
    rng = np.random.default_rng(7)
    q = robot.random_q(200, rng)
    tool = model.site("tool").id
    frames = [model.site(f"frame{k}").id for k in range(robot.dof + 1)]
    fk_all, fk = robot.fk_all(q), robot.fk(q)
    worst = 0.0
    for i in range(q.shape[0]):
        data.qpos[:] = q[i]
        mujoco.mj_kinematics(model, data)
        for k, s in enumerate(frames):
            worst = max(worst, float(np.abs(data.site_xpos[s] - fk_all[i, k, :3, 3]).max()))
        worst = max(worst, float(np.abs(data.site_xmat[tool].reshape(3, 3) - fk[i, :3, :3]).max()))
        worst = max(worst, float(np.abs(data.site_xpos[tool] - fk[i, :3, 3]).max()))
    assert worst <= 1e-12


def test_build_check_passes_and_is_byte_identical() -> None:
    assert main(["build", "--check"]) == 0
    robot = load_robot("puma560")
    assert km.robot_xml(robot) == km.robot_xml(robot)
    assert km.robot_xml(robot) == (models_root() / "puma560" / "puma560.xml").read_text()


def test_build_check_names_a_stale_file(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    real = km.robot_xml
    monkeypatch.setattr(
        rig_serial, "robot_xml", lambda robot, settings=None: real(robot) + "<!-- x -->"
    )
    with pytest.raises(BuildCheckError) as info:
        build(["planar_3r"], check=True)
    assert [p.name for p in info.value.paths] == ["planar_3r.xml"]
    assert main(["build", "--check", "planar_3r"]) == 1
    assert "planar_3r.xml" in capsys.readouterr().err


def test_build_rejects_unknown_robot(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["build", "--check", "no_such_robot"]) == 2
    assert "no_such_robot" in capsys.readouterr().err


@pytest.mark.parametrize("table", _custom_tables(), ids=lambda t: t.name)
def test_custom_tables_consistent(table: DHTable) -> None:
    result = check(Robot(table), samples=10_000, seed=3)
    assert max(result.figures.values()) <= 1e-9
    assert len(result.figures) == 4


@pytest.mark.parametrize("table", _custom_tables(), ids=lambda t: t.name)
def test_jacobian_matches_mj_jacsite(table: DHTable) -> None:
    robot = Robot(table)
    model = _compile(robot)
    data = mujoco.MjData(model)
    site = model.site("tool").id
    q = robot.random_q(300, np.random.default_rng(11))
    jac = robot.jacobian(q)
    jacp, jacr = np.zeros((3, model.nv)), np.zeros((3, model.nv))
    worst = 0.0
    for i in range(q.shape[0]):
        data.qpos[:] = q[i]
        mujoco.mj_kinematics(model, data)
        mujoco.mj_comPos(model, data)
        mujoco.mj_jacSite(model, data, jacp, jacr, site)
        worst = max(worst, float(np.abs(np.vstack([jacp, jacr]) - jac[i]).max()))
    assert worst <= 1e-9


def test_standard_frames_are_the_tables_own() -> None:
    table = _custom_tables()[1]
    robot = Robot(table)
    model = _compile(robot)
    data = mujoco.MjData(model)
    q = robot.random_q(1, np.random.default_rng(0))[0]
    data.qpos[:] = q
    mujoco.mj_kinematics(model, data)
    # Standard frame k sits at the end of link k: frame 1 is offset from joint 2's body.
    t = np.eye(4)
    t[:3, :3] = data.site_xmat[model.site("frame1").id].reshape(3, 3)
    t[:3, 3] = data.site_xpos[model.site("frame1").id]
    assert pose_error(t, robot.fk_all(q)[1]).position <= 1e-12


def test_model_settings_are_written() -> None:
    robot = load_robot("planar_rpr")
    settings = SimSettings(timestep=0.002, gravity=False, integrator="RK4")
    model = _compile(robot, settings)
    assert model.opt.timestep == 0.002
    assert model.opt.integrator == mujoco.mjtIntegrator.mjINT_RK4
    np.testing.assert_array_equal(model.opt.gravity, 0.0)
    assert model.jnt_type[1] == mujoco.mjtJoint.mjJNT_SLIDE
    # home is the model file's ready pose; the IK's reference is zero, clipped in.
    np.testing.assert_array_equal(model.key_qpos[0], [math.radians(30.0), 0.5, math.radians(60.0)])
    np.testing.assert_array_equal(robot.home_config(), [0.0, 0.2, 0.0])
    assert np.all(model.body_mass[2:] > 0)
    assert np.all(model.body_gravcomp[2:] == 1)


@pytest.mark.parametrize("kwargs", [{"timestep": 0.0}, {"bandwidth": -1.0}, {"integrator": "x"}])
def test_bad_settings(kwargs: dict[str, object]) -> None:
    with pytest.raises(SettingsError, match="SimSettings"):
        SimSettings(**kwargs)  # type: ignore[arg-type]


_angle = st.floats(-math.pi, math.pi, allow_nan=False)
_length = st.floats(-0.5, 0.5, allow_nan=False)


@st.composite
def _tables(draw: st.DrawFn) -> DHTable:
    n = draw(st.integers(1, 7))
    rows = []
    for _ in range(n):
        prismatic = draw(st.booleans())
        lo = draw(st.floats(-1.0, 0.9)) if prismatic else draw(st.floats(-3.0, 0.0))
        hi = lo + draw(st.floats(0.05, 1.0)) if prismatic else draw(st.floats(0.0, 3.0))
        rows.append(
            DHRow(
                P if prismatic else R,
                draw(_angle),
                draw(_length),
                draw(_length),
                draw(_angle),
                lo,
                hi,
            )
        )
    conv = draw(st.sampled_from([Convention.MODIFIED, Convention.STANDARD]))
    xyz = st.lists(_length, min_size=3, max_size=3)
    rpy = st.lists(_angle, min_size=3, max_size=3)
    base = Frame.from_xyz_rpy(draw(xyz), draw(rpy))
    tool = Frame.from_xyz_rpy(draw(xyz), draw(rpy))
    return DHTable("random", conv, tuple(rows), base=base, tool=tool)


@pytest.mark.slow
@settings(max_examples=25, deadline=None)
@given(_tables())
def test_any_table_builds_a_consistent_model(table: DHTable) -> None:
    robot = Robot(table)
    result = check(robot, samples=500, seed=0)
    assert result.passed, result
    model = _compile(robot)
    assert model.nu == robot.dof
