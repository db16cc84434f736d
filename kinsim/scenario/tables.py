"""One parser per table of a scenario file, and the checks that span tables.

Each parser takes the :class:`~kinsim.scenario.context.Context` of the file (its units,
its mechanism) and one TOML table, and returns that table's validated, SI-unit part of
the :class:`~kinsim.scenario.spec.Scenario` (``[path]``: :mod:`kinsim.scenario.path_table`).
What a mechanism accepts comes from the mechanism itself: its task (which path kinds),
its branch labels (``policy = "branch"``), its configuration (``q_start``). Every number
is finite and inside its documented range (:mod:`kinsim.model.bounds`), and a scenario
must leave something to judge: at least ``MIN_JUDGED_SAMPLES`` samples after its settle
time, in every dwell of a branch tour.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path
from typing import Any

from kinsim.errors import KinsimError, ParameterError, ScenarioError
from kinsim.ik.robot import load_mechanism
from kinsim.ik.user_solvers.sandbox import CALL_TIMEOUT, UserFunction
from kinsim.ik.user_solvers.user import UserIK
from kinsim.model.bounds import (
    BANDWIDTH,
    DAMPRATIO,
    MAX_OBSTACLES,
    MAX_POSITION_TOLERANCE,
    MIN_JUDGED_SAMPLES,
    RECORD_RATE,
    TIMESTEP,
    USER_CALL_TIMEOUT,
)
from kinsim.model.catalog import (
    builtin_linkage_names,
    builtin_models,
    builtin_robot_names,
    find_by_name,
    is_model_name,
    searched,
)
from kinsim.model.fields import Fields, probe
from kinsim.model.mechanism import Mechanism, Task
from kinsim.physics.settings import (
    INTEGRATORS,
    OBSTACLE_KINDS,
    Obstacle,
    SimSettings,
    default_settings,
)
from kinsim.scenario.context import Context
from kinsim.scenario.limits_table import parse_limits
from kinsim.scenario.path_table import parse_path
from kinsim.scenario.redundancy_table import parse_redundancy, self_motion_branches
from kinsim.scenario.spec import (
    EXPECTATIONS,
    IK_POLICIES,
    MAX_SAMPLES,
    RECORD_ERRORS,
    PathSpec,
    RecordSettings,
    Scenario,
    Tolerances,
)

_TOP_REQ = ("robot", "angle_unit", "length_unit", "path")
_TOP_OPT = (
    "name",
    "description",
    "expect",
    "ik",
    "sim",
    "tolerances",
    "obstacles",
    "record",
    "limits",
)
_SIM_RANGES = {"timestep": TIMESTEP, "bandwidth": BANDWIDTH, "dampratio": DAMPRATIO}


def parse_tables(data: dict[str, Any], path: Path, source: str = "") -> Scenario:
    """Validate parsed TOML of a scenario file into a :class:`Scenario`."""
    f = Fields(path, ScenarioError)
    f.keys(data, "", _TOP_REQ, _TOP_OPT)
    f.units(data)
    name = f.name(data.get("name", path.stem), "name")
    robot_ref, mechanism = parse_robot(f, f.string(data["robot"], "robot"), path)
    ctx = Context(f, mechanism)
    motion = parse_path(ctx, f.table(data["path"], "path"))
    expect = f.string(data.get("expect", "pass"), "expect", EXPECTATIONS)
    ik_table = f.table(data.get("ik", {}), "ik")
    mechanism = parse_redundancy(ctx, ik_table)
    over_self_motion = "redundancy" in ik_table or motion.kind == "self_motion"
    policy, branch, q_start, solver, timeout = parse_ik(ctx, ik_table, over_self_motion)
    if solver:
        try:
            mechanism = user_solver(mechanism, solver, path.parent, "ik.solver", policy, timeout)
        except ParameterError as exc:
            raise f.fail("ik.solver", exc.reason) from None
    sim = parse_sim(ctx, f.table(data.get("sim", {}), "sim"))
    tol_table = f.table(data.get("tolerances", {}), "tolerances")
    tolerances = parse_tolerances(ctx, tol_table)
    _check_judged(ctx, motion, sim, tolerances, given="settle" in tol_table)
    obstacles = parse_obstacles(ctx, data["obstacles"]) if "obstacles" in data else ()
    if policy == "collision_free" and not obstacles:
        raise f.fail("ik.policy", "collision_free needs at least one [[obstacles]] entry")
    record = parse_record(ctx, f.table(data.get("record", {}), "record"))
    rate_limits = parse_limits(ctx, f.table(data.get("limits", {}), "limits"))
    return Scenario(
        name=name,
        path=path,
        source=source,
        robot=robot_ref,
        motion=motion,
        mechanism=mechanism,
        description=f.text(data.get("description", ""), "description"),
        expect=expect,
        ik_policy=policy,
        ik_branch=branch,
        ik_solver=solver,
        q_start=q_start,
        sim=sim,
        tolerances=tolerances,
        obstacles=obstacles,
        record=record,
        rate_limits=rate_limits,
    )


def parse_record(ctx: Context, table: dict[str, Any]) -> RecordSettings:
    """``[record]``: what the run's recording keeps."""
    f = ctx.f
    f.keys(table, "record", (), ("rate", "errors"))
    out: dict[str, Any] = {}
    if "rate" in table:
        out["rate"] = f.number(table["rate"], "record.rate", positive=True, within=RECORD_RATE)
    if "errors" in table:
        out["errors"] = f.string(table["errors"], "record.errors", RECORD_ERRORS)
    return RecordSettings(**out)


