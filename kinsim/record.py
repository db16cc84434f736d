"""Rerun recordings of a scenario run, written columnar and atomically (read: kinsim.replay).

This module holds no kinematics: it receives the finished arrays of a run (:class:`RunData`)
and writes them, one ``send_columns`` call per entity, to ``logs/<scenario>.rrd``. The one
conversion it does is representational: rotation matrices to quaternions and kinsim's
``wxyz`` order to Rerun's ``xyzw`` (in :func:`_rerun_quat`, the only place).

Entity paths (no leading slash; the timeline is ``sim_time``, a duration in seconds):

- ``world``: static view coordinates (right-handed, z up)
- ``world/bodies/<body>``: ``Transform3D`` world_T_body over time (stored as float32)
- ``world/bodies/<body>/geoms/<i>``: static geometry in the body frame (world: ``world/geoms/<i>``)
- ``world/target``: ``Points3D``, one Cartesian target per time (Cartesian paths only)
- ``world/tool_cmd``: ``Points3D``, FK of the joint commands [m]
- ``world/tool_sim``: ``Points3D``, simulated tool site [m]
- ``world/paths/{target,tool_cmd,tool_sim}``: static ``LineStrips3D`` of the whole paths
- ``world/markers/<event kind>``: static ``Points3D`` where each event happened (labelled)
- ``joints/q_cmd``: ``Scalars`` (T, n): commanded joint values [rad | m]
- ``joints/q_sim``: ``Scalars`` (T, n): simulated joint values [rad | m]
- ``errors/<name>``: ``Scalars`` (T,): consistency [m], tracking [m], tracking_rot [rad], task [m]
- ``singularity/manipulability``: ``Scalars`` (T,): Yoshikawa manipulability
- ``events/branch_switch``: ``TextLog`` at the times the IK branch switched
- ``events/unreachable``: ``TextLog`` at the times of unreachable samples
- ``meta/run``: static JSON: scenario, robot, kinsim version, names, mode
- ``meta/scenario``: static text: the scenario's TOML source
- ``meta/summary``: static JSON: the reported figures (max errors, verdict, ...)

A baseline recording (``baseline=True``) keeps only ``joints/*``, ``errors/*``,
``singularity/*``, ``events/*`` and ``meta/*``, decimated to at most
:data:`BASELINE_MAX_SAMPLES` samples (the last sample always kept); scalars stay float64.
"""

from __future__ import annotations

import json
import math
import os
import uuid
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType
from typing import Any, Literal

import numpy as np
import numpy.typing as npt

from kinsim.errors import KinsimError, ShapeError

FloatArray = npt.NDArray[np.float64]

APP_ID = "kinsim"
TIMELINE = "sim_time"

WORLD = "world"
BODIES = "world/bodies"
WORLD_GEOMS = "world/geoms"
TARGET = "world/target"
TOOL_CMD = "world/tool_cmd"
TOOL_SIM = "world/tool_sim"
PATHS = "world/paths"
PATH_NAMES = ("target", "tool_cmd", "tool_sim")
MARKERS = "world/markers"
BODY_AXIS_LENGTH = 0.05  # [m] drawn length of each body frame's axes
Q_CMD = "joints/q_cmd"
Q_SIM = "joints/q_sim"
ERRORS = "errors"
ERROR_NAMES = ("consistency", "tracking", "tracking_rot", "task")
MANIPULABILITY = "singularity/manipulability"
EVENTS = "events"
EVENT_KINDS = ("branch_switch", "unreachable")
META_RUN = "meta/run"
META_SCENARIO = "meta/scenario"
META_SUMMARY = "meta/summary"

BASELINE_MAX_SAMPLES = 400
"""A baseline keeps at most this many time samples of each series."""

GEOM_KINDS = ("plane", "sphere", "capsule", "ellipsoid", "cylinder", "box")
_PLANE_HALF_EXTENT = 2.0  # [m] drawn size of an infinite MuJoCo plane (size 0)


