"""Run a scenario: path -> IK per sample -> MuJoCo -> compare -> record -> report.

This is the one place where the stages meet; each stage is a plain function elsewhere.

Errors reported per time step (all recorded, maxima reported):

* **consistency** — every simulated site against analytic FK of the *simulated* ``qpos``
  [m]: is the MuJoCo model the DH table? (should be ~1e-15)
* **tracking** — the simulated tool against FK of the *commanded* joints [m, rad]: how far
  do the servos lag the commands?
* **task** — the simulated tool against the Cartesian target [m] (Cartesian paths only,
  and only where IK found a solution): does the whole chain do what was asked?

Tracking and task verdicts skip ``tolerances.settle`` seconds at the start and after every
discontinuity of the commands (a branch switch, or the return from an unreachable stretch),
where a servo cannot follow by construction; consistency is checked at every step.
"""

from __future__ import annotations

import math
import time as _time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from kinsim.errors import ScenarioError
from kinsim.paths import circle_path, joint_path, pose_path, sample_times, time_scale
from kinsim.record import Event
from kinsim.robot import Robot, load_robot
from kinsim.scenario import Scenario
from kinsim.transforms import FloatArray, pose_error

# A joint-space step larger than this between two samples is a discontinuity [rad | m].
_JUMP = 0.05


@dataclass(frozen=True)
class Plan:
    """Joint commands for every time sample, and what IK said along the way."""

    time: FloatArray
    """(T,) [s]"""
    q_cmd: FloatArray
    """(T, n) commanded joint values."""
    targets: FloatArray | None
    """(T, 4, 4) Cartesian targets, None for joint-space paths."""
    task_mask: np.ndarray
    """(T,) bool: samples where the tool should be on its target."""
    unreachable: np.ndarray
    """(T,) bool: IK found no admissible solution (the previous command is held)."""
    branch: tuple[str, ...]
    """(T,) branch label of each command."""
    events: tuple[Event, ...] = ()
    notes: tuple[str, ...] = ()


