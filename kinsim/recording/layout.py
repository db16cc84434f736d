"""What a person sees of a recording: the viewer layout (blueprint), its 3D camera, the
display series' units and styles, and the report shown beside the robot.

The figures kinsim reads back (``errors/*``, ``joints/*``) stay in SI units; the plots a
person reads (``plots/*``, ``motion/*``) are the same numbers in the run table's units:
position error [mm], rotation error [deg], consistency as ``log10`` of metres (Rerun 0.41
has no logarithmic axis), the tool's speed, acceleration and jerk [m/s, m/s^2, m/s^3].
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from kinsim.model.transforms import FloatArray
from kinsim.recording.entities import (
    EVENTS,
    MANIPULABILITY,
    META_REPORT,
    META_SCENARIO,
    META_VERDICT,
    MOTION,
    MOTION_KINDS,
    PLOT_CLEARANCE,
    PLOT_CONSISTENCY,
    PLOT_EVENTS,
    PLOT_JOINTS,
    PLOT_POSITION,
    PLOT_ROTATION,
    PLOT_TORQUE,
    PLOT_UNREACHABLE,
    WORLD,
)
from kinsim.recording.verdict_view import report_markdown as verdict_report

CONSISTENCY_FLOOR = 1e-18
"""[m] consistency below this (exact zeros) is plotted at ``log10`` of it."""


@dataclass(frozen=True)
class DisplaySeries:
    """How one error series is shown: its entity, legend name and conversion from SI."""

    entity: str
    name: str
    scale: float  # SI value * scale; 0 means log10 of the value in metres
    color: tuple[int, int, int]


DISPLAY: dict[str, DisplaySeries] = {
    "tracking": DisplaySeries(f"{PLOT_POSITION}/tracking", "tracking [mm]", 1e3, (40, 110, 220)),
    "task": DisplaySeries(f"{PLOT_POSITION}/task", "task [mm]", 1e3, (230, 120, 20)),
    "tracking_rot": DisplaySeries(
        f"{PLOT_ROTATION}/tracking_rot", "tracking rotation [deg]", 180.0 / math.pi, (150, 60, 200)
    ),
    "task_rot": DisplaySeries(
        f"{PLOT_ROTATION}/task_rot", "task rotation [deg]", 180.0 / math.pi, (230, 120, 20)
    ),
    "consistency": DisplaySeries(
        f"{PLOT_CONSISTENCY}/consistency", "consistency log10 [m]", 0.0, (90, 90, 90)
    ),
    # Stored as a depth [m] (positive: penetration), shown as the clearance [mm].
    "penetration": DisplaySeries(
        f"{PLOT_CLEARANCE}/clearance", "clearance [mm]", -1e3, (30, 150, 90)
    ),
    "torque_ratio": DisplaySeries(
        f"{PLOT_TORQUE}/torque_ratio", "largest torque / motor limit", 1.0, (190, 110, 30)
    ),
}
"""The display series of each error name (``errors/<name>`` in SI stays the reference)."""


POSITION_TITLE = "position error [mm]: tracking blue, task orange, limit red"
ROTATION_TITLE = "rotation error [deg]: tracking purple, task orange, limit red"
CLEARANCE_TITLE = "clearance [mm]: green, limit red"
TORQUE_TITLE = "largest torque / motor limit: amber, limit red"
CONSISTENCY_TITLE = "consistency log10 [m], limit red"
LIMIT_COLOR = (230, 40, 40)
"""The colour of every bound drawn on a plot."""
LIMIT_LINES: dict[str, tuple[str, str]] = {
    "max_tracking": ("tracking", "tracking limit [mm]"),
    "max_task": ("task", "task limit [mm]"),
    "max_tracking_rot": ("tracking_rot", "rotation limit [deg]"),
    "max_task_rot": ("task_rot", "task rotation limit [deg]"),
    "max_consistency": ("consistency", "consistency limit"),
    "min_clearance": ("penetration", "clearance limit [mm]"),
    "max_torque_ratio": ("torque_ratio", "motor limit"),
}
"""Summary figure -> (the display series whose plot shows its bound, the line's name)."""


def display_values(name: str, values: FloatArray) -> FloatArray:
    """``values`` [SI] of error ``name`` in the units its plot shows."""
    spec = DISPLAY[name]
    if spec.scale:
        return np.asarray(values, dtype=float) * spec.scale
    with np.errstate(invalid="ignore"):
        return np.log10(np.maximum(np.asarray(values, dtype=float), CONSISTENCY_FLOOR))


MOTION_UNITS = {"speed": "m/s", "acc": "m/s²", "jerk": "m/s³"}
MOTION_TITLES = {"speed": "tool speed", "acc": "tool acceleration", "jerk": "tool jerk"}

PATH_COLORS = {"target": (220, 40, 40), "tool_cmd": (30, 100, 230), "tool_sim": (20, 170, 70)}
"""Target red (dots), commanded blue (wide dashes), simulated green (thin solid line)."""
MARKER_COLORS = {"branch_switch": (255, 150, 0), "unreachable": (200, 0, 60)}

_JOINT_PALETTE = (
    (31, 119, 180),
    (255, 127, 14),
    (44, 160, 44),
    (214, 39, 40),
    (148, 103, 189),
    (140, 86, 75),
    (227, 119, 194),
    (127, 127, 127),
    (188, 189, 34),
    (23, 190, 207),
)


def joint_colors(n: int, alpha: int = 255) -> list[tuple[int, int, int, int]]:
    """One colour per joint, the same in the command and the simulated series."""
    return [(*_JOINT_PALETTE[j % len(_JOINT_PALETTE)], alpha) for j in range(n)]


def joint_unit(prismatic: bool | None) -> str:
    """The unit of a joint's series: [rad], [m], or [rad | m] when not known."""
    return "[rad | m]" if prismatic is None else ("[m]" if prismatic else "[rad]")


@dataclass(frozen=True)
class Scale:
    """Drawing sizes of a mechanism, from its reach and geometry.

    Attributes:
        axes: Length of each DH frame's axes [m], longer than the joint geometry's radius.
        point: Radius of the moving points and markers [m], larger than the joint geometry.
        line: Radius of the commanded path's line [m].
    """

    axes: float
    point: float
    line: float


def drawing_scale(reach: float | None, joint_radius: float) -> Scale:
    """Sizes for a mechanism of ``reach`` [m] (None: unknown) whose largest joint geom has
    radius ``joint_radius`` [m]."""
    length = max(reach or 0.0, 4 * joint_radius, 0.2)
    axes = max(0.15 * length, 2.2 * joint_radius, 0.05)
    return Scale(axes=axes, point=max(0.012 * length, 0.004), line=max(0.003 * length, 0.001))


@dataclass(frozen=True)
class Camera:
    """An orbital 3D eye: where it is and what it looks at [m, world frame], z up."""

    position: tuple[float, float, float]
    look_target: tuple[float, float, float]


_VIEW_DIRECTION = np.array([1.0, -1.35, 0.75]) / np.linalg.norm([1.0, -1.35, 0.75])


HALF_FIELD_OF_VIEW = math.radians(25.0)
"""Half the vertical field of view the camera fits a box in (the viewer's is 27.5 deg)."""
VIEW_ASPECT = 1.3
"""Width over height the box is fitted to (the layout's 3D view is about 1.4)."""


def frame_camera(lo: Sequence[float], hi: Sequence[float]) -> Camera:
    """A camera that shows the box ``lo .. hi`` [m] whole: looking at its centre from the
    front right, above, at the least distance at which every corner lies within
    :data:`HALF_FIELD_OF_VIEW` of the line of sight vertically and within a view
    :data:`VIEW_ASPECT` times as wide horizontally."""
    lo_a, hi_a = np.asarray(lo, dtype=float), np.asarray(hi, dtype=float)
    centre = (lo_a + hi_a) / 2
    half = np.maximum((hi_a - lo_a) / 2, 0.1)  # at least a 0.2 m box: never a speck
    signs = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)])
    corners = signs * half
    sight = -_VIEW_DIRECTION  # from the eye towards the centre
    right = np.cross(sight, (0.0, 0.0, 1.0))
    right /= np.linalg.norm(right)
    up = np.cross(right, sight)
    along = corners @ sight
    tan_v = math.tan(HALF_FIELD_OF_VIEW)
    need = np.maximum(np.abs(corners @ up) / tan_v, np.abs(corners @ right) / (VIEW_ASPECT * tan_v))
    distance = float(np.max(need - along))
    eye = centre + distance * _VIEW_DIRECTION
    return Camera(
        position=(float(eye[0]), float(eye[1]), float(eye[2])),
        look_target=(float(centre[0]), float(centre[1]), float(centre[2])),
    )


