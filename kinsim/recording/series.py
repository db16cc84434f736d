"""The parts of a run recording, each logged as columns (``send_columns``): the header
(geometry, styles, scenario), the samples (body poses, paths, joints, motion), the
errors, the overview (events and unreachable stretches on the time axes) and the footer
(report, summary). :func:`kinsim.recording.write.write_recording` logs a finished run
with them, :class:`kinsim.recording.stream.RecordingSink` a run piece by piece.

Past the ~500-line guide on purpose: every part of a run recording's layout, logged as
columns; the writer of a finished run and the streaming sink share each part, so each is
written once, here.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from typing import Any

import numpy as np
import rerun as rr

from kinsim.model.transforms import FloatArray, matrix_to_quat
from kinsim.recording.entities import (
    MANIPULABILITY,
    MARKERS,
    META_REPORT,
    META_RUN,
    META_SCENARIO,
    META_SUMMARY,
    META_VERDICT,
    MOTION,
    MOTION_KINDS,
    PATHS,
    PLOT_EVENTS,
    PLOT_JOINTS,
    PLOT_UNREACHABLE,
    Q_CMD,
    Q_SIM,
    TIMELINE,
    UNREACHABLE_PATHS,
    WORLD,
    WORLD_GEOMS,
    body_entity,
    error_entity,
    event_entity,
    to_rerun_quat,
)
from kinsim.recording.layout import (
    DISPLAY,
    LIMIT_COLOR,
    LIMIT_LINES,
    MARKER_COLORS,
    MOTION_UNITS,
    PATH_COLORS,
    Scale,
    display_values,
    drawing_scale,
    joint_colors,
    joint_unit,
    report_markdown,
    unreachable_stretches,
)
from kinsim.recording.shapes import joint_radius, path_style, shape
from kinsim.recording.verdict_view import banner
from kinsim.scenario.events import EVENT_KINDS, Event
from kinsim.scenario.result import RunData
from kinsim.version import __version__


def log_header(
    rec: Any,
    data: RunData,
    *,
    baseline: bool,
    samples: int,
    paths: tuple[str, ...] = (),
    scale: Scale | None = None,
    prismatic: tuple[bool, ...] | None = None,
    motion: bool = False,
) -> None:
    """What a recording states once, before its series: metadata, names, geometry, styles.

    ``data`` gives the names, the geometry and the source (its arrays are not logged
    here); ``samples`` is the number of samples of the run; ``paths`` the points that
    will be logged (``target``, ``tool_cmd``, ``tool_sim``); ``scale`` the drawing sizes
    (from the geometry when None); ``prismatic`` which joints are lengths (their units);
    ``motion`` whether the tool's speed, acceleration and jerk will be logged.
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
    n = len(data.joint_names)
    units = [joint_unit(None if prismatic is None else prismatic[j]) for j in range(n)]
    # Same colour and name per joint (one legend entry): the command a thin line inside
    # the simulated, wide and pale.
    names = [f"{j} {u}" for j, u in zip(data.joint_names, units, strict=True)]
    for entity, alpha, width in ((Q_CMD, 255, 1.2), (Q_SIM, 110, 5.0)):
        rec.log(
            entity,
            rr.SeriesLines(names=names, colors=joint_colors(n, alpha), widths=[width] * n),
            static=True,
        )
    if baseline:
        return
    for unit, cols in joint_groups(prismatic).items():
        colors = [joint_colors(n, a) for a in (255, 110)]
        for leaf, alpha, width in (("q_cmd", 0, 1.2), ("q_sim", 1, 5.0)):
            rec.log(
                f"{PLOT_JOINTS[unit]}/{leaf}",
                rr.SeriesLines(
                    names=[names[j] for j in cols],
                    colors=[colors[alpha][j] for j in cols],
                    widths=[width] * len(cols),
                ),
                static=True,
            )
    scale = scale or drawing_scale(None, joint_radius(data.geoms))
    _log_styles(rec, "target" in paths, motion)
    rec.log(WORLD, rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
    for body in data.body_names:
        rec.log(body_entity(body), rr.TransformAxes3D(scale.axes), static=True)
    for i, g in enumerate(data.geoms):
        parent = body_entity(g.body) + "/geoms" if g.body else WORLD_GEOMS
        entity = f"{parent}/{i}"
        quat = rr.Quaternion(xyzw=to_rerun_quat(np.array(g.quat)))
        rec.log(entity, rr.Transform3D(translation=g.pos, quaternion=quat), static=True)
        rec.log(entity, shape(g), static=True)
    for name in paths:
        # The simulated tool is named: its label shows where the wrist geometry hides it.
        radius = scale.point * {"target": 1.0, "tool_cmd": 1.3, "tool_sim": 1.6}[name]
        label: dict[str, Any] = (
            {"labels": ["tool"], "show_labels": True} if name == "tool_sim" else {}
        )
        rec.log(
            f"{WORLD}/{name}",
            rr.Points3D.from_fields(colors=[PATH_COLORS[name]], radii=[radius], **label),
            static=True,
        )


LABEL_COLOR = (240, 240, 240)
"""Frame labels: near-white text on the viewer's dark label box (contrast about 15:1)."""


def log_labels(rec: Any, body_names: tuple[str, ...], body_poses: FloatArray, scale: Scale) -> None:
    """Each frame's name at its origin; frames whose origins coincide at every sample of
    ``body_poses`` ``(T, nb, 4, 4)`` (intersecting axes) share one label, on the first."""
    groups = label_groups(body_names, body_poses)
    for body in body_names:
        names = groups.get(body)
        if names is None:
            continue
        rec.log(
            f"{body_entity(body)}/label",
            rr.Points3D(
                [(0.0, 0.0, 0.0)],
                radii=[scale.line],
                colors=[LABEL_COLOR],
                labels=[" · ".join(names)],
                show_labels=True,
            ),
            static=True,
        )


def label_groups(body_names: tuple[str, ...], body_poses: FloatArray) -> dict[str, list[str]]:
    """The first body of each group of coincident frame origins -> the group's names."""
    origins = np.asarray(body_poses)[:, :, :3, 3]
    out: dict[str, list[str]] = {}
    taken: set[int] = set()
    for i, name in enumerate(body_names):
        if i in taken:
            continue
        same = [
            j
            for j in range(i, len(body_names))
            if j not in taken and np.allclose(origins[:, j], origins[:, i], rtol=0, atol=1e-9)
        ]
        taken.update(same)
        out[name] = [body_names[j] for j in same]
    return out


def _log_styles(rec: Any, has_target: bool, motion: bool) -> None:
    """Names (with units), colours and widths of the display series."""
    for name, spec in DISPLAY.items():
        if name == "penetration":
            # Evaluated samples only (every 32nd, and wherever it comes close): points.
            style: Any = rr.SeriesPoints(names=[spec.name], colors=[spec.color], marker_sizes=[2.0])
            rec.log(spec.entity, style, static=True)
        elif name not in ("task", "task_rot") or has_target:
            rec.log(
                spec.entity,
                rr.SeriesLines(names=[spec.name], colors=[spec.color], widths=[1.5]),
                static=True,
            )
    for kind, color in MARKER_COLORS.items():
        rec.log(
            f"{PLOT_EVENTS}/{kind}",
            rr.SeriesPoints(names=[kind.replace("_", " ")], colors=[color], marker_sizes=[5.0]),
            static=True,
        )
    if motion:
        for kind in MOTION_KINDS:
            # One entity per kind, columns (cmd, sim): one time column for both.
            rec.log(
                f"{MOTION}/{kind}",
                rr.SeriesLines(
                    names=[f"{kind} {s} [{MOTION_UNITS[kind]}]" for s in ("cmd", "sim")],
                    colors=[PATH_COLORS["tool_cmd"], PATH_COLORS["tool_sim"]],
                    widths=[1.2, 3.0],
                ),
                static=True,
            )


def joint_groups(prismatic: tuple[bool, ...] | None) -> dict[str, list[int]]:
    """The joints of each unit (``rad``, ``m``) of an arm that has both; empty otherwise
    (one joints plot then holds every joint in one unit)."""
    if prismatic is None or all(prismatic) or not any(prismatic):
        return {}
    return {
        "rad": [j for j, p in enumerate(prismatic) if not p],
        "m": [j for j, p in enumerate(prismatic) if p],
    }


def log_joint_plots(
    rec: Any, time: FloatArray, q_cmd: FloatArray, q_sim: FloatArray, prismatic: tuple[bool, ...]
) -> None:
    """The joints of each unit on its own plot (:func:`joint_groups`), as columns."""
    index = [rr.TimeColumn(TIMELINE, duration=time)]
    for unit, cols in joint_groups(prismatic).items():
        for leaf, q in (("q_cmd", q_cmd), ("q_sim", q_sim)):
            rec.send_columns(
                f"{PLOT_JOINTS[unit]}/{leaf}",
                indexes=index,
                columns=rr.Scalars.columns(scalars=np.ascontiguousarray(q[:, cols])),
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
    rates: dict[str, FloatArray] | None = None,
) -> None:
    """Series at the samples ``time`` ``(k,)``, as columns: joints ``(k, n)``,
    manipulability ``(k,)``, body poses ``(k, nb, 4, 4)``, points ``(k, 3)`` by name and
    the tool's rates ``(k,)`` by name (all six of ``tool_speed_cmd``, ...; each only when
    given)."""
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
    rates = rates or {}
    for kind in MOTION_KINDS if rates else ():
        both = np.stack([rates[f"tool_{kind}_cmd"], rates[f"tool_{kind}_sim"]], axis=1)
        # A command that jumps has no finite rate (inf): a gap in the plot, not its scale.
        shown = np.where(np.isfinite(both), both, np.nan)
        rec.send_columns(
            f"{MOTION}/{kind}", indexes=index, columns=rr.Scalars.columns(scalars=shown)
        )


def log_errors(
    rec: Any, name: str, time: FloatArray, values: FloatArray, display: bool = False
) -> None:
    """One error series (``errors/<name>``, SI) at the samples ``time``; with ``display``
    also its plot in the run table's units (:data:`~kinsim.recording.layout.DISPLAY`)."""
    if not len(time):
        return
    index = [rr.TimeColumn(TIMELINE, duration=time)]
    rec.send_columns(error_entity(name), indexes=index, columns=rr.Scalars.columns(scalars=values))
    if display:
        log_display(rec, name, time, values)


def log_display(rec: Any, name: str, time: FloatArray, values: FloatArray) -> None:
    """The plot of error ``name`` at the samples ``time``, in the run table's units
    (:data:`~kinsim.recording.layout.DISPLAY`); NaN where the verdict does not judge it."""
    if not len(time) or name not in DISPLAY:
        return
    rec.send_columns(
        DISPLAY[name].entity,
        indexes=[rr.TimeColumn(TIMELINE, duration=time)],
        columns=rr.Scalars.columns(scalars=display_values(name, values)),
    )


def log_limits(rec: Any, summary: Mapping[str, Any], t_end: float) -> None:
    """Each judged bound as a red line across its plot, from 0 to ``t_end`` [s], in the
    plot's units (the summary's ``limit_<figure>``, SI)."""
    for figure, (name, label) in LIMIT_LINES.items():
        bound = summary.get(f"limit_{figure}")
        if not isinstance(bound, int | float) or name not in DISPLAY:
            continue
        si = -bound if name == "penetration" else bound  # the clearance is stored negated
        value = float(display_values(name, np.array([si]))[0])
        entity = f"{DISPLAY[name].entity}_limit"
        rec.log(
            entity,
            rr.SeriesLines(names=[label], colors=[LIMIT_COLOR], widths=[1.0]),
            static=True,
        )
        rec.send_columns(
            entity,
            indexes=[rr.TimeColumn(TIMELINE, duration=[0.0, max(t_end, 1e-9)])],
            columns=rr.Scalars.columns(scalars=[value, value]),
        )


def log_footer(
    rec: Any,
    summary: dict[str, Any],
    events: tuple[Event, ...],
    *,
    baseline: bool = False,
    t_end: float = 0.0,
    notes: tuple[str, ...] = (),
) -> None:
    """What a recording states once its run is over: the summary and the events; in a
    full recording also the report, and the events on the plots' time axes (unreachable
    stretches from start to end, ``t_end`` [s] the run's last sample)."""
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
    if baseline:
        return
    rec.log(
        META_REPORT,
        rr.TextDocument(report_markdown(summary, notes), media_type="text/markdown"),
        static=True,
    )
    rec.log(META_VERDICT, rr.Image(banner(summary)), static=True)
    switches = [e.time for e in events if e.kind == "branch_switch"]
    if switches:
        rec.send_columns(
            f"{PLOT_EVENTS}/branch_switch",
            indexes=[rr.TimeColumn(TIMELINE, duration=switches)],
            columns=rr.Scalars.columns(scalars=np.zeros(len(switches))),
        )
    for i, (t0, t1) in enumerate(unreachable_stretches(events, t_end)):
        entity = f"{PLOT_UNREACHABLE}/{i}"
        rec.log(
            entity,
            rr.SeriesLines(
                names=["unreachable" if i == 0 else ""],
                colors=[MARKER_COLORS["unreachable"]],
                widths=[6.0],
            ),
            static=True,
        )
        rec.send_columns(
            entity,
            indexes=[rr.TimeColumn(TIMELINE, duration=[t0, t1])],
            columns=rr.Scalars.columns(scalars=np.zeros(2)),
        )


def log_overview(
    rec: Any,
    events: tuple[Event, ...],
    markers: dict[str, FloatArray],
    paths: dict[str, FloatArray],
    *,
    path_time: FloatArray | None = None,
    scale: Scale | None = None,
) -> None:
    """The 3D overview of a finished run: a marker ``(n, 3)`` for each event of a kind
    (in event order), each whole path ``(k, 3)`` as one line strip (the target dotted,
    the command a thin line, the simulated a wide pale one) and, with ``path_time``
    ``(k,)`` [s], each unreachable stretch of the target path in its marker colour."""
    scale = scale or drawing_scale(None, 0.0)
    for kind, where in markers.items():
        of_kind = [e for e in events if e.kind == kind]
        rec.log(
            f"{MARKERS}/{kind}",
            rr.Points3D(
                where,
                colors=[MARKER_COLORS[kind]],
                radii=[2.0 * scale.point],
                labels=[e.text or kind for e in of_kind],
                show_labels=False,
            ),
            static=True,
        )
    for name, xyz in paths.items():
        rec.log(f"{PATHS}/{name}", path_style(name, xyz, scale), static=True)
    target = paths.get("target")
    if target is None or path_time is None or not len(path_time):
        return
    stretches = unreachable_stretches(events, float(path_time[-1]))
    for i, (t0, t1) in enumerate(stretches):
        inside = (path_time >= t0) & (path_time <= t1)
        rec.log(
            f"{UNREACHABLE_PATHS}/{i}",
            rr.LineStrips3D(
                [target[inside]], colors=[MARKER_COLORS["unreachable"]], radii=[3.0 * scale.line]
            ),
            static=True,
        )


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


ERROR_SCALE = ((0.0, (20, 170, 70)), (0.5, (235, 200, 30)), (1.0, (230, 40, 40)))
"""The simulated path's colour by its tracking error as a share of the limit: green at 0,
yellow at half, red at the limit and beyond."""
NOT_JUDGED = (150, 150, 150)
"""Path segments the verdict does not judge (settle windows)."""


def error_colors(error: FloatArray, limit: float) -> np.ndarray:
    """``(k, 3)`` uint8: :data:`ERROR_SCALE` of ``error / limit``, grey where NaN."""
    share = np.clip(np.asarray(error, dtype=float) / limit, 0.0, 1.0)
    stops = np.array([s for s, _ in ERROR_SCALE])
    rgb = np.array([c for _, c in ERROR_SCALE], dtype=float)
    out = np.stack([np.interp(share, stops, rgb[:, i]) for i in range(3)], axis=-1)
    out[~np.isfinite(share)] = NOT_JUDGED
    return np.round(out).astype(np.uint8)


def error_key(limit: float) -> str:
    """The colour key of the error-coloured path, in words (for the report)."""
    return (
        f"3D path colour: tracking error, green at 0 mm, yellow at {limit * 500:.3f} mm, "
        f"red at the {limit * 1e3:.3f} mm limit; grey where the verdict does not judge it"
    )


def log_error_path(
    rec: Any, xyz: FloatArray, error: FloatArray, limit: float, scale: Scale
) -> bool:
    """The simulated tool path ``(k, 3)``, one segment a sample, coloured by its tracking
    error ``(k,)`` [m] against ``limit`` [m] (:func:`error_colors`, key
    :func:`error_key`); False (nothing drawn) without a path or a limit."""
    if len(xyz) < 2 or len(error) != len(xyz) or not (limit > 0.0):
        return False
    # float32, as Rerun stores points anyway.
    segments = np.stack([xyz[:-1], xyz[1:]], axis=1).astype(np.float32)
    colors = error_colors(np.fmax(error[:-1], error[1:]), limit)
    rec.log(
        f"{PATHS}/tool_error",
        # One (k - 1, 2, 3) array: Rerun converts it at once (a list of k - 1 strips is
        # converted strip by strip, ~30 us each: most of the end of a long run).
        rr.LineStrips3D(segments, colors=colors, radii=[1.5 * scale.line]),
        static=True,
    )
    return True


def log_worst(
    rec: Any, name: str, value: float, time: float, where: FloatArray, scale: Scale
) -> None:
    """The worst judged sample of error ``name`` (``value`` [SI] at ``time`` [s], the tool
    at ``where`` [m]): a marker in 3D and a point on its plot's time axis."""
    spec = DISPLAY[name]
    shown = float(display_values(name, np.array([value]))[0])
    unit = spec.name[spec.name.rfind("[") + 1 : spec.name.rfind("]")] if "[" in spec.name else ""
    text = f"worst {name}: {shown:.3f} {unit} at t = {time:.4g} s"
    rec.log(
        f"{MARKERS}/worst",
        rr.Points3D(
            [where],
            colors=[(255, 60, 60)],
            radii=[2.5 * scale.point],
            labels=[text],
            show_labels=True,
        ),
        static=True,
    )
    entity = f"{spec.entity}_worst"
    rec.log(
        entity,
        rr.SeriesPoints(names=["worst judged sample"], colors=[(255, 60, 60)], marker_sizes=[6.0]),
        static=True,
    )
    rec.send_columns(
        entity,
        indexes=[rr.TimeColumn(TIMELINE, duration=[time])],
        columns=rr.Scalars.columns(scalars=[shown]),
    )


TRAIL_COLOR = (170, 120, 230)
"""The elbow's trail: violet, apart from the tool's paths."""


def log_trail(rec: Any, body: str, xyz: FloatArray, scale: Scale) -> None:
    """The path ``(k, 3)`` [m] of a body's origin over the run, labelled with its name."""
    finite = xyz[np.isfinite(xyz).all(axis=1)]
    if len(finite) < 2:
        return
    rec.log(
        f"{PATHS}/trail_{body}",
        rr.LineStrips3D(
            [finite], colors=[TRAIL_COLOR], radii=[scale.line], labels=[f"{body} trail"]
        ),
        static=True,
    )