@dataclass(frozen=True)
class ScenarioResult:
    """The figures of one run; lengths [m], angles [rad]."""

    name: str
    robot: str
    steps: int
    expected: str
    verdict: str
    """``pass``, ``fail`` or ``unreachable``."""
    max_consistency: float
    max_tracking: float
    rms_tracking: float
    max_tracking_rot: float
    rms_tracking_rot: float
    max_task: float
    """NaN where the path has no Cartesian target."""
    ik_failures: int
    branch_switches: int
    wall_time: float
    """[s], the whole run including recording."""
    record_time: float
    """[s] spent writing the recording."""
    recording: str = ""
    reasons: tuple[str, ...] = ()
    notes: tuple[str, ...] = ()
    """What IK decided, in words (e.g. which branches a collision ruled out)."""
    start_branch: str = ""
    """IK branch of the first command."""
    events: tuple[Event, ...] = field(default=(), repr=False)
    data: Any = field(default=None, repr=False, compare=False)
    """The :class:`kinsim.record.RunData` of the run (for baselines), None if not kept."""

    @property
    def ok(self) -> bool:
        """True when the verdict is what the scenario expects."""
        return self.verdict == self.expected

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready figures (lengths in mm, angles in deg, as printed)."""
        mm, deg = 1e3, 180.0 / math.pi
        return {
            "scenario": self.name,
            "robot": self.robot,
            "steps": self.steps,
            "expected": self.expected,
            "verdict": self.verdict,
            "ok": self.ok,
            "max_consistency_m": self.max_consistency,
            "max_tracking_mm": self.max_tracking * mm,
            "rms_tracking_mm": self.rms_tracking * mm,
            "max_tracking_deg": self.max_tracking_rot * deg,
            "rms_tracking_deg": self.rms_tracking_rot * deg,
            "max_task_mm": None if math.isnan(self.max_task) else self.max_task * mm,
            "ik_failures": self.ik_failures,
            "branch_switches": self.branch_switches,
            "wall_time_s": self.wall_time,
            "record_time_s": self.record_time,
            "recording": self.recording,
            "reasons": list(self.reasons),
            "notes": list(self.notes),
            "start_branch": self.start_branch,
            "events": [{"time": e.time, "kind": e.kind, "text": e.text} for e in self.events],
        }


# ---------------------------------------------------------------------------------------
# Planning: path -> joint commands


def _targets(scenario: Scenario, time: FloatArray) -> FloatArray:
    m = scenario.motion
    if m.kind == "circle":
        return circle_path(
            time,
            m.duration,
            m.center,
            m.radius,
            m.normal,
            m.pose_array()[0, :3, :3],
            m.time_scaling,
            m.turns,
            m.start_angle,
        )
    return pose_path(
        time, m.duration, list(m.pose_array()), m.time_scaling, m.orientation == "interpolate"
    )


def _distance(q: FloatArray, ref: FloatArray) -> FloatArray:
    """Joint-space distance of candidates ``q (..., n)`` from ``ref`` (broadcast)."""
    d = q - ref
    return np.sqrt(np.sum(d * d, axis=-1))


def _reference(robot: Robot, scenario: Scenario) -> FloatArray:
    if scenario.q_start is not None:
        return np.asarray(scenario.q_start, dtype=float)
    # Without a start configuration: the zero configuration, clipped into the limits.
    return np.clip(np.zeros(robot.dof), robot.limits[:, 0], robot.limits[:, 1])


def _candidates(
    robot: Robot, targets: FloatArray, ref: FloatArray
) -> tuple[FloatArray, np.ndarray, tuple[str, ...], bool]:
    """Every admissible IK solution of every target: (q (T,K,n), valid (T,K), labels, ordered).

    ``ordered`` is True when column k is the same branch for every target (closed forms).
    A robot without a closed form gets one column from :func:`_numeric_track`.
    """
    from kinsim.ik.families import closed_form

    if closed_form(robot) is not None:
        batch = robot.ik_batch(targets)
        return batch.q, batch.valid, tuple(batch.branches), True
    q, valid = _numeric_track(robot, targets, ref)
    return q[:, None], valid[:, None], ("numeric",), False


# Numeric path following solves every this many samples in sequence ("keyframes"), then
# all samples at once seeded by interpolating the keyframe solutions.
_KEY_STRIDE = 20


def _numeric_track(
    robot: Robot, targets: FloatArray, ref: FloatArray
) -> tuple[FloatArray, np.ndarray]:
    """Numeric IK along a path, continuous with ``ref``: ``(T, n)`` solutions and a mask.

    Solving sample after sample, each seeded with the previous solution, follows one
    branch but costs one solver call per sample; here only keyframes are solved in
    sequence and the samples between them are solved in one batch, seeded by linear
    interpolation between the neighbouring keyframe solutions. A sample whose batched
    solution strays from its seed (a branch jump) is re-solved in sequence.
    """
    from kinsim.ik import solve, solve_batch

    n_t = len(targets)
    keys = np.unique(np.r_[np.arange(0, n_t, _KEY_STRIDE), n_t - 1])
    key_q = np.zeros((len(keys), robot.dof))
    key_ok = np.zeros(len(keys), dtype=bool)
    prev = ref
    for i, k in enumerate(keys):
        sol = solve(robot, targets[k], q_ref=prev, restarts=0)
        if not len(sol.q):
            sol = solve(robot, targets[k], q_ref=prev)
        if len(sol.q):
            key_q[i], key_ok[i], prev = sol.q[0], True, sol.q[0]
    good = keys[key_ok]
    if not len(good):
        return np.zeros((n_t, robot.dof)), np.zeros(n_t, dtype=bool)
    seeds = np.stack(
        [np.interp(np.arange(n_t), good, key_q[key_ok, j]) for j in range(robot.dof)], axis=1
    )
    batch = solve_batch(robot, targets, q_ref=seeds, method="numeric", restarts=0)
    q = batch.q[:, 0].copy()
    valid = batch.valid[:, 0].copy()
    step = np.abs(np.diff(key_q[key_ok], axis=0)).max(initial=0.0)
    strayed = valid & (np.abs(q - seeds).max(axis=1) > max(2.0 * step, _JUMP))
    redo = np.flatnonzero(~valid | strayed)
    for k in redo:
        sol = solve(robot, targets[k], q_ref=q[k - 1] if k and valid[k - 1] else seeds[k])
        valid[k] = bool(len(sol.q))
        if valid[k]:
            q[k] = sol.q[0]
    return q, valid


def _follow(
    time: FloatArray,
    q: FloatArray,
    valid: np.ndarray,
    labels: tuple[str, ...],
    ref: FloatArray,
) -> tuple[FloatArray, np.ndarray, list[str], list[Event]]:
    """Pick, sample after sample, the admissible solution nearest the previous command.

    Vectorised by runs: while the path stays on one column ``j`` the previous command at
    sample ``k`` is ``q[k - 1, j]``, so the first sample where ``j`` stops being the
    nearest admissible solution is found for the whole run at once; the loop turns only
    at branch switches and unreachable stretches.
    """
    n_t = len(time)
    out = np.zeros((n_t, q.shape[-1]))
    unreachable: np.ndarray = np.asarray(~valid.any(axis=1))
    col = np.full(n_t, -1)
    events: list[Event] = []
    prev = ref
    prev_label = ""
    k = 0
    while k < n_t:
        if unreachable[k]:
            end = k + int(np.argmax(~unreachable[k:])) if (~unreachable[k:]).any() else n_t
            out[k:end] = prev
            events.append(Event(float(time[k]), "unreachable", "no admissible IK solution"))
            if end < n_t:
                events.append(Event(float(time[end]), "unreachable", "reachable again"))
            k = end
            continue
        cols = np.flatnonzero(valid[k])
        j = int(cols[int(np.argmin(_distance(q[k, cols], prev)))])
        label = labels[j] if len(labels) > 1 else labels[0]
        if prev_label and label != prev_label and not (k and unreachable[k - 1]):
            events.append(Event(float(time[k]), "branch_switch", f"{prev_label} -> {label}"))
        elif k and not unreachable[k - 1] and float(np.max(np.abs(q[k, j] - prev))) > _JUMP:
            events.append(Event(float(time[k]), "branch_switch", f"joint jump on {label}"))
        # Stay on j until it is invalid or another admissible column is strictly nearer.
        seg_q = q[k + 1 :]
        seg_prev = q[k:-1, j]
        d_all = np.where(valid[k + 1 :], _distance(seg_q, seg_prev[:, None, :]), np.inf)
        leave = ~valid[k + 1 :, j] | (d_all.min(axis=1) < d_all[:, j])
        end = k + 1 + int(np.argmax(leave)) if leave.any() else n_t
        out[k:end] = q[k:end, j]
        col[k:end] = j
        prev, prev_label = out[end - 1], label
        k = end
    names = labels if len(labels) > 1 else labels * max(1, q.shape[1])
    branch: list[str] = []
    last = ""
    for c in col:
        last = names[c] if c >= 0 else last
        branch.append(last)
    return out, unreachable, branch, events


def plan(robot: Robot, scenario: Scenario, time: FloatArray, sim: Any) -> Plan:
    """Joint commands for a serial robot at every sample, by the scenario's IK policy."""
    m = scenario.motion
    ref = _reference(robot, scenario)
    notes: list[str] = []
    if m.kind == "joint":
        q_cmd = joint_path(time, m.duration, m.waypoints, m.time_scaling)
        n_t = len(time)
        return Plan(time, q_cmd, None, np.zeros(n_t, bool), np.zeros(n_t, bool), ("joint",) * n_t)
    if m.kind == "branch_tour":
        return _branch_tour(robot, scenario, time, ref)

    targets = _targets(scenario, time)
    q, valid, labels, ordered = _candidates(robot, targets, ref)
    if scenario.ik_policy == "branch":
        if not ordered or scenario.ik_branch not in labels:
            raise ScenarioError(
                scenario.path,
                "ik.branch",
                f"expected one of the robot's IK branches ({', '.join(labels)}), "
                f"got {scenario.ik_branch!r}",
            )
        keep = np.array([lab == scenario.ik_branch for lab in labels])
        valid = valid & keep
    elif scenario.ik_policy == "collision_free":
        flat = valid.reshape(-1)
        hits = np.zeros_like(flat)
        if flat.any():
            hits[flat] = sim.collisions(q.reshape(-1, robot.dof)[flat])
        hits = hits.reshape(valid.shape)
        first = np.flatnonzero(valid[0])
        if len(first):
            order = first[np.argsort(_distance(q[0, first], ref))]
            blocked = [labels[j] for j in order if hits[0, j]]
            free = [labels[j] for j in order if not hits[0, j]]
            notes.append(
                f"first sample: branches by distance {', '.join(labels[j] for j in order)}; "
                f"in collision: {', '.join(blocked) or 'none'}; "
                f"taken: {free[0] if free else 'none'}"
            )
        valid = valid & ~hits
    q_cmd, unreachable, branch, events = _follow(time, q, valid, labels, ref)
    return Plan(
        time, q_cmd, targets, ~unreachable, unreachable, tuple(branch), tuple(events), tuple(notes)
    )


