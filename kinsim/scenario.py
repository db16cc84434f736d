"""Scenario files (``scenarios/*.toml``): schema, validation, loading.

A scenario says which robot moves along which path, how IK picks among its solutions, how
the physics is set up, what tolerances apply and what outcome is expected. The schema is
documented in the README; every mistake raises :class:`~kinsim.errors.ScenarioError`
naming the file, the field and what was expected. Values are converted to SI units here,
once: angles by ``angle_unit`` (revolute joint values, rpy, tolerances on rotation),
lengths by ``length_unit`` (positions, radii, prismatic joint values, tolerances on
position).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from kinsim._fields import Fields
from kinsim.dh import builtin_robot_names
from kinsim.errors import KinsimError, ScenarioError
from kinsim.paths import TimeScaling
from kinsim.transforms import FloatArray, pose_from_xyz_rpy

if TYPE_CHECKING:
    from kinsim.sim import Obstacle

PATH_KINDS = ("joint", "line", "circle", "poses", "branch_tour", "lissajous")
IK_POLICIES = ("continuous", "branch", "collision_free")
EXPECTATIONS = ("pass", "unreachable")
MAX_SAMPLES = 2_000_000
"""A run has at most this many time samples (one physics step each): ~1 GB of poses."""


@dataclass(frozen=True)
class PathSpec:
    """The path, in SI units. Fields not used by ``kind`` keep their defaults."""

    kind: str
    duration: float
    """[s]"""
    time_scaling: TimeScaling = TimeScaling.QUINTIC
    orientation: str = "fixed"
    """``fixed`` (hold the first pose's orientation) or ``interpolate`` (slerp)."""
    waypoints: tuple[tuple[float, ...], ...] = ()
    """Joint waypoints (``joint``) [rad | m]."""
    poses: tuple[tuple[tuple[float, ...], ...], ...] = ()
    """4x4 waypoint poses (``line``: start and end; ``poses``; ``branch_tour``: one)."""
    center: tuple[float, ...] = ()
    """Circle centre [m]; lissajous centre (point [m] or body pose [m, m, rad])."""
    radius: float = 0.0
    normal: tuple[float, float, float] = (0.0, 0.0, 1.0)
    turns: float = 1.0
    start_angle: float = 0.0
    amplitude: tuple[float, ...] = ()
    frequency: tuple[float, ...] = ()
    phase: tuple[float, ...] = ()

    def pose_array(self) -> FloatArray:
        """The waypoint poses as an ``(m, 4, 4)`` array."""
        return np.asarray(self.poses, dtype=float).reshape(-1, 4, 4)


@dataclass(frozen=True)
class Tolerances:
    """What a passing run must keep to."""

    consistency: float = 1e-9
    """Simulated site vs FK of the simulated qpos [m]."""
    tracking: float = 1e-3
    """Simulated tool vs FK of the commands, after ``settle`` [m]."""
    tracking_rot: float = math.radians(0.5)
    """Rotation part of tracking, after ``settle`` [rad]."""
    task: float = 1e-3
    """Simulated tool vs the Cartesian target, after ``settle`` [m]."""
    settle: float = 0.2
    """Start-up time excluded from tracking and task verdicts [s]."""


@dataclass(frozen=True)
class Scenario:
    """A validated scenario, SI units throughout."""

    name: str
    path: Path
    """The scenario file."""
    source: str
    """The file's text (recorded as metadata)."""
    robot: str
    """Built-in robot or linkage name, or a resolved model file path."""
    motion: PathSpec
    linkage: bool = False
    """True when ``robot`` names a closed-chain linkage (five-bar, quadruped)."""
    description: str = ""
    expect: str = "pass"
    ik_policy: str = "continuous"
    ik_branch: str = ""
    q_start: tuple[float, ...] | None = None
    sim: dict[str, Any] = field(default_factory=dict)
    """Keyword arguments for :class:`kinsim.mjcf.SimSettings`."""
    tolerances: Tolerances = field(default_factory=Tolerances)
    obstacles: tuple[Obstacle, ...] = ()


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
_PATH_COMMON = ("kind", "duration", "time_scaling", "orientation")


def _linkage_names() -> list[str]:
    try:
        from kinsim.linkages import builtin_linkage_names
    except ImportError:  # pragma: no cover - linkages are part of the package
        return []
    return list(builtin_linkage_names())


def load_scenario(path: str | Path) -> Scenario:
    """Read and validate a scenario file.

    Raises:
        ScenarioError: naming the file, the field and what was expected.
    """
    f = Fields(path, ScenarioError)
    data = f.load()
    source = Path(path).read_text(encoding="utf-8")
    return parse_scenario(data, Path(path), source)


def parse_scenario(data: dict[str, Any], path: Path, source: str = "") -> Scenario:
    """Validate parsed TOML of a scenario file (see :func:`load_scenario`)."""
    f = Fields(path, ScenarioError)
    f.keys(data, "", _TOP_REQ, _TOP_OPT)
    angle, length = f.units(data)
    name = f.string(data.get("name", path.stem), "name")
    if not name or any(c in name for c in "/\\ "):
        raise f.fail("name", f"expected a non-empty name without spaces or slashes, got {name!r}")

    robot_name = f.string(data["robot"], "robot")
    robot_ref, dof, prismatic = _resolve_robot(f, robot_name, path)

    def joint_vector(value: Any, at: str) -> tuple[float, ...]:
        vec = f.vector(value, at, dof) if dof else f.vector(value, at)
        return tuple(v * (length if p else angle) for v, p in zip(vec, prismatic, strict=False))

    def pose(value: Any, at: str, need_rpy: bool = True) -> tuple[tuple[float, ...], ...]:
        t = f.table(value, at)
        f.keys(t, at, ("xyz", "rpy") if need_rpy else ("xyz",), () if need_rpy else ("rpy",))
        xyz = [v * length for v in f.vector(t["xyz"], f"{at}.xyz", 3)]
        rpy = [v * angle for v in f.vector(t.get("rpy", [0.0, 0.0, 0.0]), f"{at}.rpy", 3)]
        m = pose_from_xyz_rpy(xyz, rpy)
        return tuple(tuple(float(x) for x in row) for row in m)

    # -- path
    p = f.table(data["path"], "path")
    if "kind" not in p:
        raise f.fail("path.kind", "missing; this key is required")
    kind = f.string(p["kind"], "path.kind", PATH_KINDS)
    required, optional = _PATH_KEYS[kind]
    f.keys(p, "path", ("kind", "duration", *required), (*_PATH_COMMON[2:], *optional))
    duration = f.number(p["duration"], "path.duration", positive=True)
    scaling = TimeScaling(
        f.string(
            p.get("time_scaling", "quintic"), "path.time_scaling", [s.value for s in TimeScaling]
        )
    )
    orientation = f.string(
        p.get("orientation", "fixed"), "path.orientation", ["fixed", "interpolate"]
    )
    spec: dict[str, Any] = {
        "kind": kind,
        "duration": duration,
        "time_scaling": scaling,
        "orientation": orientation,
    }
    is_linkage = dof == 0
    if is_linkage != (kind == "lissajous"):
        raise f.fail(
            "path.kind",
            "a linkage robot takes kind = 'lissajous'"
            if is_linkage
            else "kind = 'lissajous' is for linkages (fivebar, doggy); a serial robot takes "
            "joint, line, circle, poses or branch_tour",
        )
    if kind == "joint":
        rows = p["waypoints"]
        if not isinstance(rows, list) or len(rows) < 2:
            raise f.fail("path.waypoints", "expected at least 2 joint waypoints")
        spec["waypoints"] = tuple(
            joint_vector(r, f"path.waypoints[{i}]") for i, r in enumerate(rows)
        )
    elif kind == "line":
        spec["poses"] = (pose(p["start"], "path.start"), pose(p["end"], "path.end", need_rpy=False))
        if "rpy" not in p["end"]:
            # Without an end orientation the line keeps the start orientation.
            spec["poses"] = (spec["poses"][0], _with_rotation(spec["poses"][1], spec["poses"][0]))
    elif kind == "poses":
        rows = f.tables(p["waypoints"], "path.waypoints", min_len=2)
        spec["poses"] = tuple(pose(r, f"path.waypoints[{i}]") for i, r in enumerate(rows))
    elif kind == "branch_tour":
        spec["poses"] = (pose(p["pose"], "path.pose"),)
        # One IK call: refused here rather than in the runner, after other files have run.
        if not _has_ik_solution(robot_ref, spec["poses"][0]):
            raise f.fail("path.pose", "no IK solution within the joint limits")
    elif kind == "circle":
        spec["center"] = tuple(v * length for v in f.vector(p["center"], "path.center", 3))
        spec["radius"] = f.number(p["radius"], "path.radius", positive=True) * length
        normal = f.vector(p.get("normal", [0.0, 0.0, 1.0]), "path.normal", 3)
        if math.hypot(*normal) < 1e-9:
            raise f.fail("path.normal", "expected a non-zero vector")
        spec["normal"] = tuple(normal)
        rpy = [v * angle for v in f.vector(p["rpy"], "path.rpy", 3)]
        rot = pose_from_xyz_rpy([0.0, 0.0, 0.0], rpy)
        spec["poses"] = (tuple(tuple(float(x) for x in row) for row in rot),)
        spec["turns"] = f.number(p.get("turns", 1.0), "path.turns", positive=True)
        spec["start_angle"] = f.number(p.get("start_angle", 0.0), "path.start_angle") * angle
    else:  # lissajous
        center = f.vector(p["center"], "path.center")
        if len(center) not in (2, 3):
            raise f.fail(
                "path.center", "expected [x, y] (five-bar end point) or [x, y, phi] (body)"
            )
        n = len(center)
        scale = [length, length, angle][:n]
        spec["center"] = tuple(v * s for v, s in zip(center, scale, strict=True))
        spec["amplitude"] = tuple(
            v * s for v, s in zip(f.vector(p["amplitude"], "path.amplitude", n), scale, strict=True)
        )
        spec["frequency"] = tuple(f.vector(p["frequency"], "path.frequency", n))
        spec["phase"] = tuple(
            v * angle for v in f.vector(p.get("phase", [0.0] * n), "path.phase", n)
        )

    # -- expectation, IK
    expect = f.string(data.get("expect", "pass"), "expect", EXPECTATIONS)
    ik = f.table(data.get("ik", {}), "ik")
    f.keys(ik, "ik", (), ("policy", "branch", "q_start"))
    policy = f.string(ik.get("policy", "continuous"), "ik.policy", IK_POLICIES)
    branch = ""
    if policy == "branch":
        if "branch" not in ik:
            raise f.fail("ik.branch", "missing; policy = 'branch' needs the branch label to follow")
        branch = f.string(ik["branch"], "ik.branch")
    elif "branch" in ik:
        raise f.fail("ik.branch", "only allowed with policy = 'branch'")
    if branch and not is_linkage:
        # Checked here, not only in the runner, so that `kinsim run` refuses the file
        # before it runs any other scenario.
        labels = _branch_labels(robot_ref)
        if branch not in labels:
            raise f.fail(
                "ik.branch",
                f"expected one of the robot's IK branches ({', '.join(labels)}), got {branch!r}"
                if labels
                else "policy = 'branch' needs a robot with a closed-form IK; this one is "
                "solved numerically (one branch)",
            )
    q_start = joint_vector(ik["q_start"], "ik.q_start") if "q_start" in ik else None

    # -- simulation settings, tolerances, obstacles
    sim = _sim_settings(f, f.table(data.get("sim", {}), "sim"))
    timestep = sim.get("timestep", _default_timestep(is_linkage))
    if duration / timestep > MAX_SAMPLES:
        raise f.fail(
            "path.duration",
            f"expected at most {MAX_SAMPLES:,} samples of {timestep:g} s "
            f"({MAX_SAMPLES * timestep:g} s), got {duration:g} s",
        )
    tol_table = f.table(data.get("tolerances", {}), "tolerances")
    tol_fields = [x.name for x in dataclasses.fields(Tolerances)]
    f.keys(tol_table, "tolerances", (), tol_fields)
    units = {
        "consistency": length,
        "tracking": length,
        "task": length,
        "tracking_rot": angle,
        "settle": 1.0,
    }
    tol_values = {
        k: f.number(v, f"tolerances.{k}", positive=k != "settle", nonnegative=True) * units[k]
        for k, v in tol_table.items()
    }
    if tol_values.get("settle", 0.0) >= duration:
        # Every sample would be excluded and the tracking verdict would pass unjudged.
        raise f.fail(
            "tolerances.settle",
            f"expected less than path.duration ({duration:g} s), got {tol_values['settle']:g} s",
        )
    from kinsim.sim import Obstacle

    obstacles = []
    if "obstacles" in data:
        for i, ob in enumerate(f.tables(data["obstacles"], "obstacles")):
            at = f"obstacles[{i}]"
            f.keys(ob, at, ("kind", "pos", "size"), ("name", "rpy"))
            ok = f.string(ob["kind"], f"{at}.kind", ["box", "sphere"])
            if ok == "sphere" and isinstance(ob["size"], list) and len(ob["size"]) != 1:
                raise f.fail(
                    f"{at}.size", f"a sphere takes [radius], got {len(ob['size'])} numbers"
                )
            size = f.vector(ob["size"], f"{at}.size", 3 if ok == "box" else 1)
            if any(s <= 0 for s in size):
                raise f.fail(f"{at}.size", "expected sizes > 0")
            obstacles.append(
                Obstacle(
                    kind=ok,
                    name=f.string(ob.get("name", f"obstacle{i}"), f"{at}.name"),
                    pos=tuple(v * length for v in f.vector(ob["pos"], f"{at}.pos", 3)),  # type: ignore[arg-type]
                    size=tuple(v * length for v in size),
                    rpy=tuple(
                        v * angle for v in f.vector(ob.get("rpy", [0, 0, 0]), f"{at}.rpy", 3)
                    ),  # type: ignore[arg-type]
                )
            )
    if policy == "collision_free" and not obstacles:
        raise f.fail("ik.policy", "collision_free needs at least one [[obstacles]] entry")
    if is_linkage and (policy != "continuous" or obstacles):
        raise f.fail(
            "ik.policy", "linkage scenarios take the default continuous policy, no obstacles"
        )
    if is_linkage and q_start is not None:
        raise f.fail("ik.q_start", "not used by linkage scenarios; remove it")

    return Scenario(
        name=name,
        path=path,
        source=source,
        robot=robot_ref,
        motion=PathSpec(**spec),
        linkage=is_linkage,
        description=f.string(data.get("description", ""), "description"),
        expect=expect,
        ik_policy=policy,
        ik_branch=branch,
        q_start=q_start,
        sim=sim,
        tolerances=Tolerances(**tol_values),
        obstacles=tuple(obstacles),
    )


def _default_timestep(linkage: bool) -> float:
    if linkage:
        from kinsim.linkage_sim import LINKAGE_SETTINGS

        return LINKAGE_SETTINGS.timestep
    from kinsim.mjcf import SimSettings

    return SimSettings().timestep


def _with_rotation(
    target: tuple[tuple[float, ...], ...], source: tuple[tuple[float, ...], ...]
) -> tuple[tuple[float, ...], ...]:
    m = np.asarray(target, dtype=float).copy()
    m[:3, :3] = np.asarray(source, dtype=float)[:3, :3]
    return tuple(tuple(float(x) for x in row) for row in m)


def _resolve_robot(f: Fields, name: str, path: Path) -> tuple[str, int, list[bool]]:
    """Robot reference, its dof (0 for a linkage) and prismatic flags."""
    from kinsim.robot import load_robot

    if name in _linkage_names():
        return name, 0, []
    ref = name
    if name not in builtin_robot_names():
        candidate = Path(name) if Path(name).is_absolute() else path.parent / name
        try:
            is_file = candidate.is_file()
        except OSError:  # e.g. a name too long for the file system
            is_file = False
        if not is_file:
            known = ", ".join(builtin_robot_names() + _linkage_names())
            raise f.fail(
                "robot", f"expected a built-in robot ({known}) or a model file path, got {name!r}"
            )
        ref = str(candidate)
    try:
        robot = load_robot(ref)
    except KinsimError as exc:
        raise f.fail("robot", f"the model does not load: {exc}") from None
    return ref, robot.dof, [bool(p) for p in robot.prismatic]


def _branch_labels(robot_ref: str) -> tuple[str, ...]:
    """IK branch labels of a serial robot's closed form; empty when its IK is numeric."""
    from kinsim.ik.families import closed_form
    from kinsim.robot import load_robot

    form = closed_form(load_robot(robot_ref))
    return tuple(form.branches) if form is not None else ()


def _has_ik_solution(robot_ref: str, target: tuple[tuple[float, ...], ...]) -> bool:
    """Whether a serial robot reaches ``target`` (4x4) within its joint limits."""
    from kinsim.robot import load_robot

    # Absurd but finite positions (1e300 m) overflow inside IK: that is "no solution".
    with np.errstate(all="ignore"):
        return bool(len(load_robot(robot_ref).ik(np.asarray(target, dtype=float)).q))


def _sim_settings(f: Fields, table: dict[str, Any]) -> dict[str, Any]:
    """Validate ``[sim]`` against the fields of :class:`kinsim.mjcf.SimSettings`."""
    from kinsim.mjcf import SimSettings

    kinds = {x.name: x.default for x in dataclasses.fields(SimSettings)}
    f.keys(table, "sim", (), sorted(kinds))
    out: dict[str, Any] = {}
    for key, value in table.items():
        default = kinds[key]
        at = f"sim.{key}"
        if isinstance(default, bool):
            out[key] = f.boolean(value, at)
        elif isinstance(default, str):
            out[key] = f.string(value, at)
        else:
            out[key] = f.number(value, at, positive=True)
    try:
        SimSettings(**out)
    except (KinsimError, ValueError) as exc:
        reason = getattr(exc, "reason", str(exc))
        key = getattr(exc, "field", "")
        if key in table and "got" not in reason:
            reason = f"{reason}, got {table[key]!r}"
        raise f.fail(f"sim.{key}".rstrip("."), reason) from None
    return out


def scenario_files(folder: str | Path | None = None) -> list[Path]:
    """The scenario files of ``folder`` (default: ``scenarios/`` here or in the source tree)."""
    if folder is None:
        here = Path.cwd() / "scenarios"
        folder = here if here.is_dir() else Path(__file__).resolve().parent.parent / "scenarios"
    return sorted(Path(folder).glob("*.toml"))
