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
import math
import os
import shutil
from pathlib import Path
from typing import Any

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from kinsim.errors import RecordingError
from kinsim.model.transforms import matrix_to_quat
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
    TEMP_SUFFIX,
    TIMELINE,
    WORLD,
    WORLD_GEOMS,
    baseline_indices,
    body_entity,
    error_entity,
    event_entity,
    temp_path,
    to_rerun_quat,
)
from kinsim.recording.workspace import log_overlay
from kinsim.scenario.events import EVENT_KINDS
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
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        # Same folder, so os.replace is atomic; mode 0o666 lets the umask decide, like open().
        # The process id in the name lets a later run sweep what a killed one left.
        tmp = temp_path(path)
        os.close(os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666))
    except OSError as exc:
        raise RecordingError(f"{path}: cannot write the recording: {_reason(exc)}") from None
    blueprint = default_blueprint(baseline)
    rec = rr.RecordingStream(APP_ID)
    try:
        rec.save(tmp, default_blueprint=blueprint)
        _log_run(rec, data, baseline)
        if overlay is not None and not baseline:
            log_overlay(rec, overlay)
        rec.flush()
        rec.disconnect()
        os.replace(tmp, path)
    except (RuntimeError, OSError) as exc:
        # Rerun's file writer stops on a full disk or a file-size limit and says so here.
        rec.disconnect()
        tmp.unlink(missing_ok=True)
        free = _free_bytes(path.parent)
        raise RecordingError(
            f"{path}: cannot write the recording ({_reason(exc)}; {free / 1e6:.1f} MB free "
            "there); the previous recording, if any, is unchanged"
        ) from None
    except BaseException:
        # Ctrl-C, SIGTERM or any failure: leave no half-written file, keep the old one.
        rec.disconnect()
        tmp.unlink(missing_ok=True)
        raise
    if spawn:
        _stream_to_viewer(data, baseline, rec.get_recording_id(), blueprint)
    return path


def _reason(exc: BaseException) -> str:
    return getattr(exc, "strerror", None) or str(exc) or type(exc).__name__


def _free_bytes(folder: Path) -> float:
    try:
        return float(shutil.disk_usage(folder).free)
    except OSError:
        return math.nan


def sweep_stale(folder: Path) -> list[Path]:
    """Remove temporary recordings that killed kinsim processes left in ``folder``.

    Only kinsim's own temporary files (``.<name>.rrd.<pid>.<hex>.kinsim-tmp``) whose
    process no longer runs are removed; a running process's file is left alone.
    """
    removed: list[Path] = []
    try:
        candidates = list(folder.glob(f".*.rrd.*{TEMP_SUFFIX}"))
    except OSError:
        return removed
    for tmp in candidates:
        parts = tmp.name[: -len(TEMP_SUFFIX)].split(".")
        pid = int(parts[-2]) if len(parts) >= 3 and parts[-2].isdigit() else -1
        if pid > 0 and _alive(pid):
            continue
        try:
            tmp.unlink()
            removed.append(tmp)
        except OSError:
            pass
    return removed


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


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


