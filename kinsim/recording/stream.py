"""Recording a run as it streams: each piece is decimated and written as it comes
(:class:`RecordingSink`), so that neither memory nor the file grows with every step.

What is kept follows the scenario's ``[record]`` table
(:class:`~kinsim.scenario.spec.RecordSettings`): poses, points, joints and
manipulability every ``stride`` steps (and the last step); errors at every step, or, per
interval of ``stride`` steps, at the step where each is largest. NaN ranks above every
number there (a failure is never hidden), except in the task series, where NaN marks a
sample without a target. The entities are those of :mod:`.entities`, written by the
functions of :mod:`.write`; :class:`BaselineTap` keeps a baseline's samples of a run.

Past the ~500-line guide on purpose: the streaming sink and its decimation (the window
maxima that never hide a failure) are one concept, the recording of a run as it comes.
"""

from __future__ import annotations

import math
import socket
import time as _time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import rerun as rr

from kinsim.errors import RecordingError
from kinsim.model.mechanism import Task
from kinsim.model.transforms import FloatArray
from kinsim.recording.entities import APP_ID
from kinsim.recording.files import RecordingFile
from kinsim.recording.layout import (
    DISPLAY,
    default_blueprint,
    drawing_scale,
    floor_height,
    plot_ranges,
    scene_camera,
)
from kinsim.recording.series import (
    error_key,
    joint_groups,
    log_display,
    log_error_path,
    log_errors,
    log_footer,
    log_header,
    log_joint_plots,
    log_labels,
    log_limits,
    log_overview,
    log_samples,
    log_trail,
    log_worst,
    marker_source,
)
from kinsim.recording.shapes import joint_radius
from kinsim.recording.window_max import WindowMax
from kinsim.recording.workspace import log_overlay
from kinsim.recording.write import viewer_executable
from kinsim.scenario.events import Event
from kinsim.scenario.pieces import RunChunk, RunHeader
from kinsim.scenario.result import RunData, ScenarioResult
from kinsim.scenario.spec import RecordSettings
from kinsim.workspace.view import WorkspaceView

MAX_PATH_POINTS = 20_000
"""Most points of each whole-path line strip, an overview (the recorded points hold every
recorded sample); a coarser stride beyond it."""
VIEWER_PORT = 9876
"""The port a live viewer listens on (Rerun's default); one already there is used."""
FLUSH_SAMPLES = 4096
"""Recorded samples buffered before they are logged (a few hundred kB)."""
_SERIES = ("time", "q_cmd", "q_sim", "manipulability", "body_poses")
_RATES = tuple(f"tool_{k}_{s}" for s in ("cmd", "sim") for k in ("speed", "acc", "jerk"))


_HTTP2_PREFACE = b"PRI * HTTP/2.0\r\n\r\nSM\r\n\r\n" + bytes(3) + b"\x04" + bytes(5)
"""HTTP/2's client preface and an empty SETTINGS frame: a gRPC server (Rerun's viewer)
answers with a SETTINGS frame of its own."""
_PROBE_S = 1.0  # [s] the most a viewer may take to answer the probe


def viewer_on_port(port: int) -> bool:
    """Whether a Rerun viewer listens on ``port`` (False: the port is free, a viewer may
    be spawned there).

    ``rr.spawn`` takes anything listening for a viewer and streams to it: a program that
    is not one left the run waiting ten seconds for a flush, then a traceback, then a
    hang at exit.

    Raises:
        RecordingError: something else listens there (one line naming the port).
    """
    try:
        conn = socket.create_connection(("127.0.0.1", port), timeout=_PROBE_S)
    except OSError:
        return False
    head = b""
    try:
        with conn:
            conn.sendall(_HTTP2_PREFACE)
            while len(head) < 9 and (part := conn.recv(9 - len(head))):
                head += part
    except OSError:
        pass
    if len(head) == 9 and head[3] == 0x04:  # a SETTINGS frame: an HTTP/2 (gRPC) server
        return True
    raise RecordingError(
        f"--viewer-port {port}: port {port} is in use by a program that is not a Rerun "
        "viewer; choose a free port with --viewer-port"
    )


