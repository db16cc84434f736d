"""One parser per table of a scenario file, and the checks that span tables.

Each parser takes the :class:`Context` of the file (its units, its mechanism) and one
TOML table, and returns that table's validated, SI-unit part of the
:class:`~kinsim.scenario.spec.Scenario`. What a mechanism accepts comes from the
mechanism itself: its task (which path kinds), its branch labels (``policy = "branch"``),
its configuration (``q_start``).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from kinsim.errors import KinsimError, ScenarioError
from kinsim.ik.robot import load_mechanism
from kinsim.model.catalog import builtin_linkage_names, builtin_models, builtin_robot_names
from kinsim.model.fields import Fields
from kinsim.model.mechanism import Mechanism, Task
from kinsim.model.transforms import pose_from_xyz_rpy
from kinsim.physics.settings import (
    INTEGRATORS,
    OBSTACLE_KINDS,
    Obstacle,
    SimSettings,
    default_settings,
)
from kinsim.scenario.spec import (
    EXPECTATIONS,
    IK_POLICIES,
    MAX_SAMPLES,
    PATH_KINDS,
    PathSpec,
    Scenario,
    Tolerances,
)
from kinsim.scenario.trajectory import TimeScaling

_TOP_REQ = ("robot", "angle_unit", "length_unit", "path")
_TOP_OPT = ("name", "description", "expect", "ik", "sim", "tolerances", "obstacles")
_PATH_KEYS: dict[str, tuple[tuple[str, ...], tuple[str, ...]]] = {
    "joint": (("waypoints",), ()),
    "line": (("start", "end"), ()),
    "circle": (("center", "radius", "rpy"), ("normal", "turns", "start_angle")),
    "poses": (("waypoints",), ()),
    "branch_tour": (("pose",), ()),
    "lissajous": (("center", "amplitude", "frequency"), ("phase",)),
}
_PATH_COMMON = ("time_scaling", "orientation")
# The path kinds of each task, and how the message names a mechanism of that task.
_TASK_PATHS = {
    Task.POSE: (("joint", "line", "circle", "poses", "branch_tour"), "a serial robot"),
    Task.POINT: (("lissajous",), "a linkage robot"),
    Task.PLANAR_POSE: (("lissajous",), "a linkage robot"),
}
_LISSAJOUS_CENTER = {2: "[x, y] (five-bar end point)", 3: "[x, y, phi] (body)"}

Pose = tuple[tuple[float, ...], ...]


@dataclass(frozen=True)
class Context:
    """What every table parser of one file needs.

    Attributes:
        f: The field reader of the file.
        angle: Factor from the file's angle unit to rad.
        length: Factor from the file's length unit to m.
        mechanism: The mechanism the scenario moves.
    """

    f: Fields
    angle: float
    length: float
    mechanism: Mechanism

    def config(self, value: Any, at: str) -> tuple[float, ...]:
        """A configuration (joint vector) in SI units."""
        prismatic = self.mechanism.config_prismatic
        vec = self.f.vector(value, at, len(prismatic))
        return tuple(
            v * (self.length if p else self.angle) for v, p in zip(vec, prismatic, strict=True)
        )

    def pose(self, value: Any, at: str, need_rpy: bool = True) -> Pose:
        """A ``{xyz, rpy}`` table as a 4x4 pose."""
        f = self.f
        t = f.table(value, at)
        f.keys(t, at, ("xyz", "rpy") if need_rpy else ("xyz",), () if need_rpy else ("rpy",))
        xyz = [v * self.length for v in f.vector(t["xyz"], f"{at}.xyz", 3)]
        rpy = [v * self.angle for v in f.vector(t.get("rpy", [0.0, 0.0, 0.0]), f"{at}.rpy", 3)]
        return _as_tuple(pose_from_xyz_rpy(xyz, rpy))


def parse_tables(data: dict[str, Any], path: Path, source: str = "") -> Scenario:
    """Validate parsed TOML of a scenario file into a :class:`Scenario`."""
    f = Fields(path, ScenarioError)
    f.keys(data, "", _TOP_REQ, _TOP_OPT)
    angle, length = f.units(data)
    name = f.string(data.get("name", path.stem), "name")
    if not name or any(c in name for c in "/\\ "):
        raise f.fail("name", f"expected a non-empty name without spaces or slashes, got {name!r}")
    robot_ref, mechanism = parse_robot(f, f.string(data["robot"], "robot"), path)
    ctx = Context(f, angle, length, mechanism)
    motion = parse_path(ctx, f.table(data["path"], "path"))
    expect = f.string(data.get("expect", "pass"), "expect", EXPECTATIONS)
    policy, branch, q_start = parse_ik(ctx, f.table(data.get("ik", {}), "ik"))
    sim = parse_sim(ctx, f.table(data.get("sim", {}), "sim"))
    if motion.duration / sim.timestep > MAX_SAMPLES:
        raise f.fail(
            "path.duration",
            f"expected at most {MAX_SAMPLES:,} samples of {sim.timestep:g} s "
            f"({MAX_SAMPLES * sim.timestep:g} s), got {motion.duration:g} s",
        )
    tol_table = f.table(data.get("tolerances", {}), "tolerances")
    tolerances = parse_tolerances(ctx, tol_table)
    if "settle" in tol_table and tolerances.settle >= motion.duration:
        # Every sample would be excluded and the tracking verdict would pass unjudged.
        raise f.fail(
            "tolerances.settle",
            f"expected less than path.duration ({motion.duration:g} s), "
            f"got {tolerances.settle:g} s",
        )
    obstacles = parse_obstacles(ctx, data["obstacles"]) if "obstacles" in data else ()
    if policy == "collision_free" and not obstacles:
        raise f.fail("ik.policy", "collision_free needs at least one [[obstacles]] entry")
    return Scenario(
        name=name,
        path=path,
        source=source,
        robot=robot_ref,
        motion=motion,
        mechanism=mechanism,
        description=f.string(data.get("description", ""), "description"),
        expect=expect,
        ik_policy=policy,
        ik_branch=branch,
        q_start=q_start,
        sim=sim,
        tolerances=tolerances,
        obstacles=obstacles,
    )


def parse_robot(f: Fields, name: str, path: Path) -> tuple[str, Mechanism]:
    """``robot``: a built-in model name, or a model file path relative to the scenario."""
    ref = name
    if name not in builtin_models():
        candidate = Path(name) if Path(name).is_absolute() else path.parent / name
        try:
            is_file = candidate.is_file()
        except OSError:  # e.g. a name too long for the file system
            is_file = False
        if not is_file:
            known = ", ".join(builtin_robot_names() + builtin_linkage_names())
            raise f.fail(
                "robot", f"expected a built-in robot ({known}) or a model file path, got {name!r}"
            )
        ref = str(candidate)
    try:
        return ref, load_mechanism(ref)
    except KinsimError as exc:
        raise f.fail("robot", f"the model does not load: {exc}") from None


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
        "duration": f.number(p["duration"], "path.duration", positive=True),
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


def _joint(ctx: Context, p: dict[str, Any]) -> dict[str, Any]:
    rows = p["waypoints"]
    if not isinstance(rows, list) or len(rows) < 2:
        raise ctx.f.fail("path.waypoints", "expected at least 2 joint waypoints")
    return {"waypoints": tuple(ctx.config(r, f"path.waypoints[{i}]") for i, r in enumerate(rows))}


def _line(ctx: Context, p: dict[str, Any]) -> dict[str, Any]:
    start = ctx.pose(p["start"], "path.start")
    end = ctx.pose(p["end"], "path.end", need_rpy=False)
    if "rpy" not in p["end"]:
        # Without an end orientation the line keeps the start orientation.
        m = np.asarray(end, dtype=float)
        m[:3, :3] = np.asarray(start, dtype=float)[:3, :3]
        end = _as_tuple(m)
    return {"poses": (start, end)}


def _poses(ctx: Context, p: dict[str, Any]) -> dict[str, Any]:
    rows = ctx.f.tables(p["waypoints"], "path.waypoints", min_len=2)
    return {"poses": tuple(ctx.pose(r, f"path.waypoints[{i}]") for i, r in enumerate(rows))}


def _branch_tour(ctx: Context, p: dict[str, Any]) -> dict[str, Any]:
    pose = ctx.pose(p["pose"], "path.pose")
    mech = ctx.mechanism
    # One IK call: refused here rather than in the runner, after other files have run.
    # Absurd but finite positions (1e300 m) overflow inside IK: that is "no solution".
    with np.errstate(all="ignore"):
        q, _ = mech.every_solution(np.asarray(pose, dtype=float), mech.home_config())
    if not len(q):
        raise ctx.f.fail("path.pose", "no IK solution within the joint limits")
    return {"poses": (pose,)}


def _circle(ctx: Context, p: dict[str, Any]) -> dict[str, Any]:
    f, length = ctx.f, ctx.length
    normal = f.vector(p.get("normal", [0.0, 0.0, 1.0]), "path.normal", 3)
    if math.hypot(*normal) < 1e-9:
        raise f.fail("path.normal", "expected a non-zero vector")
    rpy = [v * ctx.angle for v in f.vector(p["rpy"], "path.rpy", 3)]
    return {
        "center": tuple(v * length for v in f.vector(p["center"], "path.center", 3)),
        "radius": f.number(p["radius"], "path.radius", positive=True) * length,
        "normal": tuple(normal),
        "poses": (_as_tuple(pose_from_xyz_rpy([0.0, 0.0, 0.0], rpy)),),
        "turns": f.number(p.get("turns", 1.0), "path.turns", positive=True),
        "start_angle": f.number(p.get("start_angle", 0.0), "path.start_angle") * ctx.angle,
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
    scale = [ctx.length, ctx.length, ctx.angle][:want]

    def scaled(key: str, default: list[float] | None = None) -> tuple[float, ...]:
        values = f.vector(p.get(key, default), f"path.{key}", want)
        return tuple(v * s for v, s in zip(values, scale, strict=True))

    return {
        "center": tuple(v * s for v, s in zip(center, scale, strict=True)),
        "amplitude": scaled("amplitude"),
        "frequency": tuple(f.vector(p["frequency"], "path.frequency", want)),
        "phase": tuple(
            v * ctx.angle for v in f.vector(p.get("phase", [0.0] * want), "path.phase", want)
        ),
    }


_PATH_PARSERS = {
    "joint": _joint,
    "line": _line,
    "poses": _poses,
    "branch_tour": _branch_tour,
    "circle": _circle,
    "lissajous": _lissajous,
}


def parse_ik(ctx: Context, ik: dict[str, Any]) -> tuple[str, str, tuple[float, ...] | None]:
    """``[ik]``: the policy, the branch it holds, the start configuration."""
    f, mech = ctx.f, ctx.mechanism
    f.keys(ik, "ik", (), ("policy", "branch", "q_start"))
    policy = f.string(ik.get("policy", "continuous"), "ik.policy", IK_POLICIES)
    branch = ""
    if policy == "branch":
        if "branch" not in ik:
            raise f.fail("ik.branch", "missing; policy = 'branch' needs the branch label to follow")
        branch = f.string(ik["branch"], "ik.branch")
        labels = mech.branch_labels
        if branch not in labels:
            raise f.fail(
                "ik.branch",
                f"expected one of the robot's IK branches ({', '.join(labels)}), got {branch!r}"
                if labels
                else "policy = 'branch' needs a robot with a closed-form IK; this one is "
                "solved numerically (one branch)",
            )
    elif "branch" in ik:
        raise f.fail("ik.branch", "only allowed with policy = 'branch'")
    if policy == "collision_free" and mech.task is not Task.POSE:
        raise f.fail("ik.policy", "collision_free needs a serial robot (collision geometry)")
    q_start = None
    if "q_start" in ik:
        if mech.task is not Task.POSE:
            raise f.fail("ik.q_start", "not used by linkage scenarios; remove it")
        q_start = ctx.config(ik["q_start"], "ik.q_start")
    return policy, branch, q_start


def parse_sim(ctx: Context, table: dict[str, Any]) -> SimSettings:
    """``[sim]``: physics settings over the mechanism's defaults."""
    f = ctx.f
    defaults = default_settings(ctx.mechanism.kind)
    kinds = {x.name: getattr(defaults, x.name) for x in dataclasses.fields(SimSettings)}
    f.keys(table, "sim", (), sorted(kinds))
    out: dict[str, Any] = {}
    for key, value in table.items():
        default, at = kinds[key], f"sim.{key}"
        if isinstance(default, bool):
            out[key] = f.boolean(value, at)
        elif key == "integrator":
            name = f.string(value, at)
            if name not in INTEGRATORS:
                raise f.fail(at, f"expected one of {', '.join(INTEGRATORS)}, got {name!r}")
            out[key] = name
        else:
            out[key] = f.number(value, at, positive=True)
    return dataclasses.replace(defaults, **out)