def _check_judged(
    ctx: Context, motion: PathSpec, sim: SimSettings, tol: Tolerances, given: bool
) -> None:
    """Refuse a scenario whose verdict would look at (almost) nothing."""
    f, dt = ctx.f, sim.timestep
    n = ctx.samples(min(motion.duration, 2.0 * MAX_SAMPLES * dt), dt)
    if n > MAX_SAMPLES + 1:
        raise f.fail(
            "path.duration",
            f"expected at most {MAX_SAMPLES:,} samples of {dt:g} s "
            f"({MAX_SAMPLES * dt:g} s), got {motion.duration:g} s",
        )
    if n < MIN_JUDGED_SAMPLES + 1:
        raise f.fail(
            "path.duration",
            f"expected at least {MIN_JUDGED_SAMPLES} steps of {dt:g} s to judge "
            f"({MIN_JUDGED_SAMPLES * dt:g} s), got {motion.duration:g} s",
        )
    which = "" if given else " (the default)"
    if tol.settle >= motion.duration:
        # Every sample would be excluded and the tracking verdict would pass unjudged.
        raise f.fail(
            "tolerances.settle",
            f"expected less than path.duration ({motion.duration:g} s), "
            f"got {tol.settle:g} s{which}",
        )
    judged = n - ctx.first_judged(tol.settle, dt)
    if judged < MIN_JUDGED_SAMPLES:
        raise f.fail(
            "tolerances.settle",
            f"{tol.settle:g} s{which} leaves {judged} of the {n} samples to judge, "
            f"at least {MIN_JUDGED_SAMPLES} are needed: shorten it or lengthen path.duration",
        )
    if motion.kind == "branch_tour":
        dwell = motion.duration / (2 * motion.branches - 1)
        if dwell - tol.settle < MIN_JUDGED_SAMPLES * dt:
            raise f.fail(
                "path.duration",
                f"each of the {2 * motion.branches - 1} segments of the branch tour lasts "
                f"{dwell:.6g} s: expected more than tolerances.settle ({tol.settle:g} s) plus "
                f"{MIN_JUDGED_SAMPLES} steps, so that every dwell is judged",
            )


def parse_robot(f: Fields, name: str, path: Path) -> tuple[str, Mechanism]:
    """``robot``: a model name, found as everywhere (built-in, ``./models``,
    ``$KINSIM_MODELS``: :func:`kinsim.model.catalog.model_path`), or a model file path
    relative to the scenario."""
    found = find_by_name(name)
    # A local or $KINSIM_MODELS model travels as its absolute path: a worker of a sweep
    # may not share the current folder; a built-in one keeps its name (recordings show it).
    ref = name if found is None or name in builtin_models() else str(found.resolve())
    if found is None:
        candidate = Path(name) if Path(name).is_absolute() else path.parent / name
        if not probe(candidate, "is_file"):
            known = ", ".join(builtin_robot_names() + builtin_linkage_names())
            got = repr(name) if name.isprintable() else ascii(name)
            where = f"; {searched(name)}" if is_model_name(name) else ""
            raise f.fail(
                "robot",
                f"expected a built-in robot ({known}) or a model file path, got {got}{where}",
            )
        ref = str(candidate)
    try:
        return ref, load_mechanism(ref)
    except KinsimError as exc:
        raise f.fail("robot", f"the model does not load: {exc}") from None


def parse_ik(
    ctx: Context, ik: dict[str, Any], over_self_motion: bool = False
) -> tuple[str, str, tuple[float, ...] | None, str, float]:
    """``[ik]``: the policy, the branch it holds, the start configuration, a user's solver
    and its time limit per call. ``over_self_motion``: the path is solved over a 7-joint
    arm's redundant joint, whose branches (at every value of it) a policy may hold."""
    f, mech = ctx.f, ctx.mechanism
    f.keys(ik, "ik", (), ("policy", "branch", "q_start", "solver", "timeout", "redundancy"))
    policy = f.string(ik.get("policy", "continuous"), "ik.policy", IK_POLICIES)
    branch = ""
    if policy == "branch":
        if "branch" not in ik:
            raise f.fail("ik.branch", "missing; policy = 'branch' needs the branch label to follow")
        branch = f.string(ik["branch"], "ik.branch")
        labels = self_motion_branches(ctx) if over_self_motion else mech.branch_labels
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
    solver = f.string(ik["solver"], "ik.solver") if "solver" in ik else ""
    timeout = CALL_TIMEOUT
    if "timeout" in ik:
        if not solver:
            raise f.fail("ik.timeout", "only allowed with ik.solver (a user's IK function)")
        timeout = f.number(ik["timeout"], "ik.timeout", positive=True, within=USER_CALL_TIMEOUT)
    return policy, branch, q_start, solver, timeout