def recorded(start: int, n: int, stride: int, total: int) -> np.ndarray:
    """Local indices of the recorded samples among samples ``start .. start + n - 1`` of a
    run of ``total``: every ``stride``-th sample of the run and its last one."""
    g = np.arange(start, start + n)
    return np.flatnonzero((g % stride == 0) | (g == total - 1))


NAN_NOT_JUDGED = ("task", "task_rot", "torque_ratio")
"""Error series whose NaN means "not judged here" (no target, an event's window), not a
worst case: a decimated recording keeps their largest judged value."""


def _empty(header: RunHeader) -> RunData:
    """A run with no samples, carrying the header's names, geometry and source."""
    n, nb = len(header.joint_names), len(header.body_names)
    sc = header.scenario
    return RunData(
        scenario=sc.name,
        robot=header.mechanism.name,
        scenario_source=sc.source,
        time=np.zeros(0),
        joint_names=header.joint_names,
        q_cmd=np.zeros((0, n)),
        q_sim=np.zeros((0, n)),
        body_names=header.body_names,
        body_poses=np.zeros((0, nb, 4, 4)),
        geoms=header.geoms,
        target_path=np.zeros((0, 3)) if header.has_target else None,
        tool_cmd=np.zeros((0, 3)),
        tool_sim=np.zeros((0, 3)),
        errors={},
        manipulability=np.zeros(0),
    )