def _branch_tour(robot: Robot, scenario: Scenario, time: FloatArray, ref: FloatArray) -> Plan:
    """Dwell on every IK branch of one pose in turn, moving between them in joint space."""
    m = scenario.motion
    target = m.pose_array()[0]
    sol = robot.ik(target, q_ref=ref)
    if not len(sol.q):
        raise ScenarioError(scenario.path, "path.pose", "no IK solution within the joint limits")
    n_b = len(sol.q)
    # Segments: dwell, move, dwell, ..., dwell: 2 n_b - 1 of equal length.
    n_seg = 2 * n_b - 1
    seg_len = m.duration / n_seg
    u = np.clip(time / seg_len, 0.0, n_seg - 1e-12)
    seg = np.floor(u).astype(int)
    tau = u - seg
    idx_from = seg // 2
    moving = seg % 2 == 1
    s = np.where(moving, time_scale(tau, m.time_scaling), 0.0)[:, None]
    q_from = sol.q[idx_from]
    q_to = sol.q[np.minimum(idx_from + 1, n_b - 1)]
    q_cmd = q_from * (1.0 - s) + q_to * s
    settle = scenario.tolerances.settle
    dwell_start = np.where(seg == 0, 0.0, seg * seg_len)
    task = ~moving & ((time - dwell_start >= settle) | (seg == 0))
    labels = [sol.branches[i] for i in idx_from]
    events = [
        Event(
            float(k * 2 * seg_len - seg_len),
            "branch_switch",
            f"{sol.branches[k - 1]} -> {sol.branches[k]}",
        )
        for k in range(1, n_b)
    ]
    notes = (f"branches visited: {', '.join(sol.branches)}",)
    targets = np.broadcast_to(target, (len(time), 4, 4)).copy()
    return Plan(
        time, q_cmd, targets, task, np.zeros(len(time), bool), tuple(labels), tuple(events), notes
    )


