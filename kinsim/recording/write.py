"""Rerun recordings of a run, written columnar and atomically (read back: :mod:`.read`).

This module holds no kinematics: it receives the finished arrays of a run
(:class:`~kinsim.scenario.result.RunData`) and writes them, one ``send_columns`` call per
entity, to ``logs/<scenario>.rrd``; the layout is :mod:`kinsim.recording.entities`. The
one conversion it does is representational: rotation matrices to quaternions, in Rerun's
order. A baseline recording (``baseline=True``) keeps only ``joints/*``, ``errors/*``,
``singularity/*``, ``events/*`` and ``meta/*``, decimated to at most
:data:`~kinsim.recording.entities.BASELINE_MAX_SAMPLES` samples (the last sample always
kept); scalars stay float64.
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path
from typing import Any

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from kinsim.errors import RecordingError
from kinsim.model.transforms import FloatArray, matrix_to_quat
from kinsim.physics.geoms import Geom
from kinsim.recording.entities import (
    APP_ID,
    BODY_AXIS_LENGTH,
    ERRORS,
    EVENTS,
    MANIPULABILITY,
    MARKERS,
    META_RUN,
    META_SCENARIO,
    META_SUMMARY,
    PATHS,
    Q_CMD,
    Q_SIM,
    TIMELINE,
    WORLD,
    WORLD_GEOMS,
    baseline_indices,
    body_entity,
    error_entity,
    event_entity,
    to_rerun_quat,
)
from kinsim.recording.files import RecordingFile
from kinsim.recording.workspace import log_overlay
from kinsim.scenario.events import EVENT_KINDS, Event
from kinsim.scenario.result import RunData
from kinsim.version import __version__
from kinsim.workspace.view import WorkspaceView

_PLANE_HALF_EXTENT = 2.0  # [m] drawn size of an infinite MuJoCo plane (size 0)


def default_blueprint(baseline: bool = False) -> Any:
    """The default Rerun layout: 3D view beside joints, errors, singularity and events."""
    plots = rrb.Vertical(
        rrb.TimeSeriesView(origin="joints", name="joints"),
        rrb.TimeSeriesView(origin=ERRORS, name="errors"),
        rrb.TimeSeriesView(origin="singularity", name="manipulability"),
        rrb.TextLogView(origin=EVENTS, name="events"),
    )
    if baseline:
        return rrb.Blueprint(plots, collapse_panels=True)
    return rrb.Blueprint(
        rrb.Horizontal(rrb.Spatial3DView(origin=WORLD, name="robot"), plots, column_shares=[3, 2]),
        collapse_panels=True,
    )


def write_recording(
    data: RunData,
    path: str | Path,
    *,
    spawn: bool = False,
    baseline: bool = False,
    overlay: WorkspaceView | None = None,
) -> Path:
    """Write ``data`` to a Rerun ``.rrd`` file atomically (temp file + ``os.replace``).

    Args:
        data: The finished arrays of one run.
        path: Destination, e.g. ``logs/<scenario>.rrd``; its folder is created.
        spawn: Also stream the recording to a newly spawned Rerun viewer.
        baseline: Write a compact baseline (joints, errors, events, metadata; decimated).
        overlay: A workspace cross-section to show with the run
            (``world/workspace/section``; not in a baseline).

    Returns:
        The path written.

    Raises:
        RecordingError: The file cannot be written, or the viewer cannot be started.
    """
    path = Path(path)
    blueprint = default_blueprint(baseline)
    out = RecordingFile(path, blueprint)

    def log(rec: Any) -> None:
        _log_run(rec, data, baseline)
        if overlay is not None and not baseline:
            log_overlay(rec, overlay)

    out.run(log)
    if spawn:
        _stream_to_viewer(data, baseline, out.recording_id, blueprint)
    return path


def viewer_executable() -> str:
    """Path of the ``rerun`` viewer shipped with rerun-sdk (found even outside an active venv).

    Raises:
        RecordingError: No Rerun viewer is installed.
    """
    try:
        # The viewer binary ships in rerun-sdk's `rerun_cli` package; it may be absent.
        import rerun_cli  # type: ignore[import-untyped]

        bundled = Path(rerun_cli.__file__).parent / "rerun"
        if bundled.is_file():
            return str(bundled)
    except ImportError:
        pass
    found = shutil.which("rerun")
    if found is None:
        raise RecordingError("the Rerun viewer (`rerun`, from rerun-sdk) is not installed")
    return found


def _stream_to_viewer(data: RunData, baseline: bool, recording_id: str, blueprint: Any) -> None:
    """Send the same recording to a freshly spawned viewer (after the file is safe)."""
    live = rr.RecordingStream(APP_ID, recording_id=recording_id)
    try:
        rr.spawn(
            executable_path=viewer_executable(),
            default_blueprint=blueprint,
            recording=live,
        )
        _log_run(live, data, baseline)
        live.flush(timeout_sec=10.0)
    except (RuntimeError, OSError) as exc:
        raise RecordingError(f"cannot stream to the Rerun viewer: {exc}") from None
    finally:
        live.disconnect()


_COLORS = {"target": (230, 60, 60), "tool_cmd": (60, 120, 230), "tool_sim": (60, 190, 90)}
_MARKER_COLORS = {"branch_switch": (255, 165, 0), "unreachable": (220, 20, 60)}


def log_header(
    rec: Any,
    data: RunData,
    *,
    baseline: bool,
    samples: int,
    paths: tuple[str, ...] = (),
) -> None:
    """What a recording states once, before its series: metadata, names, geometry, styles.

    ``data`` gives the names, the geometry and the source (its arrays are not logged
    here); ``samples`` is the number of samples of the run; ``paths`` the points that
    will be logged (``target``, ``tool_cmd``, ``tool_sim``).
    """
    meta = {
        "scenario": data.scenario,
        "robot": data.robot,
        "kinsim_version": __version__,
        "joint_names": list(data.joint_names),
        "body_names": list(data.body_names),
        "baseline": baseline,
        "samples": samples,
    }
    rec.send_recording_name(data.scenario)
    rec.send_property(
        "kinsim",
        rr.AnyValues(
            scenario=data.scenario,
            robot=data.robot,
            kinsim_version=meta["kinsim_version"],
            mode="baseline" if baseline else "full",
        ),
    )
    rec.log(META_RUN, rr.TextDocument(json.dumps(meta), media_type="text/plain"), static=True)
    rec.log(
        META_SCENARIO, rr.TextDocument(data.scenario_source, media_type="text/plain"), static=True
    )
    for entity in (Q_CMD, Q_SIM):
        label = entity.rsplit("/", 1)[1]
        rec.log(
            entity, rr.SeriesLines(names=[f"{label} {j}" for j in data.joint_names]), static=True
        )
    if baseline:
        return
    rec.log(WORLD, rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
    for body in data.body_names:
        rec.log(body_entity(body), rr.TransformAxes3D(BODY_AXIS_LENGTH), static=True)
    for i, g in enumerate(data.geoms):
        parent = body_entity(g.body) + "/geoms" if g.body else WORLD_GEOMS
        entity = f"{parent}/{i}"
        quat = rr.Quaternion(xyzw=to_rerun_quat(np.array(g.quat)))
        rec.log(entity, rr.Transform3D(translation=g.pos, quaternion=quat), static=True)
        rec.log(entity, _shape(g), static=True)
    for name in paths:
        rec.log(
            f"{WORLD}/{name}",
            rr.Points3D.from_fields(colors=[_COLORS[name]], radii=[0.01]),
            static=True,
        )


def log_samples(
    rec: Any,
    time: FloatArray,
    q_cmd: FloatArray | None = None,
    q_sim: FloatArray | None = None,
    manipulability: FloatArray | None = None,
    body_names: tuple[str, ...] = (),
    body_poses: FloatArray | None = None,
    points: dict[str, FloatArray] | None = None,
) -> None:
    """Series at the samples ``time`` ``(k,)``, as columns: joints ``(k, n)``,
    manipulability ``(k,)``, body poses ``(k, nb, 4, 4)`` and points ``(k, 3)`` by name
    (each only when given)."""
    if not len(time):
        return
    index = [rr.TimeColumn(TIMELINE, duration=time)]
    for entity, q in ((Q_CMD, q_cmd), (Q_SIM, q_sim)):
        if q is not None and q.shape[1]:
            rec.send_columns(entity, indexes=index, columns=rr.Scalars.columns(scalars=q))
    if manipulability is not None:
        rec.send_columns(
            MANIPULABILITY, indexes=index, columns=rr.Scalars.columns(scalars=manipulability)
        )
    if body_poses is not None:
        quats = to_rerun_quat(matrix_to_quat(body_poses[..., :3, :3]))
        for b, body in enumerate(body_names):
            rec.send_columns(
                body_entity(body),
                indexes=index,
                columns=rr.Transform3D.columns(
                    translation=np.ascontiguousarray(body_poses[:, b, :3, 3]),
                    quaternion=np.ascontiguousarray(quats[:, b]),
                ),
            )
    for name, xyz in (points or {}).items():
        rec.send_columns(
            f"{WORLD}/{name}", indexes=index, columns=rr.Points3D.columns(positions=xyz)
        )


def log_errors(rec: Any, name: str, time: FloatArray, values: FloatArray) -> None:
    """One error series (``errors/<name>``) at the samples ``time``."""
    if len(time):
        rec.send_columns(
            error_entity(name),
            indexes=[rr.TimeColumn(TIMELINE, duration=time)],
            columns=rr.Scalars.columns(scalars=values),
        )


def log_footer(rec: Any, summary: dict[str, Any], events: tuple[Event, ...]) -> None:
    """What a recording states once its run is over: the summary and the events."""
    rec.log(
        META_SUMMARY, rr.TextDocument(json.dumps(summary), media_type="text/plain"), static=True
    )
    for kind in EVENT_KINDS:
        of_kind = [e for e in events if e.kind == kind]
        if of_kind:
            rec.send_columns(
                event_entity(kind),
                indexes=[rr.TimeColumn(TIMELINE, duration=[e.time for e in of_kind])],
                columns=rr.TextLog.columns(
                    text=[e.text or kind for e in of_kind], level=["WARN"] * len(of_kind)
                ),
            )


def log_overview(
    rec: Any,
    events: tuple[Event, ...],
    markers: dict[str, FloatArray],
    paths: dict[str, FloatArray],
) -> None:
    """The 3D overview of a finished run: a marker ``(n, 3)`` for each event of a kind
    (in event order), and each whole path ``(k, 3)`` as one line strip."""
    for kind, where in markers.items():
        of_kind = [e for e in events if e.kind == kind]
        rec.log(
            f"{MARKERS}/{kind}",
            rr.Points3D(
                where,
                colors=[_MARKER_COLORS[kind]],
                radii=[0.015],
                labels=[e.text or kind for e in of_kind],
            ),
            static=True,
        )
    for name, xyz in paths.items():
        rec.log(f"{PATHS}/{name}", rr.LineStrips3D([xyz], colors=[_COLORS[name]]), static=True)


def point_paths(data: RunData) -> dict[str, FloatArray]:
    """The point series of ``data`` by name: target (if any), tool_cmd, tool_sim."""
    paths = {"target": data.target_path, "tool_cmd": data.tool_cmd, "tool_sim": data.tool_sim}
    return {k: v for k, v in paths.items() if v is not None}


def marker_index(time: FloatArray, events: tuple[Event, ...]) -> np.ndarray:
    """The sample at (or just after) each event time; no interpolation."""
    return np.clip(np.searchsorted(time, [e.time for e in events]), 0, max(len(time) - 1, 0))


def marker_source(kind: str, has_target: bool) -> str:
    """Where an event of ``kind`` is drawn: the target (unreachable), else the command."""
    return "target" if kind == "unreachable" and has_target else "tool_cmd"


def _log_run(rec: Any, data: RunData, baseline: bool) -> None:
    """Log every entity of ``data``: static parts once, series as columns."""
    full = data.samples is None
    keep = baseline_indices(len(data.time)) if baseline and full else slice(None)
    samples = len(data.time) if full else int(data.samples or 0)
    paths = () if baseline else tuple(point_paths(data))
    log_header(rec, data, baseline=baseline, samples=samples, paths=paths)
    time = data.time[keep]
    log_samples(rec, time, data.q_cmd[keep], data.q_sim[keep], data.manipulability[keep])
    for name, series in data.errors.items():
        log_errors(rec, name, time, series[keep])
    if not baseline:
        _log_world(rec, data)
    log_footer(rec, dict(data.summary), data.events)


def _log_world(rec: Any, data: RunData) -> None:
    """The 3D part: body poses over time, target and tool paths, event markers."""
    points = point_paths(data)
    log_samples(
        rec, data.time, body_names=data.body_names, body_poses=data.body_poses, points=points
    )
    markers = {}
    for kind in EVENT_KINDS:
        events = tuple(e for e in data.events if e.kind == kind)
        if events and len(data.time):
            source = points[marker_source(kind, data.target_path is not None)]
            markers[kind] = source[marker_index(data.time, events)]
    log_overview(rec, data.events, markers, points)


def _shape(g: Geom) -> Any:
    """The Rerun archetype drawing one geom in its own frame."""
    rgba = [round(255 * c) for c in g.rgba]
    style: dict[str, Any] = {"colors": [rgba], "fill_mode": "solid", "labels": [g.name or g.kind]}
    s = g.size
    if g.kind == "box":
        return rr.Boxes3D(half_sizes=[s], **style)
    if g.kind == "plane":
        hx = s[0] or _PLANE_HALF_EXTENT
        hy = s[1] or _PLANE_HALF_EXTENT
        return rr.Boxes3D(half_sizes=[(hx, hy, 0.0)], **style)
    if g.kind == "sphere":
        return rr.Ellipsoids3D(half_sizes=[(s[0], s[0], s[0])], **style)
    if g.kind == "ellipsoid":
        return rr.Ellipsoids3D(half_sizes=[s], **style)
    if g.kind == "cylinder":
        return rr.Cylinders3D(lengths=[2 * s[1]], radii=[s[0]], **style)
    # Rerun's capsule runs from z = 0 to z = length; MuJoCo's is centred on the frame.
    return rr.Capsules3D(
        lengths=[2 * s[1]], radii=[s[0]], translations=[(0.0, 0.0, -s[1])], **style
    )
