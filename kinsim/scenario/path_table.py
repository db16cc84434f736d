"""The ``[path]`` table of a scenario file: which path, with which parameters.

What a mechanism accepts comes from the mechanism: its task decides the path kinds (a
tool pose: joint, line, circle, poses, branch_tour; a point or a body in a plane:
lissajous), its configuration the joint waypoints, its IK whether a branch tour exists.
Every number is finite and inside its documented range (:mod:`kinsim.model.bounds`).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from kinsim.model.bounds import MAX_DURATION, MAX_FREQUENCY, MAX_TURNS, MAX_WAYPOINTS
from kinsim.model.catalog import builtin_linkage_names
from kinsim.model.mechanism import Task
from kinsim.model.transforms import pose_from_xyz_rpy
from kinsim.scenario.context import Context, as_tuple
from kinsim.scenario.redundancy_table import parse_self_motion
from kinsim.scenario.spec import PATH_KINDS, PathSpec
from kinsim.scenario.trajectory import TimeScaling

_PATH_KEYS: dict[str, tuple[tuple[str, ...], tuple[str, ...]]] = {
    "joint": (("waypoints",), ()),
    "line": (("start", "end"), ()),
    "circle": (("center", "radius", "rpy"), ("normal", "turns", "start_angle")),
    "poses": (("waypoints",), ()),
    "branch_tour": (("pose",), ()),
    "lissajous": (("center", "amplitude", "frequency"), ("phase",)),
    "self_motion": (("pose", "range"), ()),
}
_PATH_COMMON = ("time_scaling", "orientation")
# The path kinds of each task, and how the message names a mechanism of that task.
_TASK_PATHS = {
    Task.POSE: (
        ("joint", "line", "circle", "poses", "branch_tour", "self_motion"),
        "a serial robot",
    ),
    Task.POINT: (("lissajous",), "a linkage robot"),
    Task.PLANAR_POSE: (("lissajous",), "a linkage robot"),
}
_LISSAJOUS_CENTER = {2: "[x, y] (five-bar end point)", 3: "[x, y, phi] (body)"}


def parse_path(ctx: Context, p: dict[str, Any]) -> PathSpec:
    """``[path]``: the kind of path and its parameters."""
    f = ctx.f
    if "kind" not in p:
        raise f.fail("path.kind", "missing; this key is required")
    kind = f.string(p["kind"], "path.kind", PATH_KINDS)
    required, optional = _PATH_KEYS[kind]
    f.keys(p, "path", ("kind", "duration", *required), (*_PATH_COMMON, *optional))
    task = ctx.mechanism.task
    kinds, who = _TASK_PATHS[task]
    if kind not in kinds:
        if task is Task.POSE:
            linkages = ", ".join(builtin_linkage_names())
            reason = (
                f"kind = {kind!r} is for linkages ({linkages}); {who} takes "
                f"{', '.join(kinds[:-1])} or {kinds[-1]}"
            )
        else:
            reason = f"{who} takes kind = {kinds[0]!r}"
        raise f.fail("path.kind", reason)
    spec: dict[str, Any] = {
        "kind": kind,
        "duration": f.number(
            p["duration"], "path.duration", positive=True, within=(0.0, MAX_DURATION)
        ),
        "time_scaling": TimeScaling(
            f.string(
                p.get("time_scaling", "quintic"),
                "path.time_scaling",
                [s.value for s in TimeScaling],
            )
        ),
        "orientation": f.string(
            p.get("orientation", "fixed"), "path.orientation", ["fixed", "interpolate"]
        ),
    }
    spec.update(_PATH_PARSERS[kind](ctx, p))
    return PathSpec(**spec)


def _waypoint_rows(ctx: Context, value: Any, at: str) -> list[Any]:
    if not isinstance(value, list) or len(value) < 2:
        raise ctx.f.fail(at, "expected at least 2 joint waypoints")
    if len(value) > MAX_WAYPOINTS:
        raise ctx.f.fail(at, f"expected at most {MAX_WAYPOINTS} waypoints, got {len(value)}")
    return value


def _joint(ctx: Context, p: dict[str, Any]) -> dict[str, Any]:
    rows = _waypoint_rows(ctx, p["waypoints"], "path.waypoints")
    return {"waypoints": tuple(ctx.config(r, f"path.waypoints[{i}]") for i, r in enumerate(rows))}


def _line(ctx: Context, p: dict[str, Any]) -> dict[str, Any]:
    start = ctx.pose(p["start"], "path.start")
    end = ctx.pose(p["end"], "path.end", need_rpy=False)
    if "rpy" not in p["end"]:
        # Without an end orientation the line keeps the start orientation.
        m = np.asarray(end, dtype=float)
        m[:3, :3] = np.asarray(start, dtype=float)[:3, :3]
        end = as_tuple(m)
    return {"poses": (start, end)}


def _poses(ctx: Context, p: dict[str, Any]) -> dict[str, Any]:
    rows = ctx.f.tables(p["waypoints"], "path.waypoints", min_len=2)
    if len(rows) > MAX_WAYPOINTS:
        raise ctx.f.fail(
            "path.waypoints", f"expected at most {MAX_WAYPOINTS} waypoints, got {len(rows)}"
        )
    return {"poses": tuple(ctx.pose(r, f"path.waypoints[{i}]") for i, r in enumerate(rows))}


def _branch_tour(ctx: Context, p: dict[str, Any]) -> dict[str, Any]:
    pose = ctx.pose(p["pose"], "path.pose")
    mech = ctx.mechanism
    # One IK call: refused here rather than in the runner, after other files have run.
    q, _ = mech.every_solution(np.asarray(pose, dtype=float), mech.home_config())
    if not len(q):
        raise ctx.f.fail("path.pose", "no IK solution within the joint limits")
    return {"poses": (pose,), "branches": len(q)}


def _circle(ctx: Context, p: dict[str, Any]) -> dict[str, Any]:
    f = ctx.f
    normal = f.vector(p.get("normal", [0.0, 0.0, 1.0]), "path.normal", 3)
    if not 1e-9 <= math.hypot(*normal) <= 1e9:
        raise f.fail("path.normal", "expected a non-zero vector")
    rpy = f.angles(p["rpy"], "path.rpy", 3)
    return {
        "center": tuple(f.lengths(p["center"], "path.center", 3)),
        "radius": f.length(p["radius"], "path.radius", positive=True),
        "normal": tuple(normal),
        "poses": (as_tuple(pose_from_xyz_rpy([0.0, 0.0, 0.0], rpy)),),
        "turns": f.number(p.get("turns", 1.0), "path.turns", positive=True, within=(0, MAX_TURNS)),
        "start_angle": f.angle(p.get("start_angle", 0.0), "path.start_angle"),
    }


def _lissajous(ctx: Context, p: dict[str, Any]) -> dict[str, Any]:
    f = ctx.f
    center = f.vector(p["center"], "path.center")
    want = ctx.mechanism.task.dimension
    if len(center) not in _LISSAJOUS_CENTER:
        raise f.fail("path.center", f"expected {' or '.join(_LISSAJOUS_CENTER.values())}")
    if len(center) != want:
        raise f.fail(
            "path.center",
            f"expected {_LISSAJOUS_CENTER[want]} for {ctx.mechanism.name}, "
            f"got {len(center)} numbers",
        )

    def point(key: str, value: Any) -> tuple[float, ...]:
        values = f.vector(value, f"path.{key}", want)
        out = [f.length(v, f"path.{key}[{i}]") for i, v in enumerate(values[:2])]
        out += [f.angle(v, f"path.{key}[2]") for v in values[2:]]
        return tuple(out)

    freq = f.vector(p["frequency"], "path.frequency", want)
    return {
        "center": point("center", p["center"]),
        "amplitude": point("amplitude", p["amplitude"]),
        "frequency": tuple(
            f.number(v, f"path.frequency[{i}]", within=(0.0, MAX_FREQUENCY))
            for i, v in enumerate(freq)
        ),
        "phase": tuple(f.angles(p.get("phase", [0.0] * want), "path.phase", want)),
    }


_PATH_PARSERS = {
    "joint": _joint,
    "line": _line,
    "poses": _poses,
    "branch_tour": _branch_tour,
    "circle": _circle,
    "lissajous": _lissajous,
    "self_motion": parse_self_motion,
}
