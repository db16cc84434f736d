"""Rerun recordings: written columnar and atomically, read back equal to what was written."""

from __future__ import annotations

import dataclasses
import subprocess
from pathlib import Path

import numpy as np
import pytest
import rerun as rr
from rerun.chunk import RrdReader

import kinsim
from kinsim import cli
from kinsim.errors import RecordingError, ShapeError
from kinsim.physics.engine import mujoco
from kinsim.physics.geoms import geoms_from_model
from kinsim.recording import write as record
from kinsim.recording.entities import (
    BASELINE_MAX_SAMPLES,
    ERROR_NAMES,
    MANIPULABILITY,
    MARKERS,
    META_RUN,
    META_SCENARIO,
    META_SUMMARY,
    PATH_NAMES,
    PATHS,
    Q_CMD,
    Q_SIM,
    TARGET,
    TOOL_CMD,
    TOOL_SIM,
    WORLD,
    baseline_indices,
    body_entity,
    error_entity,
    event_entity,
)
from kinsim.recording.read import read_recording
from kinsim.recording.write import write_recording
from kinsim.scenario.events import EVENT_KINDS, Event
from kinsim.scenario.result import RunData

XML = """
<mujoco model="three_link">
  <compiler angle="radian"/>
  <worldbody>
    <geom name="floor" type="plane" size="0 0 0.05" rgba="0.8 0.8 0.8 1"/>
    <body name="link1" pos="0 0 0.1">
      <joint name="j1" type="hinge" axis="0 0 1"/>
      <geom name="c1" type="capsule" size="0.04 0.15" pos="0 0 0.15" rgba="1 0 0 1"/>
      <body name="link2" pos="0 0 0.3" quat="0.7071067811865476 0.7071067811865476 0 0">
        <joint name="j2" type="hinge" axis="0 0 1"/>
        <geom name="b2" type="box" size="0.1 0.03 0.02" pos="0.1 0 0"
              quat="0.9238795325112867 0 0 0.3826834323650898"/>
        <geom name="s2" type="sphere" size="0.05" pos="0.2 0 0"/>
        <body name="link3" pos="0.2 0 0">
          <joint name="j3" type="slide" axis="1 0 0"/>
          <geom name="y3" type="cylinder" size="0.02 0.1" euler="0 1.5707963267948966 0"/>
          <site name="tool" pos="0.1 0 0"/>
        </body>
      </body>
    </body>
  </worldbody>
</mujoco>
"""


def synthetic_model() -> mujoco.MjModel:
    """A small compiled model with one geom of each primitive kind."""
    return mujoco.MjModel.from_xml_string(XML)