# ---------------------------------------------------------------------------------------
# Comparison


def _settled_mask(time: FloatArray, events: tuple[Event, ...], settle: float) -> np.ndarray:
    """Samples at least ``settle`` seconds after the start and after every discontinuity."""
    mask = time >= settle
    for e in events:
        mask &= ~((time >= e.time) & (time < e.time + settle))
    return mask


def manipulability(jac: FloatArray) -> FloatArray:
    """Yoshikawa's measure: the product of the Jacobian's singular values, ``(T,)``."""
    return np.prod(np.linalg.svd(jac, compute_uv=False), axis=-1)


def _rms(x: FloatArray) -> float:
    return float(np.sqrt(np.mean(x * x))) if len(x) else 0.0


def _max(x: FloatArray) -> float:
    return float(np.max(x)) if len(x) else 0.0


# ---------------------------------------------------------------------------------------
# Running


def run_scenario(
    scenario: Scenario,
    logs: Path | None = Path("logs"),
    *,
    spawn: bool = False,
) -> ScenarioResult:
    """Run one scenario end to end and write ``logs/<name>.rrd`` (``logs=None``: no file).

    Raises:
        ScenarioError: the scenario cannot be run as written (e.g. an unknown branch).
        SimulationError: MuJoCo diverged.
    """
    if scenario.linkage:
        from kinsim.runner_linkage import run_linkage_scenario  # type: ignore[import-untyped]

        return run_linkage_scenario(scenario, logs, spawn=spawn)
    return _run_serial(scenario, logs, spawn=spawn)