def error_entity(name: str) -> str:
    """Entity path of one error series, e.g. ``errors/tracking``."""
    return f"{ERRORS}/{name}"


def event_entity(kind: str) -> str:
    """Entity path of one event kind, e.g. ``events/unreachable``."""
    return f"{EVENTS}/{kind}"


def body_entity(body: str) -> str:
    """Entity path of a body's world pose, e.g. ``world/bodies/link3``."""
    import rerun as rr

    return f"{BODIES}/{rr.escape_entity_path_part(body)}"


# -- data handed over by the runner ---------------------------------------------------------


@dataclass(frozen=True)
class Geom:
    """Static geometry attached to a body (MuJoCo geom semantics).

    Attributes:
        body: Name of the body it is attached to; ``""`` for the world.
        kind: ``"plane" | "sphere" | "capsule" | "ellipsoid" | "cylinder" | "box"``.
        size: MuJoCo ``geom_size`` [m]: radius / (radius, half-length) / half-sizes.
        pos: Position in the body frame [m].
        quat: Orientation in the body frame, unit quaternion ``wxyz``.
        rgba: Colour, each channel in [0, 1].
        name: The geom's name, ``""`` if it has none.
    """

    body: str
    kind: str
    size: tuple[float, float, float]
    pos: tuple[float, float, float] = (0.0, 0.0, 0.0)
    quat: tuple[float, float, float, float] = (1.0, 0.0, 0.0, 0.0)
    rgba: tuple[float, float, float, float] = (0.7, 0.7, 0.7, 1.0)
    name: str = ""

    def __post_init__(self) -> None:
        if self.kind not in GEOM_KINDS:
            raise ValueError(
                f"Geom.kind: expected one of {', '.join(GEOM_KINDS)}, got {self.kind!r}"
            )


_MJ_GEOM_KINDS = {
    "mjGEOM_PLANE": "plane",
    "mjGEOM_SPHERE": "sphere",
    "mjGEOM_CAPSULE": "capsule",
    "mjGEOM_ELLIPSOID": "ellipsoid",
    "mjGEOM_CYLINDER": "cylinder",
    "mjGEOM_BOX": "box",
}


def geoms_from_model(model: Any) -> tuple[Geom, ...]:
    """The primitive geoms of a compiled ``mujoco.MjModel`` (meshes and height fields skipped).

    Args:
        model: A compiled MuJoCo model.

    Returns:
        One :class:`Geom` per primitive geom, in model order; ``body`` is ``""`` for the world.
    """
    from kinsim._mujoco import mujoco

    kinds = {int(getattr(mujoco.mjtGeom, k)): v for k, v in _MJ_GEOM_KINDS.items()}
    out: list[Geom] = []
    for i in range(model.ngeom):
        kind = kinds.get(int(model.geom_type[i]))
        if kind is None:
            continue
        body_id = int(model.geom_bodyid[i])
        out.append(
            Geom(
                body="" if body_id == 0 else model.body(body_id).name,
                kind=kind,
                size=_floats3(model.geom_size[i]),
                pos=_floats3(model.geom_pos[i]),
                quat=_floats4(model.geom_quat[i]),
                rgba=_floats4(model.geom_rgba[i]),
                name=model.geom(i).name,
            )
        )
    return tuple(out)


def _floats3(v: Any) -> tuple[float, float, float]:
    return (float(v[0]), float(v[1]), float(v[2]))


def _floats4(v: Any) -> tuple[float, float, float, float]:
    return (float(v[0]), float(v[1]), float(v[2]), float(v[3]))


@dataclass(frozen=True)
class Event:
    """A marker on the timeline.

    Attributes:
        time: Simulation time [s].
        kind: ``"branch_switch"`` or ``"unreachable"``.
        text: What happened, in words.
    """

    time: float
    kind: Literal["branch_switch", "unreachable"]
    text: str = ""


