"""Scenario files: bad ones fail with one exact line, good ones load in SI units.

The corpus in tests/data/bad_scenarios/ holds one mistake per file; each file's exact
expected message is kept here. ``kinsim run`` must refuse a bad file before it runs or
records anything. Good files are checked for unit conversion (against hand-written SI
values), defaults and robot files resolved next to the scenario. Hypothesis then puts
random values into random fields, and random edits into the TOML text: every outcome is a
Scenario or a ScenarioError, never another exception.
"""

from __future__ import annotations

import copy
import dataclasses
import math
import os
import subprocess
import sys
import tomllib
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from kinsim.errors import ScenarioError
from kinsim.model.catalog import searched
from kinsim.model.fields import Fields
from kinsim.physics.settings import SimSettings
from kinsim.scenario.load import load_scenario, parse_scenario, scenario_files
from kinsim.scenario.spec import Scenario, Tolerances
from kinsim.scenario.trajectory import TimeScaling

BAD = Path(__file__).parents[1] / "data" / "bad_scenarios"
SCENARIOS = Path(__file__).resolve().parents[2] / "scenarios"
ROBOTS = "panda, planar_3r, planar_rpr, puma560, stanford, ur5e, doggy, fivebar"

# file stem -> (field, reason): the message is "<path>: <field>: <reason>" ("{bad}" is the
# corpus folder, for messages that quote a second file).
EXPECTED: dict[str, tuple[str, str]] = {
    "toml_syntax_error": ("", "TOML syntax error: Invalid value (at line 8, column 11)"),
    "not_utf8": (
        "",
        "cannot be read (UnicodeDecodeError: 'utf-8' codec can't decode byte 0xe9 in "
        "position 12: invalid continuation byte)",
    ),
    "missing_robot": ("robot", "missing; this key is required"),
    "missing_path": ("path", "missing; this key is required"),
    "missing_angle_unit": ("angle_unit", "missing; this key is required"),
    "missing_length_unit": ("length_unit", "missing; this key is required"),
    "unknown_top_key": (
        "speed",
        "unknown key; expected one of angle_unit, description, expect, ik, length_unit, limits, "
        "name, obstacles, path, record, robot, sim, tolerances",
    ),
    "unknown_robot": (
        "robot",
        f"expected a built-in robot ({ROBOTS}) or a model file path, got 'puma561'"
        + f"; {searched('puma561')}",
    ),
    "robot_model_does_not_load": (
        "robot",
        "the model does not load: {bad}/../bad_models/limits_inverted.toml: joints[3].limits: "
        "expected lower <= upper, got [90.0, -90.0]",
    ),
    "bad_angle_unit": ("angle_unit", "expected one of 'deg', 'rad', got 'degrees'"),
    "bad_length_unit": ("length_unit", "expected one of 'm', 'mm', got 'cm'"),
    "bad_name": (
        "name",
        "expected a name of letters, digits, '_', '.' and '-' (not starting with '.' or '-'), "
        "got 'my circle'",
    ),
    "bad_expect": (
        "expect",
        "expected one of 'pass', 'unreachable', 'collision', 'torque', got 'fail'",
    ),
    "path_not_table": ("path", "expected a table, got a string"),
    "missing_path_kind": ("path.kind", "missing; this key is required"),
    "unknown_path_kind": (
        "path.kind",
        "expected one of 'joint', 'line', 'circle', 'poses', 'branch_tour', 'lissajous', "
        "'self_motion', got 'spline'",
    ),
    "unknown_path_key": (
        "path.speed",
        "unknown key; expected one of center, duration, kind, normal, orientation, radius, rpy, "
        "start_angle, time_scaling, turns",
    ),
    "circle_missing_radius": ("path.radius", "missing; this key is required"),
    "branch_tour_unreachable": ("path.pose", "no IK solution within the joint limits"),
    "duration_negative": ("path.duration", "expected a number > 0, got -4.0"),
    "duration_zero": ("path.duration", "expected a number > 0, got 0"),
    "duration_nan": ("path.duration", "expected a finite number, got nan"),
    "duration_too_long": (
        "path.duration",
        "expected at most 20,000,000 samples of 0.001 s (20000 s), got 50000 s",
    ),
    "duration_string": ("path.duration", "expected a number, got a string"),
    "radius_string": ("path.radius", "expected a number, got a string"),
    "huge_integer": ("path.radius", "expected a finite number, got an integer too large"),
    "center_inf": ("path.center[1]", "expected a finite number, got inf"),
    "center_two_values": ("path.center", "expected an array of 3 numbers, got 2"),
    "normal_zero": ("path.normal", "expected a non-zero vector"),
    "bad_time_scaling": (
        "path.time_scaling",
        "expected one of 'linear', 'cubic', 'quintic', got 'cosine'",
    ),
    "bad_orientation": ("path.orientation", "expected one of 'fixed', 'interpolate', got 'slerp'"),
    "line_end_unknown_key": ("path.end.quat", "unknown key; expected one of rpy, xyz"),
    "line_start_without_rpy": ("path.start.rpy", "missing; this key is required"),
    "joint_waypoint_length": ("path.waypoints[1]", "expected an array of 3 numbers, got 2"),
    "joint_waypoint_boolean": ("path.waypoints[1][1]", "expected a number, got a boolean"),
    "joint_too_few_waypoints": ("path.waypoints", "expected at least 2 joint waypoints"),
    "poses_one_waypoint": ("path.waypoints", "expected at least 2 entries"),
    "lissajous_on_serial_robot": (
        "path.kind",
        "kind = 'lissajous' is for linkages (doggy, fivebar); a serial robot takes joint, line, "
        "circle, poses, branch_tour or self_motion",
    ),
    "linkage_with_line": ("path.kind", "a linkage robot takes kind = 'lissajous'"),
    "lissajous_center_four_values": (
        "path.center",
        "expected [x, y] (five-bar end point) or [x, y, phi] (body)",
    ),
    "linkage_with_q_start": ("ik.q_start", "not used by linkage scenarios; remove it"),
    "bad_policy": (
        "ik.policy",
        "expected one of 'continuous', 'branch', 'collision_free', got 'nearest'",
    ),
    "unknown_ik_key": (
        "ik.seed",
        "unknown key; expected one of branch, policy, q_start, redundancy, solver, timeout",
    ),
    "branch_without_label": (
        "ik.branch",
        "missing; policy = 'branch' needs the branch label to follow",
    ),
    "branch_label_without_policy": ("ik.branch", "only allowed with policy = 'branch'"),
    "branch_unknown_label": (
        "ik.branch",
        "expected one of the robot's IK branches (down, up), got 'elbow-down'",
    ),
    "branch_on_numeric_robot": (
        "ik.branch",
        "policy = 'branch' needs a robot with a closed-form IK; this one is solved numerically "
        "(one branch)",
    ),
    "q_start_wrong_length": ("ik.q_start", "expected an array of 6 numbers, got 3"),
    "collision_free_without_obstacles": (
        "ik.policy",
        "collision_free needs at least one [[obstacles]] entry",
    ),
    "obstacles_not_tables": (
        "obstacles",
        "expected an array of tables ([[obstacles]]), got an array holding a string",
    ),
    "obstacle_missing_pos": ("obstacles[0].pos", "missing; this key is required"),
    "obstacle_unknown_kind": (
        "obstacles[0].kind",
        "expected one of 'box', 'sphere', got 'cylinder'",
    ),
    "obstacle_size_negative": ("obstacles[0].size", "expected sizes > 0"),
    "obstacle_sphere_three_sizes": (
        "obstacles[0].size",
        "a sphere takes [radius], got 3 numbers",
    ),
    "unknown_sim_key": (
        "sim.friction",
        "unknown key; expected one of bandwidth, computed_torque, dampratio, feedforward, "
        "gravity, integrator, timestep",
    ),
    "sim_timestep_negative": ("sim.timestep", "expected a number > 0, got -0.001"),
    "sim_gravity_string": ("sim.gravity", "expected true or false, got a string"),
    "sim_integrator_unknown": (
        "sim.integrator",
        "expected one of implicitfast, implicit, Euler, RK4, got 'semi-implicit'",
    ),
    "tolerance_negative": ("tolerances.tracking", "expected a number > 0, got -0.001"),
    "tolerance_zero": ("tolerances.task", "expected a number > 0, got 0"),
    "tolerance_clearance_negative": (
        "tolerances.clearance",
        "expected a clearance >= 0 m, got -0.001",
    ),
    "tolerance_clearance_nan": ("tolerances.clearance", "expected a finite number, got nan"),
    "sim_computed_torque_linkage": (
        "sim.computed_torque",
        "expected a serial arm: a closed chain's torques need its loop forces",
    ),
    "tolerance_clearance_huge": (
        "tolerances.clearance",
        "expected a number in [-1, 1] m, got 1e+308",
    ),
    "tolerance_unknown_key": (
        "tolerances.orientation",
        "unknown key; expected one of clearance, consistency, settle, task, task_rot, "
        "tracking, tracking_rot",
    ),
    "settle_longer_than_path": (
        "tolerances.settle",
        "expected less than path.duration (4 s), got 5 s",
    ),
}