def _run_serial(scenario: Scenario, logs: Path | None, *, spawn: bool) -> ScenarioResult:
    from kinsim.mjcf import SimSettings
    from kinsim.record import geoms_from_model
    from kinsim.sim import Simulation

    start = _time.perf_counter()
    robot = load_robot(scenario.robot)
    settings = SimSettings(**scenario.sim)
    sim = Simulation(robot, settings, scenario.obstacles)
    time = sample_times(scenario.motion.duration, settings.timestep)
    p = plan(robot, scenario, time, sim)

    # Commanded velocities by differences; zero across discontinuities (a jump is no speed).
    qd_cmd = (
        np.gradient(p.q_cmd, settings.timestep, axis=0) if len(time) > 1 else np.zeros_like(p.q_cmd)
    )
    steps = np.abs(np.diff(p.q_cmd, axis=0)).max(axis=1) if len(time) > 1 else np.zeros(0)
    jumps = np.flatnonzero(steps > _JUMP)
    qd_cmd[jumps] = 0.0
    qd_cmd[np.minimum(jumps + 1, len(time) - 1)] = 0.0
    trace = sim.run(time, p.q_cmd, qd_cmd)

    # consistency: every frame site and the tool site against FK of the simulated qpos
    n_frames = robot.dof + 1
    sites = trace.site_poses
    cons_frames = pose_error(sites[:, :n_frames], robot.fk_all(trace.qpos))
    cons_tool = pose_error(sites[:, n_frames], robot.fk(trace.qpos))
    # tracking: simulated tool against FK of the commands; task: against the target
    cmd_tool = robot.fk(p.q_cmd)
    track = pose_error(sites[:, n_frames], cmd_tool)
    settled = _settled_mask(time, p.events, scenario.tolerances.settle)
    task = None
    if p.targets is not None:
        on_target = pose_error(sites[:, n_frames], p.targets).position
        task = np.where(p.task_mask, on_target, np.nan)
    measured = Measured(
        consistency=np.maximum(cons_frames.position.max(axis=1), cons_tool.position),
        consistency_rot=np.maximum(cons_frames.rotation.max(axis=1), cons_tool.rotation),
        tracking=track.position,
        tracking_rot=track.rotation,
        task=task,
        judged=settled,
        task_judged=p.task_mask & settled,
    )
    return conclude(
        scenario,
        robot.name,
        time,
        measured,
        p.unreachable,
        p.events,
        p.notes,
        p.branch[0] if p.branch else "",
        {
            "joint_names": robot.joint_names,
            "q_cmd": p.q_cmd,
            "q_sim": trace.qpos,
            "body_names": tuple(trace.body_names),
            "body_poses": trace.body_poses,
            "geoms": geoms_from_model(sim.model),
            "target_path": None if p.targets is None else p.targets[:, :3, 3],
            "tool_cmd": cmd_tool[:, :3, 3],
            "tool_sim": sites[:, n_frames, :3, 3],
            "manipulability": manipulability(robot.jacobian(trace.qpos)),
        },
        logs,
        spawn,
        start,
    )


@dataclass(frozen=True)
class Measured:
    """The error series of one run, and the samples each verdict looks at."""

    consistency: FloatArray
    """(T,) simulated sites against the analytic model of the simulated joints [m]."""
    tracking: FloatArray
    """(T,) simulated tool against the commanded pose [m]."""
    tracking_rot: FloatArray
    """(T,) rotation part of tracking [rad]."""
    task: FloatArray | None
    """(T,) simulated tool against the target [m], NaN where there is no target (e.g.
    unreachable samples); None without a Cartesian target."""
    judged: np.ndarray
    """(T,) bool: samples the tracking verdict looks at (settled)."""
    task_judged: np.ndarray
    """(T,) bool: samples the task verdict looks at (settled, on target, reachable)."""
    consistency_rot: FloatArray | None = None
    """(T,) rotation part of consistency [rad], where the model has orientations."""


