"""Rerun recordings of a run, written columnar and atomically (read back: :mod:`.read`).

This module holds no kinematics: it receives the finished arrays of a run
(:class:`~kinsim.scenario.result.RunData`) and writes them, one ``send_columns`` call per
entity (the parts: :mod:`.series`), to ``logs/<scenario>.rrd``; the entities are
:mod:`kinsim.recording.entities`, the viewer's layout :mod:`.layout`. The
one conversion it does is representational: rotation matrices to quaternions, in Rerun's
order. A baseline recording (``baseline=True``) keeps only ``joints/*``, ``errors/*``,
``singularity/*``, ``events/*`` and ``meta/*``, decimated to at most
:data:`~kinsim.recording.entities.BASELINE_MAX_SAMPLES` samples (the last sample always
kept); scalars stay float64.
"""

from __future__ import annotations

import shutil
from pathlib import Path
from typing import Any

import numpy as np
import rerun as rr

from kinsim.errors import RecordingError
from kinsim.recording.entities import (
    APP_ID,
    baseline_indices,
)
from kinsim.recording.files import RecordingFile
from kinsim.recording.layout import (
    Camera,
    default_blueprint,
    drawing_scale,
    floor_height,
    scene_camera,
)
from kinsim.recording.series import (
    log_errors,
    log_footer,
    log_header,
    log_labels,
    log_limits,
    log_overview,
    log_samples,
    marker_index,
    marker_source,
    point_paths,
)
from kinsim.recording.shapes import joint_radius
from kinsim.recording.workspace import log_overlay
from kinsim.scenario.events import EVENT_KINDS
from kinsim.scenario.result import RunData
from kinsim.workspace.view import WorkspaceView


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
    camera = None if baseline else run_camera(data)
    blueprint = default_blueprint(baseline, camera, motion=False, floor=floor_height(data.geoms))
    out = RecordingFile(path, blueprint)

    def log(rec: Any) -> None:
        _log_run(rec, data, baseline)
        if overlay is not None and not baseline:
            log_overlay(rec, overlay)

    out.run(log)
    if spawn:
        _stream_to_viewer(data, baseline, out.recording_id, blueprint)
    return path


def run_camera(data: RunData) -> Camera:
    """The camera framing a finished run's bodies and paths."""
    xyz = data.body_poses[..., :3, 3].reshape(-1, 3)
    finite = xyz[np.isfinite(xyz).all(axis=1)]
    if len(finite):
        lo, hi = finite.min(axis=0), finite.max(axis=0)
    else:
        lo = hi = np.zeros(3)
    return scene_camera(lo, hi, point_paths(data), 2 * joint_radius(data.geoms), finite)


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
    full = data.samples is None
    keep = baseline_indices(len(data.time)) if baseline and full else slice(None)
    samples = len(data.time) if full else int(data.samples or 0)
    paths = () if baseline else tuple(point_paths(data))
    log_header(rec, data, baseline=baseline, samples=samples, paths=paths)
    time = data.time[keep]
    log_samples(rec, time, data.q_cmd[keep], data.q_sim[keep], data.manipulability[keep])
    for name, series in data.errors.items():
        log_errors(rec, name, time, series[keep], display=not baseline)
    if not baseline:
        _log_world(rec, data)
    t_end = float(data.time[-1]) if len(data.time) else 0.0
    log_footer(rec, dict(data.summary), data.events, baseline=baseline, t_end=t_end)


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
    scale = drawing_scale(None, joint_radius(data.geoms))
    if len(data.time):
        log_labels(rec, data.body_names, data.body_poses, scale)
    log_overview(rec, data.events, markers, points, path_time=data.time, scale=scale)
    log_limits(rec, dict(data.summary), float(data.time[-1]) if len(data.time) else 0.0)