def scene_camera(
    lo: FloatArray,
    hi: FloatArray,
    paths: dict[str, FloatArray],
    margin: float,
    points: FloatArray | None = None,
) -> Camera:
    """The camera framing the bodies' origins (box ``lo .. hi``, or the origins
    themselves, ``points`` ``(k, 3)``, where given: a tighter fit), every path, and
    ``margin`` [m] of geometry around them."""
    pts = [np.asarray(p, dtype=float) for p in paths.values() if len(p)]
    if points is not None and len(points):
        pts.append(np.asarray(points, dtype=float))
    else:
        pts += [np.asarray(lo, dtype=float)[None], np.asarray(hi, dtype=float)[None]]
    allp = np.concatenate(pts) if pts else np.zeros((0, 3))
    allp = allp[np.isfinite(allp).all(axis=1)]
    if not len(allp):
        return frame_camera((-0.5, -0.5, 0.0), (0.5, 0.5, 1.0))
    if points is None:
        return frame_camera(allp.min(axis=0) - margin, allp.max(axis=0) + margin)
    return frame_points(allp, margin)


def frame_points(points: FloatArray, margin: float) -> Camera:
    """A camera that shows every point ``(k, 3)`` [m] and ``margin`` around it, looking
    from the front right and above (as :func:`frame_camera`) at the points' box centre,
    at the least distance at which each lies within :data:`HALF_FIELD_OF_VIEW` of the
    line of sight vertically (:data:`VIEW_ASPECT` times that horizontally): the arm, not
    its bounding box's empty corners, fills the view."""
    lo, hi = points.min(axis=0), points.max(axis=0)
    centre = (lo + hi) / 2
    rel = points - centre
    sight = -_VIEW_DIRECTION
    right = np.cross(sight, (0.0, 0.0, 1.0))
    right /= np.linalg.norm(right)
    up = np.cross(right, sight)
    tan_v = math.tan(HALF_FIELD_OF_VIEW)
    half = max(0.1, margin)  # never a speck: at least a 0.2 m view
    need = np.maximum(
        (np.abs(rel @ up) + margin) / tan_v,
        (np.abs(rel @ right) + margin) / (VIEW_ASPECT * tan_v),
    )
    distance = float(max(np.max(need - rel @ sight), half / tan_v)) + margin
    eye = centre + distance * _VIEW_DIRECTION
    return Camera(
        position=(float(eye[0]), float(eye[1]), float(eye[2])),
        look_target=(float(centre[0]), float(centre[1]), float(centre[2])),
    )


