"""A run as a stream: plan, simulate, measure and judge a path in pieces of at most
:data:`CHUNK_STEPS` samples, handing each piece to its sinks (a recording, a baseline,
the arrays in memory) and keeping nothing of it afterwards: memory does not grow with
the duration of a run.

The pieces join without a seam: planning carries its state (:class:`.plan.PlanStream`), the
simulation its state (:class:`~kinsim.physics.rollout.Stepper`), the commanded
velocities and the feed-forward are differentiated over a window two samples wider on
each side, and the verdict is gathered exactly (:class:`~kinsim.scenario.verdict.Tally`).
A run's figures, series and verdict are the same, bit for bit, whatever the piece size
(``tests/scenario/test_stream.py``).

Past the ~500-line guide on purpose: a run's pipeline (planning, simulation, measures,
rates and the world, judged at the end) is one loop whose pieces share their state.
"""

from __future__ import annotations

import sys
import threading
import time as _time
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import Future, ThreadPoolExecutor
from contextlib import AbstractContextManager, contextmanager, nullcontext
from dataclasses import dataclass, replace

import numpy as np

from kinsim.errors import SimulationError
from kinsim.model.transforms import FloatArray
from kinsim.physics.geoms import geoms_from_model
from kinsim.physics.harness import Simulation
from kinsim.physics.rig import SimTrace, world_points
from kinsim.physics.rollout import Stepper
from kinsim.physics.world import Clearance
from kinsim.scenario.events import Event
from kinsim.scenario.measure import measure, velocities
from kinsim.scenario.physical import PREFLIGHT_STRIDE, Preflight, TorqueTally, WorldTally
from kinsim.scenario.pieces import RunChunk, RunHeader, Sink
from kinsim.scenario.plan import Plan, PlanStream
from kinsim.scenario.rates import (
    WINDOW,
    RateTally,
    SimulatedRates,
    commanded_window,
    tool_rates,
)
from kinsim.scenario.result import ScenarioResult
from kinsim.scenario.spec import Scenario
from kinsim.scenario.unreached import Unreached
from kinsim.scenario.verdict import Findings, Measured, Tally, Verdict, judge

CHUNK_STEPS = 4096
"""Samples of the largest piece of a run (~10 kB a sample in flight: poses, solutions)."""
FIRST_STEPS = 1024
"""Samples of a run's first pieces: they grow to :data:`CHUNK_STEPS` along a long run
and shrink again towards its end (:func:`piece_size`)."""
HALO = WINDOW
"""Samples of commands beyond each end of a piece that its feed-forward (two) and its
rates (three: the jerk) need."""

__all__ = ["CHUNK_STEPS", "FIRST_STEPS", "Progress", "piece_size", "stream_run"]

Progress = Callable[[int, int], None]
"""Called after each piece with the samples done and the samples of the run."""


def stream_run(
    scenario: Scenario,
    sim: Simulation | None = None,
    sinks: Sequence[Sink] = (),
    *,
    chunk: int = CHUNK_STEPS,
    progress: Progress | None = None,
) -> ScenarioResult:
    """Run one scenario end to end in pieces of at most ``chunk`` samples
    (:func:`piece_size`), feeding ``sinks``.

    A run that MuJoCo cannot finish (it diverged) is a result too: verdict ``fail`` with
    the reason, and every sink aborted.

    Raises:
        ScenarioError: the scenario cannot be run as written (e.g. an unknown branch).
    """
    start = _time.perf_counter()
    if sim is None:
        sim = Simulation(scenario.simulated, scenario.sim, scenario.obstacles)
    n_t = round(scenario.motion.duration / scenario.sim.timestep) + 1
    run = _Pipeline(scenario, sim, n_t, max(HALO + 1, int(chunk)))
    header = RunHeader(
        scenario=scenario,
        mechanism=sim.mechanism,
        steps=n_t,
        timestep=scenario.sim.timestep,
        joint_names=tuple(sim.mechanism.actuated_names),
        body_names=tuple(sim.body_names),
        geoms=geoms_from_model(sim.model),
        has_target=scenario.motion.kind != "joint",
    )
    begun: list[Sink] = []
    try:
        for s in sinks:
            s.begin(header)
            begun.append(s)
        for piece in run:
            for s in sinks:
                s.add(piece)
            if progress is not None:
                progress(piece.start + len(piece.time), n_t)
    except SimulationError as exc:
        for s in begun:
            s.abort()
        verdict = run.verdict(Findings(diverged=_divergence(scenario, exc)))
        return ScenarioResult(
            scenario.name,
            scenario.mechanism.name,
            n_t,
            verdict,
            wall_time=_time.perf_counter() - start,
        )
    except BaseException:
        for s in begun:
            s.abort()
        raise
    motion: dict[str, float] = {}
    if run.rates is not None:
        motion = run.rates.figures()
    result = ScenarioResult(
        scenario.name,
        sim.mechanism.name,
        n_t,
        run.verdict(run.findings()),
        notes=tuple(run.plans.notes),
        start_branch=run.start_branch,
        events=tuple(run.plans.events),
        workspace=run.unreached.notes(scenario.mechanism),
        motion=motion,
        wall_time=_time.perf_counter() - start,
    )
    for s in sinks:
        s.end(result)
    return replace(result, wall_time=_time.perf_counter() - start)