def _readonly(a: Any, dtype: type = np.float64) -> FloatArray:
    view: FloatArray = np.asarray(a, dtype=dtype).view()
    view.flags.writeable = False
    return view


@dataclass(frozen=True, eq=False)
class RunData:
    """The finished arrays of one run, SI units; arrays are stored as read-only views.

    Attributes:
        scenario: Scenario name.
        robot: Robot name.
        scenario_source: TOML text of the scenario (metadata).
        time: ``(T,)`` simulation time [s], non-decreasing.
        joint_names: ``n`` joint names.
        q_cmd: ``(T, n)`` commanded joint values [rad | m].
        q_sim: ``(T, n)`` simulated joint values [rad | m].
        body_names: ``nb`` body names.
        body_poses: ``(T, nb, 4, 4)`` world_T_body from the simulation.
        geoms: Static geometry attached to bodies.
        target_path: ``(T, 3)`` Cartesian targets [m]; ``None`` for joint-space paths.
        tool_cmd: ``(T, 3)`` FK of the commands [m].
        tool_sim: ``(T, 3)`` simulated tool site [m].
        errors: ``(T,)`` series by name: ``consistency`` [m], ``tracking`` [m],
            ``tracking_rot`` [rad], ``task`` [m] (optional).
        manipulability: ``(T,)`` manipulability measure.
        events: Branch switches and unreachable samples.
        summary: The reported figures (max errors, verdict, ...).
    """

    scenario: str
    robot: str
    scenario_source: str
    time: FloatArray
    joint_names: tuple[str, ...]
    q_cmd: FloatArray
    q_sim: FloatArray
    body_names: tuple[str, ...]
    body_poses: FloatArray
    geoms: tuple[Geom, ...]
    target_path: FloatArray | None
    tool_cmd: FloatArray
    tool_sim: FloatArray
    errors: Mapping[str, FloatArray]
    manipulability: FloatArray
    events: tuple[Event, ...] = ()
    summary: Mapping[str, float | int | str] = field(default_factory=dict)

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        time = _readonly(self.time)
        n_t, n, nb = time.shape[0], len(self.joint_names), len(self.body_names)
        _check("RunData.time", "(T,)", time, (n_t,))
        set_(self, "time", time)
        if n_t > 1 and np.any(np.diff(time) < 0):
            raise ValueError("RunData.time: expected non-decreasing times")
        for name, shape in (
            ("q_cmd", (n_t, n)),
            ("q_sim", (n_t, n)),
            ("body_poses", (n_t, nb, 4, 4)),
            ("tool_cmd", (n_t, 3)),
            ("tool_sim", (n_t, 3)),
            ("manipulability", (n_t,)),
        ):
            arr = _readonly(getattr(self, name))
            _check(f"RunData.{name}", str(shape), arr, shape)
            set_(self, name, arr)
        if self.target_path is not None:
            target = _readonly(self.target_path)
            _check("RunData.target_path", f"({n_t}, 3)", target, (n_t, 3))
            set_(self, "target_path", target)
        errors = {}
        for key, series in self.errors.items():
            arr = _readonly(series)
            _check(f"RunData.errors[{key!r}]", f"({n_t},)", arr, (n_t,))
            errors[key] = arr
        set_(self, "errors", MappingProxyType(errors))
        set_(self, "summary", MappingProxyType(dict(self.summary)))
        set_(self, "joint_names", tuple(self.joint_names))
        set_(self, "body_names", tuple(self.body_names))
        known = {*self.body_names, ""}
        for g in self.geoms:
            if g.body not in known:
                raise ValueError(f"RunData.geoms: geom on unknown body {g.body!r}")
        for e in self.events:
            if e.kind not in EVENT_KINDS:
                raise ValueError(f"RunData.events: expected kind in {EVENT_KINDS}, got {e.kind!r}")


def _check(argument: str, expected: str, arr: FloatArray, shape: tuple[int, ...]) -> None:
    if arr.shape != shape:
        raise ShapeError(argument, expected, arr.shape)