class RecordingSink:
    """Writes a streamed run to ``path`` atomically (see :class:`~.files.RecordingFile`).

    Args:
        path: Destination, e.g. ``logs/<scenario>.rrd``.
        settings: What to keep; the scenario's ``[record]`` table when None.
        spawn: Stream the same recording to a newly spawned Rerun viewer too.
        overlay: Makes a workspace cross-section through the run's path (its points
            ``(k, 3)`` as the overview keeps them) to show with the run.
        viewer_port: The live viewer's port: a viewer (or ``rerun --save``) already
            listening there receives the run, else one is spawned on it.

    Attributes:
        seconds: Wall time spent recording [s].
        written: The path, once the run ended and the file is in place.
    """

    def __init__(
        self,
        path: Path,
        settings: RecordSettings | None = None,
        spawn: bool = False,
        overlay: Callable[[FloatArray], WorkspaceView] | None = None,
        viewer_port: int = VIEWER_PORT,
    ) -> None:
        self.path, self.settings, self.spawn = Path(path), settings, spawn
        self.viewer_port = viewer_port
        self.overlay = overlay
        self.seconds = 0.0
        self.written: Path | None = None
        self._file: RecordingFile | None = None
        self._live: Any = None

    # -- the Sink protocol (kinsim.scenario.stream) ----------------------------------------

    def begin(self, header: RunHeader) -> None:
        t0 = _time.perf_counter()
        settings = self.settings or header.scenario.record
        n_t = header.steps
        self._header = header
        self._stride = settings.stride(header.timestep)
        self._path_stride = max(self._stride, math.ceil(n_t / MAX_PATH_POINTS))
        self._full_errors = settings.errors == "full"
        self._windows: dict[str, WindowMax] = {}
        self._paths: dict[str, list[FloatArray]] = {}
        self._path_time: list[FloatArray] = []
        self._lo, self._hi = np.full(3, np.inf), np.full(3, -np.inf)
        self._pending: list[Event] = []
        self._seen = 0
        self._markers: dict[str, list[FloatArray]] = {}
        self._last: dict[str, FloatArray] = {}
        self._buffer: dict[str, list[FloatArray]] = {k: [] for k in _SERIES}
        self._error_buffer: dict[str, list[tuple[FloatArray, FloatArray]]] = {}
        self._shown_buffer: dict[str, list[tuple[FloatArray, FloatArray]]] = {}
        self._shown_windows: dict[str, WindowMax] = {}
        self._path_error: list[FloatArray] = []
        self._origins: list[FloatArray] = []  # the bodies' origins at the path's samples
        self._prismatic: tuple[bool, ...] | None = None
        # The elbow's trail (a serial arm's middle link): where a redundant arm's
        # self-motion, or any branch, carries it.
        bodies = header.body_names
        dof = len(header.joint_names)
        middle = dof // 2 + dof % 2
        self._elbow = (
            middle if header.mechanism.kind == "serial" and 0 < middle < len(bodies) else None
        )
        self._elbow_path: list[FloatArray] = []
        self._worst: tuple[float, float, FloatArray] = (-math.inf, math.nan, np.zeros(3))
        self._buffered = 0
        names = (
            ("target", "tool_cmd", "tool_sim") if header.has_target else ("tool_cmd", "tool_sim")
        )
        mech = header.mechanism
        serial = mech.kind == "serial"
        reach = getattr(mech, "reach", None)
        self._scale = drawing_scale(
            reach if isinstance(reach, float) else None, joint_radius(header.geoms)
        )
        self._motion = serial
        # The camera frames what the run shows: the layout goes in at the end (it is the
        # file's default and active blueprint wherever it stands in the file).
        self._file = RecordingFile(self.path, None)
        if self.spawn:
            try:
                viewer_on_port(self.viewer_port)
            except RecordingError:
                self.abort()
                raise
            blueprint = default_blueprint(motion=serial)
            self._live = rr.RecordingStream(APP_ID, recording_id=self._file.recording_id)
            try:
                rr.spawn(
                    port=self.viewer_port,
                    executable_path=viewer_executable(),
                    default_blueprint=blueprint,
                    recording=self._live,
                )
            except (RuntimeError, OSError) as exc:
                self.abort()
                raise RecordingError(f"cannot stream to the Rerun viewer: {exc}") from None
        empty = _empty(header)
        # A serial chain's joints are its DH joints; a linkage drives revolute cranks.
        types = mech.joint_types if serial else "R" * len(header.joint_names)
        prismatic = (
            tuple(t == "P" for t in types) if len(types) == len(header.joint_names) else None
        )
        self._prismatic = prismatic
        self._log(
            lambda rec: log_header(
                rec,
                empty,
                baseline=False,
                samples=n_t,
                paths=names,
                scale=self._scale,
                prismatic=prismatic,
                motion=serial,
            )
        )
        self.seconds += _time.perf_counter() - t0

    def add(self, chunk: RunChunk) -> None:
        t0 = _time.perf_counter()
        h, n = self._header, len(chunk.time)
        keep = recorded(chunk.start, n, self._stride, h.steps)
        points = {"tool_cmd": chunk.tool_cmd, "tool_sim": chunk.tool_sim}
        if chunk.target_path is not None:
            points = {"target": chunk.target_path, **points}
        buf = self._buffer
        buf["time"].append(chunk.time[keep])
        buf["q_cmd"].append(chunk.q_cmd[keep])
        buf["q_sim"].append(chunk.q_sim[keep])
        buf["manipulability"].append(chunk.singularity(keep))
        poses = chunk.body_poses[keep]
        buf["body_poses"].append(poses)
        if chunk.start == 0 and len(chunk.time):
            # The frame labels, once the first piece shows which origins coincide.
            names, first = h.body_names, chunk.body_poses
            self._log(lambda rec: log_labels(rec, names, first, self._scale))
        if poses.size:
            xyz = poses[..., :3, 3].reshape(-1, 3)
            xyz = xyz[np.isfinite(xyz).all(axis=1)]
            if len(xyz):
                self._lo = np.minimum(self._lo, xyz.min(axis=0))
                self._hi = np.maximum(self._hi, xyz.max(axis=0))
        for name in _RATES:
            if name in chunk.rates:
                buf.setdefault(name, []).append(chunk.rates[name][keep])
        for name, xyz in points.items():
            buf.setdefault(name, []).append(xyz[keep])
        for name, (t, v) in self._errors(chunk).items():
            self._error_buffer.setdefault(name, []).append((t, v))
        for name, (t, v) in self._shown(chunk).items():
            self._shown_buffer.setdefault(name, []).append((t, v))
        self._buffered += len(keep) + (n if self._full_errors else 0)
        if self._buffered >= FLUSH_SAMPLES:
            self._flush()
        on_path = recorded(chunk.start, n, self._path_stride, h.steps)
        tracking = chunk.errors.get("tracking")
        if tracking is not None:
            judged = chunk.judged.get("tracking", np.ones(n, dtype=bool))
            shown = np.where(judged, tracking, np.nan)
            self._path_error.append(shown[on_path])
            if judged.any():
                k = int(np.nanargmax(shown)) if np.isfinite(shown).any() else -1
                if k >= 0 and shown[k] > self._worst[0]:
                    self._worst = (float(shown[k]), float(chunk.time[k]), chunk.tool_sim[k].copy())
        for name, xyz in points.items():
            # float32, as Rerun stores points anyway.
            self._paths.setdefault(name, []).append(xyz[on_path].astype(np.float32))
            self._last[name] = xyz[-1]
        self._path_time.append(chunk.time[on_path])
        origins = chunk.body_poses[on_path][..., :3, 3].reshape(-1, 3)
        self._origins.append(origins[np.isfinite(origins).all(axis=1)].astype(np.float32))
        if self._elbow is not None:
            elbow = chunk.body_poses[on_path, self._elbow, :3, 3]
            self._elbow_path.append(elbow.astype(np.float32))
        self._place_markers(chunk, points)
        self.seconds += _time.perf_counter() - t0

    def _flush(self) -> None:
        """Log what was buffered: few, long columns cost Rerun far less than many short."""
        buf, errs, shown_buf = self._buffer, self._error_buffer, self._shown_buffer
        self._buffer = {k: [] for k in _SERIES}
        self._error_buffer = {}
        self._shown_buffer = {}
        self._buffered = 0
        if not buf["time"]:
            return
        cat = {k: np.concatenate(v) for k, v in buf.items() if v}
        points: dict[str, FloatArray] = {
            k: cat[k] for k in ("target", "tool_cmd", "tool_sim") if k in cat
        }
        errors = _joined(errs)
        shown = _joined(shown_buf)
        names = self._header.body_names
        rates = {k: cat[k] for k in _RATES if k in cat}

        def log(rec: Any) -> None:
            log_samples(
                rec,
                cat["time"],
                cat["q_cmd"],
                cat["q_sim"],
                cat["manipulability"],
                names,
                cat["body_poses"],
                points,
                rates,
            )
            for name, (t, v) in errors.items():
                log_errors(rec, name, t, v)
            for name, (t, v) in shown.items():
                log_display(rec, name, t, v)
            if self._prismatic is not None:
                log_joint_plots(rec, cat["time"], cat["q_cmd"], cat["q_sim"], self._prismatic)

        self._log(log)

    def end(self, result: ScenarioResult) -> None:
        t0 = _time.perf_counter()
        self._flush()
        errors, shown = {}, {}
        for name, window in self._windows.items():
            if window.pending is not None:
                t, v = window.pending
                errors[name] = (np.array([t]), np.array([v]))
        for name, window in self._shown_windows.items():
            if window.pending is not None:
                t, v = window.pending
                shown[name] = (np.array([t]), np.array([v]))
        for e in self._pending:  # events after the last sample: drawn at it
            self._markers.setdefault(e.kind, []).append(self._where(e.kind, self._last))
        markers = {k: np.asarray(v) for k, v in self._markers.items()}
        paths = {k: np.concatenate(v) for k, v in self._paths.items()}
        path_time = np.concatenate(self._path_time) if self._path_time else np.zeros(0)
        summary = result.record()
        lo, hi = (self._lo, self._hi) if np.all(self._lo <= self._hi) else (np.zeros(3),) * 2
        origins = np.concatenate(self._origins) if self._origins else None
        camera = scene_camera(lo, hi, paths, 2 * joint_radius(self._header.geoms), origins)
        floor = floor_height(self._header.geoms)
        blueprint = default_blueprint(
            camera=camera,
            motion=self._motion,
            floor=floor,
            rotation=self._header.mechanism.task is not Task.POINT,
            ranges=plot_ranges(summary),
            world="min_clearance" in result.physical or "max_torque_ratio" in result.physical,
            joint_units=tuple(joint_groups(self._prismatic)),
        )
        t_end = float(path_time[-1]) if len(path_time) else 0.0
        view = None
        if self.overlay is not None:
            through = paths["target"] if "target" in paths else paths["tool_cmd"]
            view = self.overlay(through.astype(np.float64))

        def log(rec: Any) -> None:
            for name, (t, v) in errors.items():
                log_errors(rec, name, t, v)
            for name, (t, v) in shown.items():
                log_display(rec, name, t, v)
            log_limits(rec, result.record(), t_end)
            limit = float(result.limits.get("max_tracking", math.nan))
            notes: tuple[str, ...] = ()
            if "tool_sim" in paths and self._path_error:
                path_error = np.concatenate(self._path_error)
                if log_error_path(rec, paths["tool_sim"], path_error, limit, self._scale):
                    notes = (error_key(limit),)
            if math.isfinite(self._worst[0]):
                log_worst(rec, "tracking", *self._worst, scale=self._scale)
            if self._elbow is not None and self._elbow_path:
                name = self._header.body_names[self._elbow]
                log_trail(rec, name, np.concatenate(self._elbow_path), self._scale)
            log_overview(rec, result.events, markers, paths, path_time=path_time, scale=self._scale)
            log_footer(rec, summary, result.events, t_end=t_end, notes=notes)
            if view is not None:
                log_overlay(rec, view)
            rec.send_blueprint(blueprint, make_active=True, make_default=True)

        self._log(log)
        assert self._file is not None
        self._file.run(lambda rec: None)
        if self._live is not None:
            try:
                self._live.flush(timeout_sec=10.0)
            except RuntimeError:  # the file is complete; the viewer did not take it all
                self._live.disconnect()
                raise RecordingError(
                    f"--viewer-port {self.viewer_port}: the Rerun viewer there did not take "
                    f"the whole run within 10 s; the recording {self.path} is complete"
                ) from None
            self._live.disconnect()
        self.written = self.path
        self.seconds += _time.perf_counter() - t0

    def abort(self) -> None:
        if self._file is not None:
            self._file.abort()
        if self._live is not None:
            self._live.disconnect()
            self._live = None

    # -------------------------------------------------------------------------------------

    def _log(self, log: Any) -> None:
        assert self._file is not None
        self._file.run(log, finish=False)
        if self._live is not None:
            try:
                log(self._live)
            except (RuntimeError, OSError) as exc:
                self.abort()
                raise RecordingError(f"cannot stream to the Rerun viewer: {exc}") from None

    def _errors(self, chunk: RunChunk) -> dict[str, tuple[FloatArray, FloatArray]]:
        if self._full_errors:
            return {k: (chunk.time, v) for k, v in chunk.errors.items()}
        out = {}
        for name, values in chunk.errors.items():
            window = self._windows.get(name)
            if window is None:
                worst_nan = name not in NAN_NOT_JUDGED
                window = WindowMax(self._stride, self._header.steps, nan_is_worst=worst_nan)
                self._windows[name] = window
            out[name] = window.add(chunk.start, chunk.time, values)
        return out

    def _shown(self, chunk: RunChunk) -> dict[str, tuple[FloatArray, FloatArray]]:
        """What each error plot shows: the series where the verdict judges it, NaN (a
        gap) elsewhere, so that plot and verdict agree; decimated like the SI series."""
        out = {}
        for name, values in chunk.errors.items():
            if name not in DISPLAY:
                continue
            mask = chunk.judged.get(name)
            shown = values if mask is None else np.where(mask, values, np.nan)
            if self._full_errors:
                out[name] = (chunk.time, shown)
                continue
            window = self._shown_windows.get(name)
            if window is None:
                window = WindowMax(self._stride, self._header.steps, nan_is_worst=False)
                self._shown_windows[name] = window
            out[name] = window.add(chunk.start, chunk.time, shown)
        return out

    def _where(self, kind: str, points: dict[str, FloatArray]) -> FloatArray:
        return points[marker_source(kind, self._header.has_target)]

    def _place_markers(self, chunk: RunChunk, points: dict[str, FloatArray]) -> None:
        """Each event at the sample at (or just after) its time, once that sample came."""
        self._pending += chunk.events[self._seen :]
        self._seen = len(chunk.events)
        t_last = chunk.time[-1]
        keep: list[Event] = []
        for e in self._pending:
            if e.time <= t_last:
                k = int(np.searchsorted(chunk.time, e.time))
                self._markers.setdefault(e.kind, []).append(self._where(e.kind, points)[k])
            else:
                keep.append(e)
        self._pending = keep


def _joined(
    buffered: dict[str, list[tuple[FloatArray, FloatArray]]],
) -> dict[str, tuple[FloatArray, FloatArray]]:
    """The buffered ``(time, values)`` pieces of each series, joined."""
    return {
        k: (np.concatenate([t for t, _ in v]), np.concatenate([x for _, x in v]))
        for k, v in buffered.items()
    }