def piece_size(k0: int, n_t: int, chunk: int) -> int:
    """Samples of the piece that starts at sample ``k0`` of a run of ``n_t``, pieces at
    most ``chunk`` long.

    A piece costs a fixed overhead (a few hundred small numpy and Python calls, ~1 ms)
    besides its samples, so long pieces are cheaper a step; but the first two pieces are
    planned before MuJoCo starts and the last one is judged after it stopped, with
    nothing alongside: short pieces there. So a piece is as long as what came before it
    and a quarter of what is left, within ``FIRST_STEPS .. chunk`` (``chunk`` alone
    where it is the smaller). The run is the same, bit for bit, whatever its pieces.
    """
    first = min(chunk, FIRST_STEPS)
    return max(first, min(chunk, k0, (n_t - k0) // 4))


def _halve_cores() -> int | None:
    """Run the calling thread's threaded kernels on half the cores; the thread's count
    before (None where no kernel is loaded: nothing to share).

    A run keeps two threads busy: this one plans (IK), differentiates and tallies while a
    second steps MuJoCo and measures. Each launching numba's kernels on every core made
    four threads fight for two cores (and a threaded launch costs more than a piece's
    small kernels gain from it); with half the cores each, they run side by side. numba's
    thread count is per thread.
    """
    numba = sys.modules.get("numba")
    if numba is None:
        return None
    before = int(numba.get_num_threads())
    numba.set_num_threads(max(1, numba.config.NUMBA_NUM_THREADS // 2))
    return before


@contextmanager
def _cores_halved() -> Iterator[None]:
    """:func:`_halve_cores` for the calling thread while the context lasts."""
    before = _halve_cores()
    try:
        yield
    finally:
        if before is not None:
            sys.modules["numba"].set_num_threads(before)


class _Pipeline:
    """The pieces of one run, in order (iterate once)."""

    def __init__(self, scenario: Scenario, sim: Simulation, n_t: int, chunk: int) -> None:
        self.scenario, self.sim, self.n_t, self.chunk = scenario, sim, n_t, chunk
        self.world = sim.world()
        self._clearance = (
            None if self.world is None else self.world.stream(scenario.tolerances.clearance)
        )
        self.plans = (
            PlanStream(scenario, n_t)
            if self.world is None
            else PlanStream(scenario, n_t, sim.collisions, self.world.copy())
        )
        self.tally = Tally()
        motors = sim.torque_limits
        self.torque_tally = (
            TorqueTally(sim.actuated_names, motors, sim.force_units)
            if np.isfinite(motors).any()
            else None
        )
        self.preflight = (
            None if self.torque_tally is None else Preflight(sim, self.torque_tally.unit)
        )
        self.world_tally = (
            None
            if self.world is None
            else WorldTally(self.world.pair_names, scenario.tolerances.clearance)
        )
        self.unreached = Unreached()
        self.start_branch = ""
        self._stepper: Stepper | None = None  # made by the first piece, on the physics thread
        self._numba = threading.Lock()
        # Rates of serial robots: commanded through the planning model, simulated through
        # the plant (they differ in a sweep's perturbed table).
        self.rates: RateTally | None = None
        self._sim_rates: SimulatedRates | None = None
        planned, plant = scenario.mechanism, sim.mechanism
        planned_chain, plant_chain = planned.chain, plant.chain
        if planned_chain is not None and plant_chain is not None:
            limits = None if scenario.rate_limits is None else np.array(scenario.rate_limits)
            self.rates = RateTally(limits, planned_chain.joint_names, planned_chain.prismatic)
            self._sim_rates = SimulatedRates(plant_chain, scenario.sim.timestep)

    def findings(self) -> Findings:
        """What the world and rate checks found, for the verdict."""
        figures: dict[str, float | str] = {}
        world: tuple[str, ...] = ()
        if self.world_tally is not None:
            figures |= self.world_tally.figures
            world = self.world_tally.reasons()
        torque: tuple[str, ...] = ()
        if self.torque_tally is not None:
            figures |= self.torque_tally.figures
            torque = self.torque_tally.reasons()
            if self.preflight is not None:
                torque = (*self.preflight.reasons(), *torque)
        rates = () if self.rates is None else tuple(self.rates.reasons())
        return Findings(
            world=world,
            torque=torque,
            rates=rates,
            figures=figures,
            solver=self.plans.solver_check,
        )

    def verdict(self, findings: Findings) -> Verdict:
        """The run's verdict (:func:`~kinsim.scenario.verdict.judge`): its tally so far
        and ``findings``."""
        sc = self.scenario
        events = tuple(self.plans.events)
        return judge(self.tally, sc.tolerances, sc.expect, events, findings, task=sc.mechanism.task)

    def _plan(self, k0: int) -> Plan | None:
        if k0 >= self.n_t:
            return None
        k1 = min(k0 + piece_size(k0, self.n_t, self.chunk), self.n_t)
        with self._compiled():
            return self.plans(np.arange(k0, k1, dtype=np.float64) * self.scenario.sim.timestep)

    def _compiled(self) -> AbstractContextManager[object]:
        """Held around work that may run numba's threaded kernels (IK here, compiled FK in
        the measures): two threads may launch them at once only under a thread-safe
        threading layer (OpenMP, TBB); numba's own fallback (workqueue) aborts on it."""
        numba = sys.modules.get("numba")
        if numba is None:
            return nullcontext()
        try:
            layer = numba.threading_layer()
        except ValueError:  # no threaded kernel has run yet
            return self._numba
        return nullcontext() if layer in ("omp", "tbb") else self._numba

    def __iter__(self) -> Iterator[RunChunk]:
        """The pieces in order. A second thread takes piece ``c`` from its commands to its
        measures (its feed-forward and preflight, then MuJoCo's steps; it releases the GIL
        while MuJoCo steps) while this one differentiates it (its commanded rates), judges
        and hands out piece ``c - 1`` and plans ahead (IK mostly): the two threads carry
        about the same work a step (~7 us each of CPU on the PUMA circle)."""
        # The first two pieces are planned before MuJoCo starts, on half the cores too:
        # a few ms more than on all of them, and a first run on an empty cache compiles
        # one kernel for its IK, not two (geometric._threaded: ~3 s).
        with _cores_halved():
            cur = self._plan(0)
            assert cur is not None
            nxt = self._plan(len(cur.time))
        self.start_branch = cur.branch[0] if cur.branch else ""
        first = None if cur.targets is None else cur.targets[0]
        tail = np.zeros((0, cur.commands.shape[1]))
        done: tuple[Plan, Future[Simulated], int, _CmdRates] | None = None
        k0 = 0
        with (
            _cores_halved(),
            ThreadPoolExecutor(max_workers=1, initializer=_halve_cores) as physics,
        ):
            while cur is not None:
                k1 = k0 + len(cur.time)
                bad = ~np.all(np.isfinite(cur.commands), axis=1)
                if bad.any():
                    raise SimulationError(
                        "commands are not finite", float(cur.time[np.argmax(bad)])
                    )
                # One thread, so the pieces are stepped in order, each from the last state.
                events = tuple(self.plans.events)  # all that can touch this piece
                job = physics.submit(self._simulate, cur, nxt, tail, k0, events, first)
                with self._compiled():  # here, while MuJoCo steps the piece
                    rates = self._commanded_rates(cur, nxt, tail)
                if done is not None:
                    yield self._finish(*done)
                done = (cur, job, k0, rates)
                tail = np.concatenate([tail, cur.commands])[-HALO:]
                after = None if nxt is None else self._plan(k1 + len(nxt.time))
                cur, nxt, k0 = nxt, after, k1
            if done is not None:
                yield self._finish(*done)

    def _drive(
        self, cur: Plan, nxt: Plan | None, tail: FloatArray, k0: int, k1: int
    ) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Velocity setpoints, accelerations and feed-forward of a piece, from its commands
        and :data:`HALO` samples either side (exact as if the path were differentiated
        whole)."""
        sim, n_t, dt = self.sim, self.n_t, self.scenario.sim.timestep
        ahead = np.zeros((0, tail.shape[1])) if nxt is None else nxt.commands[:HALO]
        window = np.concatenate([tail, cur.commands, ahead])
        w0 = k0 - len(tail)
        qd_w = velocities(window, dt)
        # qd on [k0 - 1, k1 + 1) is exact there; its derivative then on [k0, k1).
        lo, hi = max(k0 - 1, 0) - w0, min(k1 + 1, n_t) - w0
        qd_x = qd_w[lo:hi]
        steps_x = np.arange(len(qd_x), dtype=np.float64)  # only its length is used
        _, ff_x = sim.feedforward(steps_x, window[lo:hi][None], qd_x[None])
        qdd_x = np.gradient(qd_x, dt, axis=0) if len(qd_x) > 1 else np.zeros_like(qd_x)
        a = k0 - (w0 + lo)
        n = len(cur.time)
        return qd_x[a : a + n], qdd_x[a : a + n], ff_x[0, a : a + n]

    def _commanded_rates(self, cur: Plan, nxt: Plan | None, tail: FloatArray) -> _CmdRates:
        """Commanded joint rates and the tool's speed, acceleration and jerk of a piece,
        differentiated over :data:`WINDOW` samples either side (as if the path were
        differentiated whole); None for a closed chain."""
        chain = self.scenario.mechanism.chain
        if self.rates is None or chain is None:
            return None
        ahead = np.zeros((0, tail.shape[1])) if nxt is None else nxt.commands[:WINDOW]
        window = np.concatenate([tail, cur.commands, ahead])
        n, first, dt = len(cur.time), len(tail), self.scenario.sim.timestep
        qd, qdd, qddd = commanded_window(window, 0, len(window), dt)
        speed, acc, jerk = tool_rates(chain, window, qd, qdd, dt)
        piece = slice(first, first + n)
        return (qd[piece], qdd[piece], qddd[piece]), (speed[piece], acc[piece], jerk[piece])

    def _simulate(
        self,
        cur: Plan,
        nxt: Plan | None,
        tail: FloatArray,
        k0: int,
        events: tuple[Event, ...],
        first: FloatArray | None,
    ) -> Simulated:
        """Drive, step and measure a piece (on the physics thread, pieces in order: MuJoCo
        and numpy's loops run there without the GIL while planning goes on)."""
        sim = self.sim
        k1 = k0 + len(cur.time)
        final = nxt is None
        with self._compiled():
            qd, qdd, ff = self._drive(cur, nxt, tail, k0, k1)
            if self.preflight is not None:
                settle = self.scenario.tolerances.settle
                away = _away_from_events(cur.time, events, settle, self.scenario.sim.timestep)
                away &= (k0 + np.arange(len(cur.time))) % PREFLIGHT_STRIDE == 0
                self.preflight.add(cur.time[away], cur.commands[away], qd[away], qdd[away])
        if self._stepper is None:
            self._stepper = sim.stepper(float(cur.time[0]), cur.commands[0], qd[0], first)
        stepper = self._stepper
        out = stepper.advance(cur.time, sim.controls(cur.commands[None], ff[None]), final)
        trace = sim.traces(cur.time, cur.commands[None], ff[None], out)[0]
        if final:
            sim.sync_data(stepper.batch, cur.commands[-1], ff[-1])
        with self._compiled():
            measured, out_cmd, out_sim = measure(
                sim, self.scenario, replace(cur, events=events), trace
            )
        clear = None if self._clearance is None else self._clearance(trace.qpos)
        return Simulated(trace, measured, out_cmd, out_sim, events, clear)

    def _finish(
        self,
        cur: Plan,
        job: Future[Simulated],
        k0: int,
        rates: _CmdRates,
    ) -> RunChunk:
        """Judge a simulated piece (``rates``: its commanded rates) and hand it out."""
        mech = self.sim.mechanism
        done = job.result()
        measured, trace = done.measured, done.trace
        self.tally.add(measured, cur.unreachable, cur.time)
        series: dict[str, FloatArray] = {}
        physical: dict[str, FloatArray] = {}
        judged = {
            "tracking": measured.judged,
            "tracking_rot": measured.judged,
            "task": measured.task_judged,
            "task_rot": measured.task_judged,
        }
        if self.torque_tally is not None and trace.torque_needed is not None:
            # A discontinuity of the commands (a branch switch, a held unreachable stretch)
            # asks an infinite torque by construction: its settle window is not judged,
            # as for tracking (the events say where they are).
            sc = self.scenario
            keep = _away_from_events(cur.time, done.events, sc.tolerances.settle, sc.sim.timestep)
            physical["torque_ratio"] = self.torque_tally.add(cur.time, trace.torque_needed, keep)
            judged["torque_ratio"] = keep
        if done.clearance is not None and self.world_tally is not None:
            clear = done.clearance
            # The smallest distance from evaluated samples (the others are proven clear).
            self.world_tally.add(
                cur.time, np.where(clear.exact, clear.distance, np.inf), clear.pair, clear.distance
            )
            # Recorded as a depth (its worst is its largest, as for the errors): the
            # negated distance, a bound where a sample was proven clear unevaluated.
            physical["penetration"] = -clear.distance
            judged["penetration"] = clear.exact
        if rates is not None and self.rates is not None and self._sim_rates is not None:
            joints, tool = rates
            sim_tool = self._sim_rates.add(trace.actuated, trace.qvel)[3:]
            self.rates.add(cur.time, joints, tool, sim_tool)
            names = ("tool_speed", "tool_acc", "tool_jerk")
            series = {f"{k}_cmd": v for k, v in zip(names, tool, strict=True)}
            series |= {f"{k}_sim": v for k, v in zip(names, sim_tool, strict=True)}
        target_path = None if cur.targets is None else world_points(mech, cur.targets)
        if target_path is not None:
            # Where the workspace ends, not where a user's IK function failed.
            outside = self.plans.beyond_workspace(cur.unreachable, k0)
            self.unreached.add(cur.time, target_path, outside)
        errors = {
            "consistency": measured.consistency,
            "tracking": measured.tracking,
            "tracking_rot": measured.tracking_rot,
        }
        if measured.task is not None:
            errors["task"] = measured.task
        if measured.task_rot is not None:
            errors["task_rot"] = measured.task_rot
        errors |= physical
        return RunChunk(
            start=k0,
            time=cur.time,
            q_cmd=cur.commands,
            q_sim=trace.actuated,
            body_poses=trace.body_poses,
            target_path=target_path,
            tool_cmd=world_points(mech, done.out_cmd),
            tool_sim=world_points(mech, done.out_sim),
            errors=errors,
            config=self.sim.rig.config(trace),
            mechanism=mech,
            events=done.events,
            rates=series,
            judged=judged,
        )


_CmdRates = tuple[tuple[FloatArray, ...], tuple[FloatArray, ...]] | None
"""A piece's commanded joint rates and tool rates (None for a closed chain)."""


@dataclass(frozen=True)
class Simulated:
    """A piece stepped and measured: its trace, errors and outputs."""

    trace: SimTrace
    measured: Measured
    out_cmd: FloatArray
    out_sim: FloatArray
    events: tuple[Event, ...]
    clearance: Clearance | None = None


def _away_from_events(
    time: FloatArray, events: tuple[Event, ...], settle: float, dt: float
) -> np.ndarray:
    """``(T,)`` bool: samples outside the ``settle`` window after every event, and the
    :data:`HALO` samples (``dt`` [s] apart) before it that the differentiated feed-forward
    reaches."""
    keep = np.ones(len(time), dtype=bool)
    for e in events:
        keep &= ~((time >= e.time - HALO * dt - 1e-12) & (time < e.time + settle))
    return keep


def _divergence(scenario: Scenario, exc: SimulationError) -> str:
    """Why a run MuJoCo could not finish failed, and what to change, in one line."""
    where = f" at joint {exc.joint}" if exc.joint else ""
    what = f"MuJoCo {exc.warning}" if exc.warning else str(exc)
    return (
        f"{scenario.path}: the simulation diverged ({what}) at t = {exc.time:.6g} s{where}: "
        "lower sim.timestep or sim.bandwidth, or give the path more time"
    )