def _log_run(rec: Any, data: RunData, baseline: bool) -> None:
    """Log every entity of ``data``: static parts once, series as columns."""
    keep = baseline_indices(len(data.time)) if baseline else slice(None)
    time = data.time[keep]
    index = [rr.TimeColumn(TIMELINE, duration=time)]

    meta = {
        "scenario": data.scenario,
        "robot": data.robot,
        "kinsim_version": __version__,
        "joint_names": list(data.joint_names),
        "body_names": list(data.body_names),
        "baseline": baseline,
        "samples": len(data.time),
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
    rec.log(
        META_SUMMARY,
        rr.TextDocument(json.dumps(dict(data.summary)), media_type="text/plain"),
        static=True,
    )

    for entity, q in ((Q_CMD, data.q_cmd), (Q_SIM, data.q_sim)):
        label = entity.rsplit("/", 1)[1]
        rec.log(
            entity, rr.SeriesLines(names=[f"{label} {j}" for j in data.joint_names]), static=True
        )
        if q.shape[1]:
            rec.send_columns(entity, indexes=index, columns=rr.Scalars.columns(scalars=q[keep]))
    for name, series in data.errors.items():
        rec.send_columns(
            error_entity(name), indexes=index, columns=rr.Scalars.columns(scalars=series[keep])
        )
    rec.send_columns(
        MANIPULABILITY, indexes=index, columns=rr.Scalars.columns(scalars=data.manipulability[keep])
    )
    for kind in EVENT_KINDS:
        events = [e for e in data.events if e.kind == kind]
        if events:
            rec.send_columns(
                event_entity(kind),
                indexes=[rr.TimeColumn(TIMELINE, duration=[e.time for e in events])],
                columns=rr.TextLog.columns(
                    text=[e.text or kind for e in events], level=["WARN"] * len(events)
                ),
            )
    if not baseline:
        _log_world(rec, data, index)


def _log_world(rec: Any, data: RunData, index: list[Any]) -> None:
    """The 3D part: geometry, body poses over time, target and tool paths."""
    rec.log(WORLD, rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
    quats = to_rerun_quat(matrix_to_quat(data.body_poses[..., :3, :3]))
    for b, body in enumerate(data.body_names):
        rec.send_columns(
            body_entity(body),
            indexes=index,
            columns=rr.Transform3D.columns(
                translation=np.ascontiguousarray(data.body_poses[:, b, :3, 3]),
                quaternion=np.ascontiguousarray(quats[:, b]),
            ),
        )
        rec.log(body_entity(body), rr.TransformAxes3D(BODY_AXIS_LENGTH), static=True)
    for i, g in enumerate(data.geoms):
        parent = body_entity(g.body) + "/geoms" if g.body else WORLD_GEOMS
        entity = f"{parent}/{i}"
        quat = rr.Quaternion(xyzw=to_rerun_quat(np.array(g.quat)))
        rec.log(entity, rr.Transform3D(translation=g.pos, quaternion=quat), static=True)
        rec.log(entity, _shape(g), static=True)
    _log_markers(rec, data)
    paths = {"target": data.target_path, "tool_cmd": data.tool_cmd, "tool_sim": data.tool_sim}
    colors = {"target": (230, 60, 60), "tool_cmd": (60, 120, 230), "tool_sim": (60, 190, 90)}
    for name, xyz in paths.items():
        if xyz is None:
            continue
        rec.log(f"{PATHS}/{name}", rr.LineStrips3D([xyz], colors=[colors[name]]), static=True)
        rec.log(
            f"{WORLD}/{name}",
            rr.Points3D.from_fields(colors=[colors[name]], radii=[0.01]),
            static=True,
        )
        rec.send_columns(
            f"{WORLD}/{name}", indexes=index, columns=rr.Points3D.columns(positions=xyz)
        )


def _log_markers(rec: Any, data: RunData) -> None:
    """Static 3D markers where events happened: the target (unreachable) or the command."""
    colors = {"branch_switch": (255, 165, 0), "unreachable": (220, 20, 60)}
    for kind in EVENT_KINDS:
        events = [e for e in data.events if e.kind == kind]
        if not events or not len(data.time):
            continue
        # The sample at (or just after) each event time; no interpolation.
        k = np.clip(np.searchsorted(data.time, [e.time for e in events]), 0, len(data.time) - 1)
        where = (
            data.target_path
            if kind == "unreachable" and data.target_path is not None
            else data.tool_cmd
        )
        rec.log(
            f"{MARKERS}/{kind}",
            rr.Points3D(
                where[k],
                colors=[colors[kind]],
                radii=[0.015],
                labels=[e.text or kind for e in events],
            ),
            static=True,
        )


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