def conclude(
    scenario: Scenario,
    robot_name: str,
    time: FloatArray,
    err: Measured,
    unreachable: np.ndarray,
    events: tuple[Event, ...],
    notes: tuple[str, ...],
    start_branch: str,
    arrays: dict[str, Any],
    logs: Path | None,
    spawn: bool,
    start: float,
) -> ScenarioResult:
    """Verdict against the tolerances, the recording, and the result of a finished run.

    ``arrays`` holds the remaining fields of :class:`kinsim.record.RunData` (joints, bodies,
    geometry, tool paths, manipulability).
    """
    from kinsim.record import RunData, write_recording

    tol = scenario.tolerances
    reasons: list[str] = []
    cmax = float(err.consistency.max())
    crot = 0.0 if err.consistency_rot is None else float(err.consistency_rot.max())
    if max(cmax, crot) > tol.consistency:
        reasons.append(f"consistency {max(cmax, crot):.3g} > {tol.consistency:.3g}")
    tmax = _max(err.tracking[err.judged])
    rmax = _max(err.tracking_rot[err.judged])
    if tmax > tol.tracking:
        reasons.append(f"tracking {tmax * 1e3:.3f} mm > {tol.tracking * 1e3:.3f} mm")
    if rmax > tol.tracking_rot:
        reasons.append(
            f"tracking {math.degrees(rmax):.4f} deg > {math.degrees(tol.tracking_rot):.4f} deg"
        )
    errors: dict[str, FloatArray] = {
        "consistency": err.consistency,
        "tracking": err.tracking,
        "tracking_rot": err.tracking_rot,
    }
    task_max = math.nan
    if err.task is not None:
        errors["task"] = err.task
        task_max = _max(err.task[err.task_judged])
        if task_max > tol.task:
            reasons.append(f"task error {task_max * 1e3:.3f} mm > {tol.task * 1e3:.3f} mm")
    n_fail = int(unreachable.sum())
    verdict = "fail" if reasons else ("unreachable" if n_fail else "pass")
    if n_fail and scenario.expect == "pass":
        reasons.append(f"{n_fail} samples unreachable")
    summary: dict[str, float | int | str] = {
        "scenario": scenario.name,
        "robot": robot_name,
        "steps": len(time),
        "verdict": verdict,
        "expected": scenario.expect,
        "max_consistency": cmax,
        "max_tracking": tmax,
        "rms_tracking": _rms(err.tracking[err.judged]),
        "max_tracking_rot": rmax,
        "rms_tracking_rot": _rms(err.tracking_rot[err.judged]),
        "max_task": task_max,
        "ik_failures": n_fail,
        "branch_switches": sum(e.kind == "branch_switch" for e in events),
        "notes": " | ".join(notes),
    }
    data = RunData(
        scenario=scenario.name,
        robot=robot_name,
        scenario_source=scenario.source,
        time=time,
        errors=errors,
        events=tuple(events),
        summary=summary,
        **arrays,
    )
    record_time, recording = 0.0, ""
    if logs is not None:
        t0 = _time.perf_counter()
        recording = str(write_recording(data, Path(logs) / f"{scenario.name}.rrd", spawn=spawn))
        record_time = _time.perf_counter() - t0
    return ScenarioResult(
        name=scenario.name,
        robot=robot_name,
        steps=len(time),
        expected=scenario.expect,
        verdict=verdict,
        max_consistency=cmax,
        max_tracking=tmax,
        rms_tracking=float(summary["rms_tracking"]),
        max_tracking_rot=rmax,
        rms_tracking_rot=float(summary["rms_tracking_rot"]),
        max_task=task_max,
        ik_failures=n_fail,
        branch_switches=int(summary["branch_switches"]),
        wall_time=_time.perf_counter() - start,
        record_time=record_time,
        recording=recording,
        reasons=tuple(reasons),
        notes=tuple(notes),
        start_branch=start_branch,
        events=tuple(events),
        data=data,
    )


def summary_table(results: list[ScenarioResult]) -> str:
    """The end-of-run table, one row per scenario."""
    head = (
        f"{'scenario':<24} {'robot':<11} {'steps':>6} {'consist[m]':>10} {'trk max':>8} "
        f"{'trk rms':>8} {'trk max':>8} {'trk rms':>8} {'task':>8} {'IK':>4} "
        f"{'verdict':<12} {'wall':>6}"
    )
    units = (
        f"{'':<24} {'':<11} {'':>6} {'':>10} {'[mm]':>8} {'[mm]':>8} {'[deg]':>8} {'[deg]':>8} "
        f"{'[mm]':>8} {'fail':>4} {'':<12} {'[s]':>6}"
    )
    lines = [head, units]
    for r in results:
        deg = 180.0 / math.pi
        task = "-" if math.isnan(r.max_task) else f"{r.max_task * 1e3:8.3f}"
        verdict = r.verdict if r.ok else f"{r.verdict}(!{r.expected})"
        lines.append(
            f"{r.name:<24} {r.robot:<11} {r.steps:>6} {r.max_consistency:>10.2e} "
            f"{r.max_tracking * 1e3:>8.3f} {r.rms_tracking * 1e3:>8.3f} "
            f"{r.max_tracking_rot * deg:>8.4f} {r.rms_tracking_rot * deg:>8.4f} {task:>8} "
            f"{r.ik_failures:>4} {verdict:<12} {r.wall_time:>6.2f}"
        )
    return "\n".join(lines)


__all__ = ["Plan", "ScenarioResult", "manipulability", "plan", "run_scenario", "summary_table"]
