"""Run a scenario: path -> plan -> MuJoCo -> measure -> verdict. One path for every
mechanism; recording the result is the next layer's job (:mod:`kinsim.jobs`).

This is the one place where the stages meet; each stage is a plain function elsewhere:
:func:`~kinsim.scenario.plan.plan` (IK along the path), the
:class:`~kinsim.physics.harness.Simulation` (MuJoCo), the rig's readouts and consistency
(:mod:`kinsim.physics.rig`), :func:`~kinsim.scenario.verdict.judge`.
"""

from __future__ import annotations

import math
import time as _time
from dataclasses import replace

import numpy as np

from kinsim.errors import SimulationError
from kinsim.ik.track import JUMP
from kinsim.model.transforms import FloatArray, pose_error
from kinsim.physics.geoms import geoms_from_model
from kinsim.physics.harness import Simulation
from kinsim.physics.rig import SimTrace, world_points
from kinsim.scenario.plan import Plan, plan
from kinsim.scenario.result import RunData, ScenarioResult
from kinsim.scenario.spec import Scenario
from kinsim.scenario.trajectory import sample_times
from kinsim.scenario.verdict import Measured, Verdict, judge, settled_mask
from kinsim.workspace.build import default_map
from kinsim.workspace.crossing import crossing_notes


def velocities(commands: FloatArray, timestep: float) -> FloatArray:
    """Commanded velocities by differences; zero across discontinuities (a jump is no speed)."""
    if len(commands) < 2:
        return np.zeros_like(commands)
    qd = np.gradient(commands, timestep, axis=0)
    steps = np.abs(np.diff(commands, axis=0)).max(axis=1)
    jumps = np.flatnonzero(steps > JUMP)
    qd[jumps] = 0.0
    qd[np.minimum(jumps + 1, len(commands) - 1)] = 0.0
    return qd


def simulate(scenario: Scenario, sim: Simulation | None = None) -> ScenarioResult:
    """Run one scenario end to end, without recording it (see :func:`kinsim.jobs.run_scenario`).

    Args:
        scenario: The scenario.
        sim: Its compiled simulation, if one was built already (by a preflight check).

    A run that MuJoCo cannot finish (it diverged) is a result too: verdict ``fail``, with
    the scenario file, the time, the joint and what to change as its reason, and no data.

    Raises:
        ScenarioError: the scenario cannot be run as written (e.g. an unknown branch).
    """
    start = _time.perf_counter()
    mech = scenario.mechanism
    if sim is None:
        sim = Simulation(mech, scenario.sim, scenario.obstacles)
    time = sample_times(scenario.motion.duration, scenario.sim.timestep)
    p = plan(scenario, time, sim.collisions)
    first = None if p.targets is None else p.targets[0]
    try:
        trace = sim.run(time, p.commands, velocities(p.commands, scenario.sim.timestep), first)
    except SimulationError as exc:
        return _diverged(scenario, len(time), exc, _time.perf_counter() - start)
    measured, out_cmd, out_sim = measure(sim, scenario, p, trace)
    crossing: tuple[str, ...] = ()
    if p.targets is not None and p.unreachable.any():
        points = world_points(mech, p.targets)
        crossing = crossing_notes(default_map(mech), time, points, p.unreachable)
    verdict = judge(measured, scenario.tolerances, scenario.expect, p.unreachable, p.events, time)
    result = ScenarioResult.of(
        scenario.name,
        mech.name,
        len(time),
        scenario.expect,
        verdict,
        notes=p.notes,
        start_branch=p.branch[0] if p.branch else "",
        events=p.events,
        workspace=crossing,
    )
    errors = {
        "consistency": measured.consistency,
        "tracking": measured.tracking,
        "tracking_rot": measured.tracking_rot,
    }
    if measured.task is not None:
        errors["task"] = measured.task
    data = RunData(
        scenario=scenario.name,
        robot=mech.name,
        scenario_source=scenario.source,
        time=time,
        joint_names=tuple(mech.actuated_names),
        q_cmd=p.commands,
        q_sim=trace.actuated,
        body_names=tuple(trace.body_names),
        body_poses=trace.body_poses,
        geoms=geoms_from_model(sim.model),
        target_path=None if p.targets is None else world_points(mech, p.targets),
        tool_cmd=world_points(mech, out_cmd),
        tool_sim=world_points(mech, out_sim),
        errors=errors,
        manipulability=mech.singularity(sim.rig.config(trace)),
        events=p.events,
        summary=result.record(),
    )
    return replace(result, data=data, wall_time=_time.perf_counter() - start)


def _diverged(
    scenario: Scenario, steps: int, exc: SimulationError, seconds: float
) -> ScenarioResult:
    where = f" at joint {exc.joint}" if exc.joint else ""
    what = f"MuJoCo {exc.warning}" if exc.warning else str(exc)
    reason = (
        f"{scenario.path}: the simulation diverged ({what}) at t = {exc.time:.6g} s{where}: "
        "lower sim.timestep or sim.bandwidth, or give the path more time"
    )
    nan = math.nan
    verdict = Verdict("fail", (reason,), nan, nan, nan, nan, nan, nan, 0, 0)
    return ScenarioResult.of(
        scenario.name, scenario.mechanism.name, steps, scenario.expect, verdict, wall_time=seconds
    )


def measure(
    sim: Simulation, scenario: Scenario, p: Plan, trace: SimTrace
) -> tuple[Measured, FloatArray, FloatArray]:
    """The error series of a run, and the commanded and simulated outputs ``(T, 4, 4)``."""
    mech = scenario.mechanism
    out_sim = sim.rig.output(trace)
    out_cmd = mech.output(p.commands)
    track = pose_error(out_sim, out_cmd)
    cons = sim.rig.consistency(trace)
    settled = settled_mask(p.time, p.events, scenario.tolerances.settle)
    task = None
    if p.targets is not None:
        on_target = pose_error(out_sim, p.targets).position
        task = np.where(p.task_mask, on_target, np.nan)
    measured = Measured(
        consistency=cons.position,
        consistency_rot=cons.rotation,
        tracking=track.position,
        tracking_rot=track.rotation,
        task=task,
        judged=settled,
        task_judged=p.task_mask & settled,
    )
    return measured, out_cmd, out_sim