# -- writing ---------------------------------------------------------------------------------


class RecordingError(KinsimError):
    """A recording cannot be written, read or shown (missing file, not an .rrd, no viewer)."""


def _rerun_quat(quat_wxyz: FloatArray) -> FloatArray:
    """kinsim's ``wxyz`` quaternions to Rerun's ``xyzw``; the only reordering in kinsim."""
    return np.ascontiguousarray(np.roll(quat_wxyz, -1, axis=-1))


def _kinsim_quat(quat_xyzw: FloatArray) -> FloatArray:
    """Rerun's ``xyzw`` quaternions back to kinsim's ``wxyz`` (inverse of :func:`_rerun_quat`)."""
    return np.roll(quat_xyzw, 1, axis=-1)


def baseline_indices(n_samples: int, max_samples: int = BASELINE_MAX_SAMPLES) -> npt.NDArray[Any]:
    """Sample indices a baseline keeps: every k-th sample plus the last one."""
    if n_samples == 0:
        return np.zeros(0, dtype=np.intp)
    stride = max(1, math.ceil(n_samples / max_samples))
    return np.unique(np.r_[np.arange(0, n_samples, stride), n_samples - 1])


def default_blueprint(baseline: bool = False) -> Any:
    """The default Rerun layout: 3D view beside joints, errors, singularity and events."""
    import rerun.blueprint as rrb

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


def _kinsim_version() -> str:
    from kinsim import __version__

    return str(__version__)


def write_recording(
    data: RunData, path: str | Path, *, spawn: bool = False, baseline: bool = False
) -> Path:
    """Write ``data`` to a Rerun ``.rrd`` file atomically (temp file + ``os.replace``).

    Args:
        data: The finished arrays of one run.
        path: Destination, e.g. ``logs/<scenario>.rrd``; its folder is created.
        spawn: Also stream the recording to a newly spawned Rerun viewer.
        baseline: Write a compact baseline (joints, errors, events, metadata; decimated).

    Returns:
        The path written.

    Raises:
        RecordingError: The file cannot be written, or the viewer cannot be started.
    """
    import rerun as rr

    path = Path(path)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        # Same folder, so os.replace is atomic; mode 0o666 lets the umask decide, like open().
        tmp = path.parent / f".{path.name}.{uuid.uuid4().hex}.tmp"
        os.close(os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666))
    except OSError as exc:
        raise RecordingError(f"{path}: cannot write the recording: {exc.strerror}") from None
    blueprint = default_blueprint(baseline)
    rec = rr.RecordingStream(APP_ID)
    try:
        rec.save(tmp, default_blueprint=blueprint)
        _log_run(rec, data, baseline)
        rec.flush()
        rec.disconnect()
        os.replace(tmp, path)
    except BaseException:
        # Ctrl-C or any failure: leave no half-written file behind, keep the old one.
        rec.disconnect()
        tmp.unlink(missing_ok=True)
        raise
    if spawn:
        _stream_to_viewer(data, baseline, rec.get_recording_id(), blueprint)
    return path


def viewer_executable() -> str:
    """Path of the ``rerun`` viewer shipped with rerun-sdk (found even outside an active venv).

    Raises:
        RecordingError: No Rerun viewer is installed.
    """
    import shutil

    try:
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
    import rerun as rr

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
    import rerun as rr

    keep = baseline_indices(len(data.time)) if baseline else slice(None)
    time = data.time[keep]
    index = [rr.TimeColumn(TIMELINE, duration=time)]

    meta = {
        "scenario": data.scenario,
        "robot": data.robot,
        "kinsim_version": _kinsim_version(),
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
    import rerun as rr

    from kinsim.transforms import matrix_to_quat

    rec.log(WORLD, rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
    quats = _rerun_quat(matrix_to_quat(data.body_poses[..., :3, :3]))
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
        quat = rr.Quaternion(xyzw=_rerun_quat(np.array(g.quat)))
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
    import rerun as rr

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
    import rerun as rr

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