def test_corpus_is_complete() -> None:
    on_disk = sorted(p.stem for p in BAD.glob("*.toml"))
    assert on_disk == sorted(EXPECTED)
    assert len(on_disk) >= 15


@pytest.mark.parametrize("stem", sorted(EXPECTED))
def test_bad_file_message(stem: str) -> None:
    path = BAD / f"{stem}.toml"
    field, reason = EXPECTED[stem]
    reason = reason.replace("{bad}", str(BAD))
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    err = info.value
    where = f"{path}: {field}" if field else str(path)
    assert str(err) == f"{where}: {reason}"
    assert (err.path, err.field, err.reason) == (str(path), field, reason)
    assert "\n" not in str(err)


def _kinsim(*args: str, umask: int = -1) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "kinsim", *args],
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
        umask=umask,
    )


@pytest.mark.slow
@pytest.mark.parametrize("stem", ["toml_syntax_error", "duration_nan", "unknown_robot"])
def test_run_refuses_a_bad_file_with_one_line_and_writes_nothing(stem: str, tmp_path: Path) -> None:
    path = BAD / f"{stem}.toml"
    logs = tmp_path / "logs"
    proc = _kinsim("run", str(path), "--logs", str(logs))
    assert proc.returncode == 2
    assert proc.stdout == ""
    field, reason = EXPECTED[stem]
    where = f"{path}: {field}" if field else str(path)
    assert proc.stderr == f"kinsim: error: {where}: {reason}\n"
    assert "Traceback" not in proc.stderr
    assert not logs.exists() or not any(logs.iterdir())