def unreachable_stretches(events: Sequence[Any], t_end: float) -> list[tuple[float, float]]:
    """``(start, end)`` [s] of each unreachable stretch: the run's unreachable events
    alternate between a stretch's start and its end ("reachable again"); a stretch still
    open at the end of the run ends at ``t_end``."""
    times = [float(e.time) for e in events if e.kind == "unreachable"]
    starts, ends = times[0::2], times[1::2]
    return [(t0, ends[i] if i < len(ends) else t_end) for i, t0 in enumerate(starts)]


def floor_height(geoms: Sequence[Any]) -> float | None:
    """The height [m] of the model's floor (the world plane named ``floor``), if any."""
    for g in geoms:
        if g.kind == "plane" and g.name == "floor" and not g.body:
            return float(g.pos[2])
    return None


def default_blueprint(
    baseline: bool = False,
    camera: Camera | None = None,
    motion: bool = True,
    floor: float | None = None,
    rotation: bool = True,
    ranges: Mapping[str, tuple[float, float]] | None = None,
    world: bool = True,
    joint_units: tuple[str, ...] = (),
) -> Any:
    """The layout: the 3D robot with the verdict, the report and the scenario below it;
    beside them the joints, position and rotation error (``rotation``: where the mechanism
    has an orientation), clearance and torque (``world``: where they are judged),
    consistency and manipulability, the tool's
    motion (``motion``) and the event log; the 3D view's grid lies on the ``floor`` (its
    height [m]; the viewer's default is z = 0, the shoulder of an arm on a pedestal).
    ``ranges`` fixes a plot's y range by its entity (:func:`plot_ranges`), so that noise
    never fills a plot. A baseline shows its SI series only."""
    if baseline:
        return rrb.Blueprint(
            rrb.Vertical(
                rrb.TimeSeriesView(origin="joints", name="joints [rad | m]"),
                rrb.TimeSeriesView(origin="errors", name="errors [m | rad]"),
                rrb.TimeSeriesView(origin="singularity", name="manipulability"),
                rrb.TextLogView(origin=EVENTS, name="events"),
            ),
            collapse_panels=True,
        )
    ranges = ranges or {}
    marks = [f"+ /{PLOT_EVENTS}/**", f"+ /{PLOT_UNREACHABLE}/**"]
    eye = (
        None
        if camera is None
        else rrb.EyeControls3D(
            position=camera.position, look_target=camera.look_target, eye_up=(0.0, 0.0, 1.0)
        )
    )
    grid = (
        None
        if floor is None
        else rrb.LineGrid3D(plane=rr.components.Plane3D.XY.with_distance(floor))
    )

    def plot(origin: str, name: str, legend: bool = False, **more: Any) -> Any:
        # A small plot names its series in its title (legend off: it would sit on the data).
        span = ranges.get(origin)
        axis = None if span is None else rrb.ScalarAxis(range=span, zoom_lock=False)
        corner = rrb.PlotLegend(rrb.Corner2D.LeftTop, visible=legend)
        return rrb.TimeSeriesView(origin=origin, name=name, axis_y=axis, plot_legend=corner, **more)

    robot = rrb.Spatial3DView(origin=WORLD, name="robot", eye_controls=eye, line_grid=grid)
    texts = rrb.Horizontal(
        rrb.Vertical(
            rrb.Spatial2DView(origin=META_VERDICT, name="verdict"),
            rrb.TextDocumentView(origin=META_REPORT, name="why, and every figure"),
            row_shares=[1, 5],
        ),
        rrb.TextDocumentView(origin=META_SCENARIO, name="scenario"),
        column_shares=[3, 2],
    )
    error_views = [plot(PLOT_POSITION, POSITION_TITLE, contents=["$origin/**", *marks])]
    if rotation:
        error_views.append(plot(PLOT_ROTATION, ROTATION_TITLE, contents=["$origin/**", *marks]))
    errors = rrb.Horizontal(*error_views)
    physical = rrb.Horizontal(
        plot(PLOT_CLEARANCE, CLEARANCE_TITLE), plot(PLOT_TORQUE, TORQUE_TITLE)
    )
    quality = rrb.Horizontal(
        plot(PLOT_CONSISTENCY, CONSISTENCY_TITLE),
        plot(MANIPULABILITY, "manipulability"),
    )
    if joint_units:
        # One unit per axis: an arm with revolute and prismatic joints gets one plot each.
        joints: Any = rrb.Horizontal(
            *(
                plot(PLOT_JOINTS[u], f"joints [{u}]: command thin, simulated wide", legend=True)
                for u in joint_units
            )
        )
    else:
        joints = plot("joints", "joints: command thin, simulated wide", legend=True)
    plots: list[Any] = [joints, errors]
    shares = [3.0, 2.0]
    if world:
        plots.append(physical)
        shares.append(2.0)
    plots.append(quality)
    shares.append(2.0)
    if motion:
        plots.append(
            rrb.Tabs(
                *(
                    plot(f"{MOTION}/{k}", f"{MOTION_TITLES[k]} [{MOTION_UNITS[k]}]", legend=True)
                    for k in MOTION_KINDS
                )
            )
        )
        shares.append(2.0)
    plots.append(rrb.TextLogView(origin=EVENTS, name="events"))
    shares.append(1.5)
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Vertical(robot, texts, row_shares=[5, 4]),
            rrb.Vertical(*plots, row_shares=shares),
            column_shares=[1, 1],
        ),
        collapse_panels=True,
    )