def make_run(n_samples: int = 500, seed: int = 0, scenario: str = "synthetic") -> RunData:
    """A RunData built from smooth random joint paths and MuJoCo's own kinematics."""
    rng = np.random.default_rng(seed)
    model = synthetic_model()
    data = mujoco.MjData(model)
    t = np.arange(n_samples) * 0.002
    freq = rng.uniform(0.5, 2.0, 3)
    q_cmd = 0.8 * np.sin(2 * np.pi * freq * t[:, None] + rng.uniform(0, 1, 3))
    q_sim = q_cmd + 1e-3 * rng.standard_normal(q_cmd.shape)
    body_names = tuple(model.body(b).name for b in range(1, model.nbody))
    poses = np.tile(np.eye(4), (n_samples, len(body_names), 1, 1))
    tool_sim = np.empty((n_samples, 3))
    for k in range(n_samples):  # test data only: MuJoCo is the independent source of poses
        data.qpos[:] = q_sim[k]
        mujoco.mj_kinematics(model, data)
        poses[k, :, :3, :3] = data.xmat[1:].reshape(-1, 3, 3)
        poses[k, :, :3, 3] = data.xpos[1:]
        tool_sim[k] = data.site_xpos[0]
    tool_cmd = tool_sim + 1e-4 * rng.standard_normal(tool_sim.shape)
    errors = {
        "consistency": np.abs(1e-15 * rng.standard_normal(n_samples)),
        "tracking": np.linalg.norm(tool_cmd - tool_sim, axis=1),
        "tracking_rot": np.abs(1e-3 * rng.standard_normal(n_samples)),
        "task": np.abs(1e-5 * rng.standard_normal(n_samples)),
        "task_rot": np.abs(1e-3 * rng.standard_normal(n_samples)),
    }
    summary: dict[str, float | int | str] = {
        f"max_{k}": float(np.max(v)) for k, v in errors.items()
    }
    summary["verdict"] = "pass"
    summary["samples"] = n_samples
    return RunData(
        scenario=scenario,
        robot="three_link",
        scenario_source='name = "synthetic"\nrobot = "three_link"\n',
        time=t,
        joint_names=("j1", "j2", "j3"),
        q_cmd=q_cmd,
        q_sim=q_sim,
        body_names=body_names,
        body_poses=poses,
        geoms=geoms_from_model(model),
        target_path=tool_cmd + 1e-5,
        tool_cmd=tool_cmd,
        tool_sim=tool_sim,
        errors=errors,
        manipulability=np.abs(np.sin(t)) + 0.1,
        events=(
            Event(float(t[n_samples // 3]), "branch_switch", "branch 0 -> 1"),
            Event(float(t[n_samples // 2]), "unreachable", "target outside the workspace"),
            Event(float(t[n_samples // 2 + 1]), "unreachable", "target outside the workspace"),
        ),
        summary=summary,
    )


def assert_same_events(got: tuple[Event, ...], expected: tuple[Event, ...]) -> None:
    """Events equal up to the recording's nanosecond time stamps."""
    assert [(e.kind, e.text) for e in got] == [(e.kind, e.text) for e in expected]
    np.testing.assert_allclose([e.time for e in got], [e.time for e in expected], atol=1e-9)


@pytest.fixture(scope="module")
def run() -> RunData:
    return make_run(600, seed=1)


@pytest.fixture(scope="module")
def written(run: RunData, tmp_path_factory: pytest.TempPathFactory) -> Path:
    return write_recording(run, tmp_path_factory.mktemp("logs") / "synthetic.rrd")


def test_every_documented_entity_is_recorded(written: Path, run: RunData) -> None:
    rec = read_recording(written)
    temporal = {
        Q_CMD,
        Q_SIM,
        MANIPULABILITY,
        TARGET,
        TOOL_CMD,
        TOOL_SIM,
        *(error_entity(k) for k in ERROR_NAMES),
        *(event_entity(k) for k in EVENT_KINDS),
        *(body_entity(b) for b in run.body_names),
    }
    assert temporal <= set(rec.series)
    static = {WORLD, META_RUN, META_SCENARIO, META_SUMMARY, *(f"{PATHS}/{p}" for p in PATH_NAMES)}
    assert static <= rec.entities
    assert {e for e in rec.entities if "/geoms/" in e} == {
        "world/geoms/0",
        "world/bodies/link1/geoms/1",
        "world/bodies/link2/geoms/2",
        "world/bodies/link2/geoms/3",
        "world/bodies/link3/geoms/4",
    }
    # The layout (tests/recording/test_layout.py): every view shows a recorded entity.
    for kind, origin in views_in_blueprint(written):
        assert origin in rec.entities or any(e.startswith(origin + "/") for e in rec.entities), (
            kind,
            origin,
        )


def views_in_blueprint(path: Path) -> set[tuple[str, str]]:
    """(view class, origin) of every view in the recording's default blueprint."""
    reader = RrdReader(path)
    (store,) = reader.blueprints()
    views = set()
    for chunk in reader.stream(store=store):
        batch = chunk.to_record_batch()
        if "ViewBlueprint:class_identifier" in batch.schema.names:
            kind = batch.column("ViewBlueprint:class_identifier").to_pylist()[0][0]
            origin = batch.column("ViewBlueprint:space_origin").to_pylist()[0][0]
            views.add((kind, origin.lstrip("/")))
    return views


def test_series_read_back_equal_what_was_written(written: Path, run: RunData) -> None:
    rec = read_recording(written)
    for entity, expected in ((Q_CMD, run.q_cmd), (Q_SIM, run.q_sim)):
        assert rec[entity].values.shape == expected.shape
        np.testing.assert_array_equal(rec[entity].values, expected)  # Scalars stay float64
        np.testing.assert_allclose(rec[entity].time, run.time, rtol=0, atol=1e-9)  # ns stamps
    for name, series in run.errors.items():
        np.testing.assert_array_equal(rec[error_entity(name)].values, series)
        # The reported maxima are the maxima of the recorded series, exactly.
        assert rec.summary[f"max_{name}"] == np.max(rec[error_entity(name)].values)
    np.testing.assert_array_equal(rec[MANIPULABILITY].values, run.manipulability)
    # Points and transforms are stored as float32 by Rerun.
    assert run.target_path is not None
    for entity, xyz in (
        (TARGET, run.target_path),
        (TOOL_CMD, run.tool_cmd),
        (TOOL_SIM, run.tool_sim),
    ):
        np.testing.assert_allclose(rec[entity].values, xyz, rtol=0, atol=1e-6)


def test_metadata_and_summary(written: Path, run: RunData) -> None:
    rec = read_recording(written)
    assert (rec.scenario, rec.robot, rec.baseline) == ("synthetic", "three_link", False)
    assert rec.kinsim_version == kinsim.__version__
    assert rec.scenario_source == run.scenario_source
    assert rec.joint_names == run.joint_names
    assert rec.body_names == run.body_names
    assert rec.summary == run.summary
    assert_same_events(rec.events, run.events)


@pytest.mark.slow
def test_body_poses_match_mujoco_and_quaternions_are_xyzw(written: Path, run: RunData) -> None:
    model = synthetic_model()
    data = mujoco.MjData(model)
    rec = read_recording(written)
    raw = {
        c.entity_path.lstrip("/"): c.to_record_batch()
        for c in RrdReader(written).stream()
        if not c.is_static
    }
    rng = np.random.default_rng(7)
    for k in rng.choice(len(run.time), size=40, replace=False):
        data.qpos[:] = run.q_sim[k]
        mujoco.mj_kinematics(model, data)
        for b, body in enumerate(run.body_names):
            pose = rec[body_entity(body)].values[k]
            np.testing.assert_allclose(pose[:3, 3], data.xpos[b + 1], atol=1e-6)
            np.testing.assert_allclose(pose[:3, :3], data.xmat[b + 1].reshape(3, 3), atol=1e-6)
            # Independent of kinsim's own reader: the stored quaternion is MuJoCo's, reordered.
            stored = raw[body_entity(body)].column("Transform3D:quaternion").to_pylist()[k][0]
            w, x, y, z = data.xquat[b + 1]
            expected = np.array([x, y, z, w]) * np.sign(w if abs(w) > 1e-9 else 1.0)
            assert np.allclose(stored, expected, atol=1e-6) or np.allclose(
                stored, -expected, atol=1e-6
            )


def test_geoms_from_model_reads_the_compiled_geoms() -> None:
    geoms = geoms_from_model(synthetic_model())
    by_name = {g.name: g for g in geoms}
    assert [g.name for g in geoms] == ["floor", "c1", "b2", "s2", "y3"]
    assert [g.kind for g in geoms] == ["plane", "capsule", "box", "sphere", "cylinder"]
    assert [g.body for g in geoms] == ["", "link1", "link2", "link2", "link3"]
    np.testing.assert_allclose(by_name["c1"].size[:2], (0.04, 0.15))
    np.testing.assert_allclose(by_name["c1"].pos, (0, 0, 0.15))
    np.testing.assert_allclose(by_name["b2"].size, (0.1, 0.03, 0.02))
    np.testing.assert_allclose(by_name["b2"].quat, (0.9238795325112867, 0, 0, 0.3826834323650898))
    np.testing.assert_allclose(by_name["s2"].size[0], 0.05)
    # euler (0, pi/2, 0) about y: quaternion (cos pi/4, 0, sin pi/4, 0).
    np.testing.assert_allclose(by_name["y3"].quat, (np.sqrt(0.5), 0, np.sqrt(0.5), 0), atol=1e-12)
    np.testing.assert_allclose(by_name["floor"].rgba, (0.8, 0.8, 0.8, 1))


def test_static_geometry_follows_mujoco_semantics(written: Path) -> None:
    static = read_recording(written).static
    capsule = static["world/bodies/link1/geoms/1"]
    np.testing.assert_allclose(capsule["Capsules3D:lengths"][0], [0.30], rtol=1e-6)
    np.testing.assert_allclose(capsule["Capsules3D:radii"][0], [0.04], rtol=1e-6)
    # Rerun's capsule starts at z = 0; MuJoCo's is centred: shifted by minus the half-length.
    np.testing.assert_allclose(capsule["Capsules3D:translations"][0], [[0, 0, -0.15]], atol=1e-7)
    np.testing.assert_allclose(capsule["Transform3D:translation"][0], [[0, 0, 0.15]], atol=1e-7)
    box = static["world/bodies/link2/geoms/2"]
    np.testing.assert_allclose(box["Boxes3D:half_sizes"][0], [[0.1, 0.03, 0.02]], rtol=1e-6)
    np.testing.assert_allclose(
        box["Transform3D:quaternion"][0],
        [[0, 0, 0.3826834323650898, 0.9238795325112867]],
        atol=1e-7,
    )
    sphere = static["world/bodies/link2/geoms/3"]
    np.testing.assert_allclose(sphere["Ellipsoids3D:half_sizes"][0], [[0.05] * 3], rtol=1e-6)
    cylinder = static["world/bodies/link3/geoms/4"]
    np.testing.assert_allclose(cylinder["Cylinders3D:lengths"][0], [0.2], rtol=1e-6)
    np.testing.assert_allclose(cylinder["Cylinders3D:radii"][0], [0.02], rtol=1e-6)
    floor = static["world/geoms/0"]
    assert floor["Boxes3D:half_sizes"][0, 0, 2] == 0.0


def test_series_are_sent_as_columns_not_per_step(written: Path, run: RunData) -> None:
    chunks: dict[str, list[int]] = {}
    for chunk in RrdReader(written).stream():
        if not chunk.is_static:
            chunks.setdefault(chunk.entity_path.lstrip("/"), []).append(chunk.num_rows)
    for entity in (Q_CMD, Q_SIM, error_entity("tracking"), body_entity("link2"), TOOL_SIM):
        assert chunks[entity] == [len(run.time)], entity


def test_baseline_mode_is_compact_and_decimated(run: RunData, tmp_path: Path) -> None:
    long_run = make_run(3000, seed=2)
    path = write_recording(long_run, tmp_path / "b.rrd", baseline=True)
    rec = read_recording(path)
    assert rec.baseline
    assert not any(e.startswith(WORLD) for e in rec.entities)
    assert ("3D", "world") not in views_in_blueprint(path)
    keep = baseline_indices(3000)
    assert len(keep) <= BASELINE_MAX_SAMPLES + 1
    assert keep[0] == 0
    assert keep[-1] == 2999
    np.testing.assert_allclose(rec[Q_SIM].time, long_run.time[keep], atol=1e-9)
    np.testing.assert_array_equal(rec[Q_SIM].values, long_run.q_sim[keep])
    np.testing.assert_array_equal(rec[error_entity("task")].values, long_run.errors["task"][keep])
    assert rec.summary == long_run.summary
    assert_same_events(rec.events, long_run.events)
    assert path.stat().st_size < 200_000


@pytest.mark.parametrize("when", ["_log_world", "_log_run"])
@pytest.mark.parametrize(
    ("exc", "raised"),
    [(KeyboardInterrupt, KeyboardInterrupt), (RuntimeError, RecordingError)],
)
def test_interrupted_write_leaves_the_old_file_and_no_temp(
    run: RunData,
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
    when: str,
    exc: type[BaseException],
    raised: type[BaseException],
) -> None:
    # Ctrl-C propagates; a writer failure (Rerun raises RuntimeError on a full disk) is
    # one RecordingError line. Either way the old recording stays and no temp is left.
    path = write_recording(run, tmp_path / "logs" / "synthetic.rrd")
    before = path.read_bytes()

    def boom(*args: object) -> None:
        raise exc("interrupted")

    monkeypatch.setattr(record, when, boom)
    with pytest.raises(raised) as info:
        write_recording(run, path)
    assert "\n" not in str(info.value)
    assert path.read_bytes() == before
    assert [p.name for p in path.parent.iterdir()] == ["synthetic.rrd"]


def test_unwritable_destination_is_one_line(run: RunData, tmp_path: Path) -> None:
    blocker = tmp_path / "file"
    blocker.write_text("")
    with pytest.raises(RecordingError, match=r"file/x\.rrd: cannot write the recording"):
        write_recording(run, blocker / "x.rrd")


def test_spawn_streams_the_same_recording_to_a_viewer(
    run: RunData, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    live = tmp_path / "live.rrd"
    spawned: list[object] = []

    def fake_spawn(*, recording: rr.RecordingStream, **kwargs: object) -> None:
        # Stand-in for the viewer (none on a headless machine): what it would receive.
        assert Path(str(kwargs["executable_path"])).name == "rerun"
        spawned.append(kwargs.get("default_blueprint"))
        recording.save(live)

    monkeypatch.setattr(rr, "spawn", fake_spawn)
    path = write_recording(run, tmp_path / "s.rrd", spawn=True)
    assert read_recording(path).scenario == "synthetic"
    assert len(spawned) == 1
    assert spawned[0] is not None, "the viewer gets the default blueprint"
    np.testing.assert_array_equal(read_recording(live)[Q_SIM].values, run.q_sim)


def test_viewer_failure_keeps_the_file(
    run: RunData, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    def no_viewer(**kwargs: object) -> None:
        raise RuntimeError("no display")

    monkeypatch.setattr(rr, "spawn", no_viewer)
    with pytest.raises(RecordingError, match="cannot stream to the Rerun viewer: no display"):
        write_recording(run, tmp_path / "s.rrd", spawn=True)
    assert read_recording(tmp_path / "s.rrd").scenario == "synthetic"


def test_reading_a_missing_or_foreign_file_names_it(tmp_path: Path) -> None:
    with pytest.raises(RecordingError, match=r"nope\.rrd: no such recording file"):
        read_recording(tmp_path / "nope.rrd")
    junk = tmp_path / "junk.rrd"
    junk.write_bytes(b"not a recording")
    with pytest.raises(RecordingError, match=r"junk\.rrd: not a readable Rerun recording"):
        read_recording(junk)


def test_a_foreign_rerun_recording_is_not_a_kinsim_recording(tmp_path: Path) -> None:
    rec = rr.RecordingStream("other")
    rec.save(tmp_path / "other.rrd")
    rec.log("points", rr.Points3D([[0, 0, 0]]))
    rec.disconnect()
    with pytest.raises(RecordingError, match="meta/run: missing; not a kinsim recording"):
        read_recording(tmp_path / "other.rrd")


@pytest.mark.parametrize(
    ("field", "value", "message"),
    [
        ("q_sim", np.zeros((5, 3)), r"RunData\.q_sim: expected shape \(600, 3\)"),
        ("body_poses", np.zeros((600, 3, 3, 3)), r"RunData\.body_poses: expected shape"),
        ("target_path", np.zeros((600, 2)), r"RunData\.target_path: expected shape"),
        ("errors", {"tracking": np.zeros(3)}, r"RunData\.errors\['tracking'\]: expected shape"),
    ],
)
def test_run_data_checks_shapes(run: RunData, field: str, value: object, message: str) -> None:
    with pytest.raises(ShapeError, match=message):
        dataclasses.replace(run, **{field: value})


def test_run_data_arrays_are_read_only(run: RunData) -> None:
    with pytest.raises(ValueError, match="read-only"):
        run.q_cmd[0, 0] = 1.0


def test_view_missing_file_is_one_line_and_exit_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert cli.main(["view", str(tmp_path / "missing.rrd")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1
    assert "missing.rrd: no such recording file" in err


def test_view_launches_rerun_on_the_file(
    written: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    calls: list[list[str]] = []
    monkeypatch.setattr(subprocess, "call", lambda argv: calls.append(argv) or 0)
    monkeypatch.setenv("DISPLAY", ":0")  # a display, so the native viewer is started
    assert cli.main(["view", str(written)]) == 0
    assert len(calls) == 1
    assert Path(calls[0][0]).name == "rerun"
    assert calls[0][1] == str(written)
    assert cli.main(["view", str(written), "--summary"]) == 0
    out = capsys.readouterr().out
    assert "synthetic (three_link" in out
    assert "max_tracking" in out
    assert "unreachable" in out


def test_an_empty_run_round_trips(run: RunData, tmp_path: Path) -> None:
    empty = dataclasses.replace(
        run,
        time=run.time[:0],
        q_cmd=run.q_cmd[:0],
        q_sim=run.q_sim[:0],
        body_poses=run.body_poses[:0],
        target_path=None,
        tool_cmd=run.tool_cmd[:0],
        tool_sim=run.tool_sim[:0],
        errors={k: v[:0] for k, v in run.errors.items()},
        manipulability=run.manipulability[:0],
        events=(),
    )
    rec = read_recording(write_recording(empty, tmp_path / "empty.rrd"))
    assert rec.summary == run.summary
    assert TARGET not in rec.entities
    for entity in (Q_CMD, Q_SIM):
        if entity in rec:
            assert rec[entity].values.shape == (0, 3)


def test_recordings_get_ordinary_file_permissions(run: RunData, tmp_path: Path) -> None:
    import os

    umask = os.umask(0o022)
    os.umask(umask)
    path = write_recording(run, tmp_path / "perm.rrd", baseline=True)
    assert path.stat().st_mode & 0o777 == 0o666 & ~umask


def test_events_are_marked_in_3d_where_they_happened(written: Path, run: RunData) -> None:
    static = read_recording(written).static
    assert run.target_path is not None
    k_switch = len(run.time) // 3
    k_unreach = [len(run.time) // 2, len(run.time) // 2 + 1]
    switch = static[f"{MARKERS}/branch_switch"]
    np.testing.assert_allclose(switch["Points3D:positions"][0], run.tool_cmd[[k_switch]], atol=1e-6)
    assert list(switch["Points3D:labels"][0]) == ["branch 0 -> 1"]
    unreachable = static[f"{MARKERS}/unreachable"]
    np.testing.assert_allclose(
        unreachable["Points3D:positions"][0], run.target_path[k_unreach], atol=1e-6
    )
    for body in run.body_names:
        assert "TransformAxes3D:axis_length" in static[body_entity(body)]


@pytest.mark.parametrize("keep", [0.3, 0.9, 0.99999])
def test_a_truncated_recording_is_refused(written: Path, tmp_path: Path, keep: float) -> None:
    data = written.read_bytes()
    cut = tmp_path / "cut.rrd"
    cut.write_bytes(data[: int(keep * len(data))])
    with pytest.raises(RecordingError, match=r"cut\.rrd: (not a readable|incomplete) "):
        read_recording(cut)