@pytest.mark.slow
def test_run_validates_every_file_before_running_any(tmp_path: Path) -> None:
    # The second file's branch label is only known to be wrong from the robot's IK: it
    # must still be refused before the first (good) scenario runs and records.
    good = SCENARIOS / "planar3r_elbow_down.toml"
    bad = BAD / "branch_unknown_label.toml"
    logs = tmp_path / "logs"
    proc = _kinsim("run", str(good), str(bad), "--logs", str(logs))
    assert proc.returncode == 2
    assert proc.stdout == ""
    assert proc.stderr.count("\n") == 1
    assert proc.stderr.startswith(f"kinsim: error: {bad}: ik.branch: ")
    assert not logs.exists() or not any(logs.iterdir())


# ---------------------------------------------------------------------------------------
# Good files

DEG = math.pi / 180.0


def _rot(rpy_deg: list[float]) -> np.ndarray:
    """Fixed-axis X-Y-Z rotation written out by hand: Rz(yaw) Ry(pitch) Rx(roll)."""
    r, p, y = (v * DEG for v in rpy_deg)
    rx = np.array([[1, 0, 0], [0, math.cos(r), -math.sin(r)], [0, math.sin(r), math.cos(r)]])
    ry = np.array([[math.cos(p), 0, math.sin(p)], [0, 1, 0], [-math.sin(p), 0, math.cos(p)]])
    rz = np.array([[math.cos(y), -math.sin(y), 0], [math.sin(y), math.cos(y), 0], [0, 0, 1]])
    return rz @ ry @ rx