MOTION_FLOORS = {"speed": 0.01, "acc": 0.1, "jerk": 10.0}
"""The least top of a tool-motion plot [m/s, m/s^2, m/s^3]: a held tool's drift of a few
tenths of a millimetre a second stays at the bottom of its plot."""


def plot_ranges(summary: Mapping[str, Any]) -> dict[str, tuple[float, float]]:
    """Fixed y ranges of the plots whose auto-scale would blow noise up or hide a bound:
    consistency from its floor to above its limit; position and rotation error and the
    torque from 0 to above their worst or their limit; the tool's speed, acceleration and
    jerk from 0 to their peak (at least :data:`MOTION_FLOORS`)."""
    out: dict[str, tuple[float, float]] = {}
    limit = summary.get("limit_max_consistency")
    if isinstance(limit, int | float) and limit > 0:
        out[PLOT_CONSISTENCY] = (math.log10(CONSISTENCY_FLOOR) + 1.0, math.log10(limit) + 1.0)

    def top(*keys: str) -> float:
        values = [summary.get(k) for k in keys]
        finite = [float(v) for v in values if isinstance(v, int | float) and math.isfinite(v)]
        return max(finite, default=0.0)

    # The error plots up to their worst or the limit that judges them, whichever is
    # higher: the data against its own bound (a looser task bound stays above the view).
    position = top("limit_max_tracking", "max_tracking", "max_task")
    if position > 0:
        out[PLOT_POSITION] = (0.0, 1.25e3 * position)
    rotation = top("limit_max_tracking_rot", "max_tracking_rot", "max_task_rot")
    if rotation > 0:
        out[PLOT_ROTATION] = (0.0, 1.25 * math.degrees(rotation))
    torque = top("limit_max_torque_ratio", "max_torque_ratio")
    if torque > 0:
        out[PLOT_TORQUE] = (0.0, 1.25 * torque)
    for kind, least in MOTION_FLOORS.items():
        peaks = [summary.get(f"max_tool_{kind}_{s}") for s in ("cmd", "sim")]
        finite = [float(p) for p in peaks if isinstance(p, int | float) and math.isfinite(p)]
        if finite:
            out[f"{MOTION}/{kind}"] = (0.0, 1.1 * max(least, *finite))
    return out