def parse_tolerances(ctx: Context, table: dict[str, Any]) -> Tolerances:
    """``[tolerances]``: what a passing run keeps to."""
    f = ctx.f
    names = [x.name for x in dataclasses.fields(Tolerances)]
    f.keys(table, "tolerances", (), names)
    units = {"consistency": ctx.length, "tracking": ctx.length, "task": ctx.length}
    units |= {"tracking_rot": ctx.angle, "settle": 1.0}
    values = {
        k: f.number(v, f"tolerances.{k}", positive=k != "settle", nonnegative=True) * units[k]
        for k, v in table.items()
    }
    return Tolerances(**values)


def parse_obstacles(ctx: Context, value: Any) -> tuple[Obstacle, ...]:
    """``[[obstacles]]``: boxes and spheres in the world."""
    f = ctx.f
    if ctx.mechanism.task is not Task.POSE:
        raise f.fail("obstacles", "a linkage has no collision geometry; remove [[obstacles]]")
    out: list[Obstacle] = []
    names: dict[str, int] = {}
    for i, ob in enumerate(f.tables(value, "obstacles")):
        at = f"obstacles[{i}]"
        f.keys(ob, at, ("kind", "pos", "size"), ("name", "rpy"))
        kind = f.string(ob["kind"], f"{at}.kind", OBSTACLE_KINDS)
        if kind == "sphere" and isinstance(ob["size"], list) and len(ob["size"]) != 1:
            raise f.fail(f"{at}.size", f"a sphere takes [radius], got {len(ob['size'])} numbers")
        size = f.vector(ob["size"], f"{at}.size", 3 if kind == "box" else 1)
        if any(s <= 0 for s in size):
            raise f.fail(f"{at}.size", "expected sizes > 0")
        name = f.string(ob.get("name", f"obstacle{i}"), f"{at}.name")
        if name in names:
            raise f.fail(
                f"{at}.name",
                f"expected a unique name; {name!r} is already the name of obstacles[{names[name]}]",
            )
        names[name] = i
        pos = f.vector(ob["pos"], f"{at}.pos", 3)
        rpy = f.vector(ob.get("rpy", [0, 0, 0]), f"{at}.rpy", 3)
        out.append(
            Obstacle(
                kind=kind,
                name=name,
                pos=(pos[0] * ctx.length, pos[1] * ctx.length, pos[2] * ctx.length),
                size=tuple(v * ctx.length for v in size),
                rpy=(rpy[0] * ctx.angle, rpy[1] * ctx.angle, rpy[2] * ctx.angle),
            )
        )
    return tuple(out)


def _as_tuple(m: Any) -> Pose:
    return tuple(tuple(float(x) for x in row) for row in np.asarray(m, dtype=float))