def _write(folder: Path, name: str, text: str) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / name
    path.write_text(text, encoding="utf-8")
    return path


STANFORD_MM = """
robot = "stanford"
angle_unit = "deg"
length_unit = "mm"

[path]
kind = "joint"
duration = 2.5
time_scaling = "cubic"
waypoints = [[30, 60, 600, 0, 30, 0], [-45, 90, 350, 160, -90, 150]]

[ik]
q_start = [10, 20, 450, 30, 40, 50]

[tolerances]
consistency = 1e-6
tracking = 2
tracking_rot = 1
task = 0.5
settle = 0.25

[[obstacles]]
kind = "box"
name = "crate"
pos = [200, -100, 450]
size = [60, 70, 80]
rpy = [0, 0, 90]

[[obstacles]]
kind = "sphere"
pos = [0, 300, 100]
size = [25]
"""


def test_units_are_converted_at_loading(tmp_path: Path) -> None:
    sc = load_scenario(_write(tmp_path, "stanford_mm.toml", STANFORD_MM))
    # Stanford arm: joint 3 is the prismatic boom (mm -> m), the others revolute (deg -> rad).
    np.testing.assert_allclose(
        sc.motion.waypoints,
        [
            [30 * DEG, 60 * DEG, 0.6, 0.0, 30 * DEG, 0.0],
            [-0.25 * math.pi, 0.5 * math.pi, 0.35, 160 * DEG, -0.5 * math.pi, 150 * DEG],
        ],
        rtol=1e-15,
    )
    assert sc.q_start is not None
    np.testing.assert_allclose(
        sc.q_start, [10 * DEG, 20 * DEG, 0.45, 30 * DEG, 40 * DEG, 50 * DEG], rtol=1e-15
    )
    assert sc.motion.duration == 2.5
    assert sc.motion.time_scaling is TimeScaling.CUBIC
    tol = sc.tolerances
    assert tol.consistency == pytest.approx(1e-9, rel=1e-12)
    assert (tol.tracking, tol.task) == pytest.approx((2e-3, 5e-4), rel=1e-12)
    assert tol.tracking_rot == pytest.approx(DEG, rel=1e-12)
    assert tol.settle == 0.25  # seconds are seconds in either unit system
    box, ball = sc.obstacles
    assert (box.kind, box.name, ball.kind, ball.name) == ("box", "crate", "sphere", "obstacle1")
    assert box.pos == pytest.approx((0.2, -0.1, 0.45))
    assert box.size == pytest.approx((0.06, 0.07, 0.08))
    assert box.rpy == pytest.approx((0.0, 0.0, math.pi / 2))
    assert ball.pos == pytest.approx((0.0, 0.3, 0.1))
    assert ball.size == pytest.approx((0.025,))


