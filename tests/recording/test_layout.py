"""What a person sees of a recording: its layout read back from the file's blueprint, the
camera checked against the recorded geometry, the display series against the SI series."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from rerun.chunk import RrdReader

from kinsim.recording.entities import (
    MOTION_KINDS,
    PLOT_UNREACHABLE,
    body_entity,
    error_entity,
)
from kinsim.recording.layout import (
    CLEARANCE_TITLE,
    CONSISTENCY_FLOOR,
    CONSISTENCY_TITLE,
    DISPLAY,
    POSITION_TITLE,
    ROTATION_TITLE,
    TORQUE_TITLE,
    frame_camera,
    unreachable_stretches,
)
from kinsim.recording.read import ViewSpec, read_layout, read_recording
from kinsim.recording.write import write_recording
from kinsim.scenario.events import Event
from kinsim.scenario.result import RunData
from tests.recording.test_record import make_run

# The viewer's vertical field of view is 55 degrees; the 3D view is ~1.4 times as wide.
HALF_FOV = math.radians(27.5)
ASPECT = 1.3


def view_angles(eye: np.ndarray, target: np.ndarray, points: np.ndarray) -> np.ndarray:
    """``(N, 2)`` the angles [rad] of points off the line of sight, (vertical, horizontal
    scaled to the vertical field of view), for a z-up camera at ``eye`` looking at
    ``target``."""
    sight = (target - eye) / np.linalg.norm(target - eye)
    right = np.cross(sight, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, sight)
    to = points - eye
    depth = to @ sight
    assert np.all(depth > 0)  # everything in front of the eye
    vertical = np.arctan(np.abs(to @ up) / depth)
    horizontal = np.arctan(np.abs(to @ right) / depth / ASPECT)
    return np.stack([vertical, horizontal], axis=1)


@pytest.fixture(scope="module")
def run() -> RunData:
    return make_run(600, seed=3)


@pytest.fixture(scope="module")
def written(run: RunData, tmp_path_factory: pytest.TempPathFactory) -> Path:
    return write_recording(run, tmp_path_factory.mktemp("layout") / "synthetic.rrd")


def by_name(views: tuple[ViewSpec, ...]) -> dict[str, ViewSpec]:
    return {v.name: v for v in views}


def test_views_present_with_units_in_their_names(written: Path) -> None:
    views = by_name(read_layout(written))
    expected = {
        "robot": ("3D", "world"),
        "verdict": ("2D", "meta/verdict"),
        "why, and every figure": ("TextDocument", "meta/report"),
        CLEARANCE_TITLE: ("TimeSeries", "plots/clearance"),
        TORQUE_TITLE: ("TimeSeries", "plots/torque"),
        "scenario": ("TextDocument", "meta/scenario"),
        POSITION_TITLE: ("TimeSeries", "plots/position_error"),
        ROTATION_TITLE: ("TimeSeries", "plots/rotation_error"),
        CONSISTENCY_TITLE: ("TimeSeries", "plots/consistency"),
        "manipulability": ("TimeSeries", "singularity/manipulability"),
        "events": ("TextLog", "events"),
    }
    for name, (kind, origin) in expected.items():
        assert name in views, sorted(views)
        assert (views[name].kind, views[name].origin.lstrip("/")) == (kind, origin)
    joints = [v for v in views.values() if v.origin.lstrip("/") == "joints"]
    assert len(joints) == 1
    # Events are drawn on the error plots' time axes.
    for name in (POSITION_TITLE, ROTATION_TITLE):
        assert any("plots/events" in c for c in views[name].contents)
        assert any(PLOT_UNREACHABLE in c for c in views[name].contents)


def test_series_names_carry_units(written: Path, run: RunData) -> None:
    rec = read_recording(written)
    for entity, unit in (("joints/q_cmd", "["), ("joints/q_sim", "[")):
        names = rec.static[entity]["SeriesLines:names"][0]
        assert len(names) == len(run.joint_names)
        assert all(unit in str(n) for n in names)
    units = {"tracking": "[mm]", "task": "[mm]", "tracking_rot": "[deg]", "consistency": "[m]"}
    for name, unit in units.items():
        (label,) = rec.static[DISPLAY[name].entity]["SeriesLines:names"][0]
        assert unit in str(label), label


def test_branch_switches_are_points_on_the_time_axes(written: Path, run: RunData) -> None:
    rec = read_recording(written)
    switches = [e.time for e in run.events if e.kind == "branch_switch"]
    assert switches
    np.testing.assert_allclose(rec["plots/events/branch_switch"].time, switches, atol=1e-9)
    assert "SeriesPoints:markers" in rec.static["plots/events/branch_switch"] or (
        "SeriesPoints:names" in rec.static["plots/events/branch_switch"]
    )


def test_command_and_simulated_joints_share_colours_not_widths(written: Path) -> None:
    rec = read_recording(written)
    cmd, sim = rec.static["joints/q_cmd"], rec.static["joints/q_sim"]
    # Colours are 0xRRGGBBAA: the same RGB per joint, distinct between joints.
    rgb_cmd = [int(c) >> 8 for c in cmd["SeriesLines:colors"][0]]
    rgb_sim = [int(c) >> 8 for c in sim["SeriesLines:colors"][0]]
    assert rgb_cmd == rgb_sim
    assert len(set(rgb_cmd)) == len(rgb_cmd)
    assert float(cmd["SeriesLines:widths"][0][0]) < float(sim["SeriesLines:widths"][0][0])


def test_display_series_are_the_si_series_in_the_tables_units(written: Path) -> None:
    rec = read_recording(written)
    for name in ("tracking", "task"):
        si, shown = rec[error_entity(name)], rec[DISPLAY[name].entity]
        np.testing.assert_array_equal(shown.time, si.time)
        np.testing.assert_allclose(shown.values, si.values * 1e3, rtol=1e-15)
    rot = rec[DISPLAY["tracking_rot"].entity]
    np.testing.assert_allclose(rot.values, np.degrees(rec[error_entity("tracking_rot")].values))
    cons = rec[DISPLAY["consistency"].entity]
    expected = np.log10(np.maximum(rec[error_entity("consistency")].values, CONSISTENCY_FLOOR))
    np.testing.assert_allclose(cons.values, expected, rtol=1e-15)


def test_camera_frames_every_body_and_path(written: Path, run: RunData) -> None:
    (robot,) = [v for v in read_layout(written) if v.kind == "3D"]
    assert robot.eye is not None
    eye, target = np.array(robot.eye[0]), np.array(robot.eye[1])
    axis = (target - eye) / np.linalg.norm(target - eye)
    points = np.concatenate([run.body_poses[..., :3, 3].reshape(-1, 3), run.tool_sim, run.tool_cmd])
    to = points - eye
    angles = np.arccos(np.clip(to @ axis / np.linalg.norm(to, axis=1), -1, 1))
    assert angles.max() < HALF_FOV  # nothing cut off at the top or bottom
    # ... and the robot is not a speck: its extent spans a good part of the view.
    assert angles.max() > 0.3 * HALF_FOV


def test_frame_camera_fits_boxes_of_any_size() -> None:
    rng = np.random.default_rng(0)
    for _ in range(200):
        lo = rng.uniform(-2, 2, 3)
        hi = lo + rng.uniform(0.05, 3, 3)
        cam = frame_camera(lo, hi)
        eye, target = np.array(cam.position), np.array(cam.look_target)
        corners = np.array(
            [[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])]
        )
        angles = view_angles(eye, target, corners)
        assert angles.max() < HALF_FOV
        assert angles.max() > 0.8 * HALF_FOV  # as close as fits: the box fills the view
        assert cam.position[2] > cam.look_target[2]  # from above


def test_frames_are_labelled_and_longer_than_the_joint_geometry(
    written: Path, run: RunData
) -> None:
    rec = read_recording(written)
    largest = max(g.size[0] for g in run.geoms if g.body and g.kind in ("sphere", "capsule"))
    named: list[str] = []
    origins = np.asarray(run.body_poses)[:, :, :3, 3]
    for i, body in enumerate(run.body_names):
        length = float(rec.static[body_entity(body)]["TransformAxes3D:axis_length"][0][0])
        assert length > 1.5 * largest
        entity = f"{body_entity(body)}/label"
        if entity not in rec.static:
            continue
        (label,) = rec.static[entity]["Points3D:labels"][0]
        group = label.split(" · ")
        assert group[0] == body
        # At the frame's origin, and shared only by frames whose origins coincide.
        np.testing.assert_array_equal(rec.static[entity]["Points3D:positions"][0], [[0, 0, 0]])
        for other in group[1:]:
            j = run.body_names.index(other)
            np.testing.assert_allclose(origins[:, j], origins[:, i], atol=1e-9)
        named += group
        (rgba,) = rec.static[entity]["Points3D:colors"][0]
        assert contrast(rgba, (24, 24, 24)) >= 4.5
    assert sorted(named) == sorted(run.body_names)
    geoms = [e for e in rec.entities if "/geoms/" in e]
    assert geoms
    assert not any(k.endswith(":labels") for e in geoms for k in rec.static[e])


def contrast(rgba: object, background: tuple[int, int, int]) -> float:
    """WCAG 2 contrast ratio of a packed 0xRRGGBBAA colour (or an RGB triple) on a
    background."""
    if isinstance(rgba, int | np.integer):
        value = int(rgba)
        rgb = ((value >> 24) & 255, (value >> 16) & 255, (value >> 8) & 255)
    else:
        rgb = tuple(np.asarray(rgba).ravel()[:3])

    def luminance(c: tuple[int, ...]) -> float:
        ch = [x / 255.0 for x in c]
        lin = [x / 12.92 if x <= 0.03928 else ((x + 0.055) / 1.055) ** 2.4 for x in ch]
        return 0.2126 * lin[0] + 0.7152 * lin[1] + 0.0722 * lin[2]

    a, b = luminance(rgb), luminance(background)
    return (max(a, b) + 0.05) / (min(a, b) + 0.05)


def test_unreachable_stretches_run_from_start_to_end() -> None:
    ev = (
        Event(0.5, "unreachable", "no admissible IK solution"),
        Event(0.7, "branch_switch", "a -> b"),
        Event(0.9, "unreachable", "reachable again"),
        Event(1.5, "unreachable", "no admissible IK solution"),
    )
    assert unreachable_stretches(ev, 2.0) == [(0.5, 0.9), (1.5, 2.0)]
    assert unreachable_stretches((), 2.0) == []


def test_unreachable_stretch_is_plotted_whole(run: RunData, tmp_path: Path) -> None:
    t = run.time
    events = (
        Event(float(t[100]), "unreachable", "no admissible IK solution"),
        Event(float(t[250]), "unreachable", "reachable again"),
        Event(float(t[400]), "unreachable", "no admissible IK solution"),
    )
    path = write_recording(RunData(**{**run.__dict__, "events": events}), tmp_path / "u.rrd")
    rec = read_recording(path)
    first, second = rec[f"{PLOT_UNREACHABLE}/0"], rec[f"{PLOT_UNREACHABLE}/1"]
    np.testing.assert_allclose(first.time, [t[100], t[250]], atol=1e-9)
    np.testing.assert_allclose(second.time, [t[400], t[-1]], atol=1e-9)
    # In 3D, the target path of each stretch, from its start to its end.
    (strip,) = static_column(path, "world/unreachable/0", "LineStrips3D:strips")
    assert run.target_path is not None
    np.testing.assert_allclose(np.array(strip), run.target_path[100:251], atol=1e-6)


def static_column(path: Path, entity: str, column: str) -> list:
    """One static component of an entity, as Rerun stored it (nested lists)."""
    reader = RrdReader(path)
    for chunk in reader.stream():
        if chunk.entity_path.lstrip("/") == entity:
            batch = chunk.to_record_batch()
            if column in batch.schema.names:
                return list(batch.column(column).to_pylist()[-1])
    raise AssertionError(f"{entity} {column}: not in {path}")


def test_baseline_layout_names_its_units(run: RunData, tmp_path: Path) -> None:
    path = write_recording(run, tmp_path / "b.rrd", baseline=True)
    views = read_layout(path)
    assert {v.origin.lstrip("/") for v in views} >= {"joints", "errors", "events"}
    assert all(v.kind != "3D" for v in views)


def test_motion_kinds_named() -> None:
    assert MOTION_KINDS == ("speed", "acc", "jerk")


@pytest.mark.slow
@pytest.mark.parametrize(
    ("scenario", "robot"), [("stanford_joint_waypoints", "stanford"), ("ur5e_poses", "ur5e")]
)
def test_the_grid_lies_on_the_models_floor(scenario: str, robot: str, tmp_path: Path) -> None:
    """The 3D view's grid is the floor of the committed MuJoCo model (MuJoCo's own geom
    position): under the pedestal of an arm whose frame 0 is its shoulder, at z = 0 for
    an arm on its own base."""
    import mujoco

    from kinsim.cli import main

    root = Path(__file__).resolve().parents[2]
    assert main(["run", scenario, "--logs", str(tmp_path)]) == 0
    (view,) = [v for v in read_layout(tmp_path / f"{scenario}.rrd") if v.kind == "3D"]
    model = mujoco.MjModel.from_xml_path(str(root / "models" / robot / f"{robot}.xml"))
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    floor = data.geom_xpos[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "floor")]
    assert view.grid is not None
    assert view.grid[:3] == (0.0, 0.0, 1.0)
    assert view.grid[3] == pytest.approx(floor[2], abs=1e-6)
    # The Stanford arm stands on a pedestal (its floor below z = 0); the UR5e on its base.
    assert (floor[2] < -0.1) == (robot == "stanford")