def user_solver(
    mechanism: Mechanism, spec: str, base: Path, field: str, policy: str, timeout: float
) -> UserIK:
    """``mechanism`` solved by a user's IK function ``spec`` (a file resolved from ``base``).

    The rules: a serial robot only, and the ``continuous`` policy (``branch`` and
    ``collision_free`` choose among every IK branch; a user's function gives one answer).

    Raises:
        ParameterError: naming ``field``.
    """
    chain = mechanism.chain
    if chain is None:
        raise ParameterError(
            field,
            f"a user's IK solver needs a serial robot; {mechanism.name} is a "
            f"{mechanism.kind} linkage",
        )
    if policy != "continuous":
        raise ParameterError(
            field,
            f"ik.policy = {policy!r} chooses among every IK branch; a user's solver gives one "
            "answer per target: use policy = 'continuous'",
        )
    function = UserFunction.parse(spec, base, field)
    return UserIK(chain.table, chain.source, function, field, timeout)


def with_solver(scenario: Scenario, spec: str, field: str = "--ik") -> Scenario:
    """``scenario`` with its paths solved by a user's IK function (``kinsim run --ik``);
    a file is resolved from the current folder.

    Raises:
        ScenarioError: the scenario cannot take one (see :func:`user_solver`).
    """
    try:
        mech = user_solver(
            scenario.mechanism, spec, Path.cwd(), field, scenario.ik_policy, CALL_TIMEOUT
        )
    except ParameterError as exc:
        raise ScenarioError(scenario.path, field, exc.reason) from None
    return dataclasses.replace(scenario, mechanism=mech, ik_solver=spec)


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
            out[key] = f.number(value, at, positive=True, within=_SIM_RANGES[key])
    if out.get("computed_torque") and ctx.mechanism.kind != "serial":
        raise f.fail(
            "sim.computed_torque",
            "expected a serial arm: a closed chain's torques need its loop forces",
        )
    return dataclasses.replace(defaults, **out)


def parse_tolerances(ctx: Context, table: dict[str, Any]) -> Tolerances:
    """``[tolerances]``: what a passing run keeps to."""
    f = ctx.f
    names = [x.name for x in dataclasses.fields(Tolerances)]
    f.keys(table, "tolerances", (), names)
    values: dict[str, float] = {}
    for key, value in table.items():
        at = f"tolerances.{key}"
        if key == "settle":
            values[key] = f.number(value, at, nonnegative=True)
        elif key == "clearance":
            values[key] = f.length(value, at, bound=MAX_POSITION_TOLERANCE)
            if values[key] < 0.0:
                raise f.fail(at, f"expected a clearance >= 0 {f.length_unit}, got {value!r}")
        elif key in ("tracking_rot", "task_rot"):
            values[key] = f.angle(value, at, bound=math.pi, positive=True)
        else:
            values[key] = f.length(value, at, bound=MAX_POSITION_TOLERANCE, positive=True)
    return Tolerances(**values)


def parse_obstacles(ctx: Context, value: Any) -> tuple[Obstacle, ...]:
    """``[[obstacles]]``: boxes and spheres in the world."""
    f = ctx.f
    if ctx.mechanism.task is not Task.POSE:
        raise f.fail("obstacles", "a linkage has no collision geometry; remove [[obstacles]]")
    tables = f.tables(value, "obstacles")
    if len(tables) > MAX_OBSTACLES:
        raise f.fail("obstacles", f"expected at most {MAX_OBSTACLES} entries, got {len(tables)}")
    out: list[Obstacle] = []
    names: dict[str, int] = {}
    for i, ob in enumerate(tables):
        at = f"obstacles[{i}]"
        f.keys(ob, at, ("kind", "pos", "size"), ("name", "rpy"))
        kind = f.string(ob["kind"], f"{at}.kind", OBSTACLE_KINDS)
        if kind == "sphere" and isinstance(ob["size"], list) and len(ob["size"]) != 1:
            raise f.fail(f"{at}.size", f"a sphere takes [radius], got {len(ob['size'])} numbers")
        sizes = f.vector(ob["size"], f"{at}.size", 3 if kind == "box" else 1)
        if any(s <= 0 for s in sizes):
            raise f.fail(f"{at}.size", "expected sizes > 0")
        size = tuple(f.length(v, f"{at}.size[{j}]", positive=True) for j, v in enumerate(sizes))
        name = f.name(ob.get("name", f"obstacle{i}"), f"{at}.name")
        if name in names:
            raise f.fail(
                f"{at}.name",
                f"expected a unique name; {name!r} is already the name of obstacles[{names[name]}]",
            )
        names[name] = i
        pos = f.lengths(ob["pos"], f"{at}.pos", 3)
        rpy = f.angles(ob.get("rpy", [0, 0, 0]), f"{at}.rpy", 3)
        out.append(
            Obstacle(
                kind=kind,
                name=name,
                pos=(pos[0], pos[1], pos[2]),
                size=size,
                rpy=(rpy[0], rpy[1], rpy[2]),
            )
        )
    return tuple(out)