def test_cartesian_paths_in_mm_and_deg(tmp_path: Path) -> None:
    circle = load_scenario(
        _write(
            tmp_path,
            "circle.toml",
            'robot = "puma560"\nangle_unit = "deg"\nlength_unit = "mm"\n'
            '[path]\nkind = "circle"\nduration = 3\ncenter = [500, 100, 300]\nradius = 80\n'
            "rpy = [180, 10, 30]\nnormal = [0, 1, 1]\nturns = 2.5\nstart_angle = 45\n",
        )
    )
    m = circle.motion
    assert m.center == pytest.approx((0.5, 0.1, 0.3))
    assert m.radius == pytest.approx(0.08)
    assert m.normal == (0.0, 1.0, 1.0)
    assert m.turns == 2.5
    assert m.start_angle == pytest.approx(math.pi / 4)
    np.testing.assert_allclose(m.pose_array()[0, :3, :3], _rot([180, 10, 30]), atol=1e-15)

    line = load_scenario(
        _write(
            tmp_path,
            "line.toml",
            'robot = "puma560"\nangle_unit = "deg"\nlength_unit = "mm"\n'
            '[path]\nkind = "line"\nduration = 2\norientation = "interpolate"\n'
            "start = { xyz = [500, 150, 300], rpy = [180, 0, 0] }\n"
            "end = { xyz = [600, -150, 250], rpy = [170, 20, -45] }\n",
        )
    )
    start, end = line.motion.pose_array()
    np.testing.assert_allclose(start[:3, 3], [0.5, 0.15, 0.3], rtol=1e-15)
    np.testing.assert_allclose(end[:3, 3], [0.6, -0.15, 0.25], rtol=1e-15)
    np.testing.assert_allclose(start[:3, :3], _rot([180, 0, 0]), atol=1e-15)
    np.testing.assert_allclose(end[:3, :3], _rot([170, 20, -45]), atol=1e-15)
    np.testing.assert_array_equal(start[3], [0, 0, 0, 1])
    assert line.motion.orientation == "interpolate"

    # Radians and metres pass through unchanged.
    rad = load_scenario(
        _write(
            tmp_path,
            "rad.toml",
            'robot = "planar_rpr"\nangle_unit = "rad"\nlength_unit = "m"\n'
            '[path]\nkind = "joint"\nduration = 1\n'
            "waypoints = [[0.5, 0.3, -1.0], [1.0, 0.7, 2.0]]\n",
        )
    )
    assert rad.motion.waypoints == ((0.5, 0.3, -1.0), (1.0, 0.7, 2.0))


def test_linkage_lissajous_units(tmp_path: Path) -> None:
    body = load_scenario(
        _write(
            tmp_path,
            "doggy.toml",
            'robot = "doggy"\nangle_unit = "deg"\nlength_unit = "mm"\n'
            '[path]\nkind = "lissajous"\nduration = 2\ncenter = [10, 300, 5]\n'
            "amplitude = [20, 10, 2]\nfrequency = [0.5, 1, 2]\nphase = [90, 0, 180]\n",
        )
    )
    assert body.linkage
    assert body.robot == "doggy"
    m = body.motion
    assert m.center == pytest.approx((0.01, 0.3, 5 * DEG))
    assert m.amplitude == pytest.approx((0.02, 0.01, 2 * DEG))
    assert m.frequency == (0.5, 1.0, 2.0)  # [Hz], no unit conversion
    assert m.phase == pytest.approx((math.pi / 2, 0.0, math.pi))
    point = load_scenario(
        _write(
            tmp_path,
            "fivebar.toml",
            'robot = "fivebar"\nangle_unit = "deg"\nlength_unit = "m"\n'
            '[path]\nkind = "lissajous"\nduration = 2\ncenter = [0.0, 0.2]\n'
            "amplitude = [0.02, 0.01]\nfrequency = [1, 2]\n",
        )
    )
    assert point.motion.phase == (0.0, 0.0)