_FIGURES: dict[str, tuple[float, str, str]] = {
    "max_consistency": (1.0, "m", ".2e"),
    "max_tracking": (1e3, "mm", ".3f"),
    "rms_tracking": (1e3, "mm", ".3f"),
    "max_tracking_rot": (180.0 / math.pi, "deg", ".4f"),
    "rms_tracking_rot": (180.0 / math.pi, "deg", ".4f"),
    "max_task": (1e3, "mm", ".3f"),
    "max_task_rot": (180.0 / math.pi, "deg", ".4f"),
    "min_clearance": (1e3, "mm", ".1f"),
    "max_torque_ratio": (1.0, "x limit", ".3f"),
    "max_tool_speed_cmd": (1.0, "m/s", ".4g"),
    "max_tool_acc_cmd": (1.0, "m/s²", ".4g"),
    "max_tool_jerk_cmd": (1.0, "m/s³", ".4g"),
    "max_tool_speed_sim": (1.0, "m/s", ".4g"),
    "max_tool_acc_sim": (1.0, "m/s²", ".4g"),
    "max_tool_jerk_sim": (1.0, "m/s³", ".4g"),
}
"""Summary figures stored in SI, shown in the run table's units: scale, unit, format."""


def summary_figures(summary: Mapping[str, Any]) -> list[tuple[str, str]]:
    """Every summary entry as ``(name with unit, value text)``: lengths in mm, angles in
    deg, as the run table prints them (the stored summary is SI)."""
    out = []
    for key, value in summary.items():
        spec = _FIGURES.get(key)
        if spec is None or isinstance(value, bool) or not isinstance(value, int | float):
            out.append((key, str(value)))
            continue
        scale, unit, fmt = spec
        out.append((f"{key} [{unit}]", "-" if math.isnan(value) else f"{value * scale:{fmt}}"))
    return out


def report_markdown(summary: Mapping[str, Any], notes: Sequence[str] = ()) -> str:
    """The verdict at a glance, the reasons, each judged figure beside its bound, then the
    other figures in the run table's units, as Markdown
    (:func:`kinsim.recording.verdict_view.report_markdown`)."""
    judged = {k for k in summary if f"limit_{k}" in summary}
    skip = {"scenario", "robot", "verdict", "expected", "reasons", *judged}
    rest = [
        (name, text)
        for (name, text), key in zip(summary_figures(summary), summary, strict=True)
        if key not in skip and not key.startswith("limit_") and text
    ]
    report = verdict_report(summary, rest)
    return report + "".join(f"\n\n{n}" for n in notes)