def test_defaults(tmp_path: Path) -> None:
    path = _write(
        tmp_path,
        "plain_line.toml",
        'robot = "puma560"\nangle_unit = "deg"\nlength_unit = "m"\n'
        '[path]\nkind = "line"\nduration = 2\n'
        "start = { xyz = [0.5, 0.15, 0.3], rpy = [180, 20, 0] }\nend = { xyz = [0.6, 0.1, 0.3] }\n",
    )
    sc = load_scenario(path)
    assert sc.name == "plain_line"
    assert sc.path == path
    assert sc.source == path.read_text()
    assert sc.robot == "puma560"
    assert not sc.linkage
    assert (sc.description, sc.expect, sc.ik_policy, sc.ik_branch) == ("", "pass", "continuous", "")
    assert sc.q_start is None
    assert sc.sim == SimSettings()
    assert sc.tolerances == Tolerances()
    assert sc.obstacles == ()
    m = sc.motion
    assert (m.time_scaling, m.orientation) == (TimeScaling.QUINTIC, "fixed")
    # Without an end rpy the line keeps the start orientation.
    start, end = m.pose_array()
    np.testing.assert_array_equal(end[:3, :3], start[:3, :3])
    np.testing.assert_allclose(start[:3, :3], _rot([180, 20, 0]), atol=1e-15)
    circle = load_scenario(
        _write(
            tmp_path,
            "plain_circle.toml",
            'robot = "puma560"\nangle_unit = "rad"\nlength_unit = "m"\nname = "c-1"\n'
            '[path]\nkind = "circle"\nduration = 2\ncenter = [0.5, 0.1, 0.3]\nradius = 0.1\n'
            "rpy = [3.14, 0, 0]\n",
        )
    )
    assert circle.name == "c-1"
    assert (circle.motion.normal, circle.motion.turns, circle.motion.start_angle) == (
        (0.0, 0.0, 1.0),
        1.0,
        0.0,
    )


def test_sim_settings_and_tolerances_are_passed_through(tmp_path: Path) -> None:
    sc = load_scenario(
        _write(
            tmp_path,
            "sim.toml",
            'robot = "planar_3r"\nangle_unit = "deg"\nlength_unit = "m"\nexpect = "unreachable"\n'
            '[path]\nkind = "joint"\nduration = 1\nwaypoints = [[0, 0, 0], [10, 20, 30]]\n'
            '[sim]\ntimestep = 0.002\ngravity = false\nintegrator = "RK4"\nbandwidth = 100\n'
            "[tolerances]\nsettle = 0\n",
        )
    )
    assert sc.sim == SimSettings(timestep=0.002, gravity=False, integrator="RK4", bandwidth=100.0)
    assert sc.tolerances == dataclasses.replace(Tolerances(), settle=0.0)
    assert sc.expect == "unreachable"


MODEL = """
name = "two_link"
convention = "modified"
angle_unit = "deg"
length_unit = "m"

[[joints]]
type = "R"
alpha = 0
a = 0
d = 0
theta = 0
limits = [-170, 170]

[[joints]]
type = "P"
alpha = 0
a = 0.4
d = 0
theta = 0
limits = [0, 0.5]
"""


def test_robot_file_is_resolved_next_to_the_scenario(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    folder = tmp_path / "project" / "cells"
    model = _write(folder / "robots", "two_link.toml", MODEL)
    text = (
        'robot = "robots/two_link.toml"\nangle_unit = "deg"\nlength_unit = "mm"\n'
        '[path]\nkind = "joint"\nduration = 1\nwaypoints = [[0, 100], [90, 400]]\n'
    )
    scenario = _write(folder, "cell.toml", text)
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    monkeypatch.chdir(elsewhere)  # the working folder must not matter
    sc = load_scenario(scenario)
    assert Path(sc.robot).resolve() == model.resolve()
    np.testing.assert_allclose(sc.motion.waypoints, [[0.0, 0.1], [math.pi / 2, 0.4]], rtol=1e-15)
    # An absolute path works as well.
    sc = load_scenario(_write(folder, "abs.toml", text.replace("robots/two_link.toml", str(model))))
    assert Path(sc.robot) == model
    # A path relative to the working folder, not to the scenario, is not found.
    _write(elsewhere, "two_link.toml", MODEL)
    with pytest.raises(ScenarioError) as info:
        load_scenario(
            _write(folder, "cwd.toml", text.replace("robots/two_link.toml", "two_link.toml"))
        )
    assert info.value.field == "robot"
    assert info.value.reason.endswith("or a model file path, got 'two_link.toml'")


@pytest.mark.parametrize("path", scenario_files(SCENARIOS), ids=lambda p: p.stem)
def test_committed_scenarios_load(path: Path) -> None:
    sc = load_scenario(path)
    assert sc.name == path.stem
    assert sc.motion.duration > sc.tolerances.settle


# ---------------------------------------------------------------------------------------
# Fuzzing

FUZZ_PATH = Path("/nonexistent-kinsim-fuzz/fuzz.toml")


def _parse_or_error(source: dict[str, Any] | str) -> Scenario | ScenarioError:
    """Parse TOML text or a parsed dict as FUZZ_PATH; any other exception propagates."""
    f = Fields(FUZZ_PATH, ScenarioError)
    try:
        data = f.parse(source) if isinstance(source, str) else source
        return parse_scenario(data, FUZZ_PATH, "")
    except ScenarioError as exc:
        return exc


def _good(name: str) -> dict[str, Any]:
    return tomllib.loads((SCENARIOS / f"{name}.toml").read_text())


GOOD = {
    name: _good(name)
    for name in (
        "puma_circle",
        "puma_obstacle",
        "puma_branch_tour",
        "planar3r_elbow_down",
        "stanford_line",
    )
}
GOOD["ur5e_poses"] = _good("ur5e_poses")
GOOD["joint"] = {
    "robot": "planar_rpr",
    "angle_unit": "deg",
    "length_unit": "mm",
    "path": {"kind": "joint", "duration": 1.0, "waypoints": [[0, 300, 0], [40, 500, 10]]},
}
GOOD["fivebar"] = {
    "robot": "fivebar",
    "angle_unit": "deg",
    "length_unit": "m",
    "path": {
        "kind": "lissajous",
        "duration": 2.0,
        "center": [0.0, 0.2],
        "amplitude": [0.02, 0.02],
        "frequency": [1, 2],
    },
}
for _data in GOOD.values():
    assert isinstance(_parse_or_error(_data), Scenario)

toml_scalar = st.one_of(
    st.text(max_size=6),
    st.sampled_from(["deg", "mm", "branch", "box", "sphere", "circle", "lissajous", "up"]),
    st.sampled_from(["puma560", "fivebar", "ur5e", "../models/puma560/puma560.toml", "."]),
    st.integers(),
    st.integers(min_value=2**1023, max_value=2**1100),
    st.floats(),
    st.booleans(),
    st.datetimes(),
    st.dates(),
    st.times(),
)
toml_value = st.recursive(
    toml_scalar,
    lambda inner: (
        st.lists(inner, max_size=7) | st.dictionaries(st.text(max_size=6), inner, max_size=4)
    ),
    max_leaves=12,
)
FIELD_NAMES = [
    "robot",
    "name",
    "angle_unit",
    "length_unit",
    "expect",
    "description",
    "path",
    "kind",
    "duration",
    "time_scaling",
    "orientation",
    "waypoints",
    "start",
    "end",
    "xyz",
    "rpy",
    "center",
    "radius",
    "normal",
    "turns",
    "start_angle",
    "pose",
    "amplitude",
    "frequency",
    "phase",
    "ik",
    "policy",
    "branch",
    "q_start",
    "sim",
    "timestep",
    "gravity",
    "integrator",
    "bandwidth",
    "feedforward",
    "tolerances",
    "settle",
    "tracking",
    "obstacles",
    "size",
    "pos",
    "extra",
]


def _tables(node: Any, at: tuple[Any, ...] = ()) -> list[tuple[Any, ...]]:
    """Paths (key/index tuples) of every table and array inside ``node``, ``node`` first."""
    found = [at]
    items = node.items() if isinstance(node, dict) else enumerate(node)
    for key, value in items:
        if isinstance(value, dict | list):
            found += _tables(value, (*at, key))
    return found


@settings(max_examples=400, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data())
def test_fuzz_random_values_in_random_fields(data: st.DataObject) -> None:
    doc = copy.deepcopy(GOOD[data.draw(st.sampled_from(sorted(GOOD)))])
    for _ in range(data.draw(st.integers(1, 3))):
        where = data.draw(st.sampled_from(_tables(doc)))
        node = doc
        for key in where:
            node = node[key]
        value = data.draw(toml_value)
        if isinstance(node, dict):
            node[data.draw(st.sampled_from([*node, *FIELD_NAMES]))] = value
        elif node:
            node[data.draw(st.integers(0, len(node) - 1))] = value
    outcome = _parse_or_error(doc)
    if isinstance(outcome, ScenarioError):
        assert str(outcome).startswith(f"{FUZZ_PATH}: ")
        assert "\n" not in str(outcome)
    else:
        _check_valid(outcome)


def _check_valid(sc: Scenario) -> None:
    m = sc.motion
    assert math.isfinite(m.duration)
    assert m.duration > 0
    numbers = [*np.ravel(m.waypoints), *np.ravel(m.poses), *m.center, m.radius, *m.amplitude]
    assert all(math.isfinite(v) for v in numbers)
    assert sc.tolerances.settle < m.duration


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data())
def test_fuzz_edited_toml_text_never_crashes(data: st.DataObject) -> None:
    """Random deletions, insertions and replacements in a real scenario file's text."""
    name = data.draw(st.sampled_from(["puma_obstacle", "planar3r_elbow_up", "stanford_line"]))
    text = (SCENARIOS / f"{name}.toml").read_text()
    for _ in range(data.draw(st.integers(1, 4))):
        i = data.draw(st.integers(0, len(text)))
        j = data.draw(st.integers(i, min(len(text), i + 8)))
        insert = data.draw(
            st.sampled_from(["", "=", "[", "]", '"', "nan", "-", "0", "1e999", "x", "\n", "{"])
        )
        text = text[:i] + insert + text[j:]
    outcome = _parse_or_error(text)
    if isinstance(outcome, ScenarioError):
        assert str(outcome).startswith(f"{FUZZ_PATH}: ")
        assert "\n" not in str(outcome)
    else:
        _check_valid(outcome)


# ---------------------------------------------------------------------------------------
# Recordings follow the umask


@pytest.mark.parametrize("umask", [0o022, 0o027, 0o077], ids=oct)
def test_recording_mode_follows_the_umask(umask: int, tmp_path: Path) -> None:
    from kinsim.recording.write import RunData, write_recording

    empty = np.zeros((0, 1))
    data = RunData(
        scenario="perm",
        robot="none",
        scenario_source="",
        time=np.zeros(0),
        joint_names=("j1",),
        q_cmd=empty,
        q_sim=empty,
        body_names=(),
        body_poses=np.zeros((0, 0, 4, 4)),
        geoms=(),
        target_path=None,
        tool_cmd=np.zeros((0, 3)),
        tool_sim=np.zeros((0, 3)),
        errors={},
        manipulability=np.zeros(0),
    )
    previous = os.umask(umask)
    try:
        path = write_recording(data, tmp_path / "perm.rrd")
        # Overwriting an existing recording takes the umask too, not the old file's mode.
        path.chmod(0o600)
        write_recording(data, path)
    finally:
        os.umask(previous)
    assert path.stat().st_mode & 0o777 == 0o666 & ~umask
    assert [p.name for p in tmp_path.iterdir()] == ["perm.rrd"]  # no temp file left behind


@pytest.mark.slow
def test_kinsim_run_writes_recordings_under_the_umask(tmp_path: Path) -> None:
    scenario = _write(
        tmp_path,
        "tiny.toml",
        'robot = "planar_3r"\nangle_unit = "deg"\nlength_unit = "m"\n'
        '[path]\nkind = "joint"\nduration = 0.5\nwaypoints = [[0, 30, 0], [2, 32, 1]]\n'
        "[tolerances]\nsettle = 0.1\n",
    )
    logs = tmp_path / "logs"
    proc = _kinsim("run", str(scenario), "--logs", str(logs), umask=0o027)
    assert proc.returncode == 0, proc.stderr
    (rrd,) = logs.iterdir()
    assert rrd.name == "tiny.rrd"
    assert rrd.stat().st_mode & 0o777 == 0o640
