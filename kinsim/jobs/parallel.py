"""Many runs on every core: scenarios run whole on a pool of worker processes.

:func:`run_all` runs prepared scenarios one after another in this process (``jobs=1``),
or on a :class:`~kinsim.jobs.pool.WorkerPool` of ``jobs`` processes. A worker reloads its
scenario from its file, runs it exactly as a serial run would, writes its recording, and
sends its progress to the parent piece by piece; the results come back in the order
given, the same figures and verdicts as a serial run.

The workers start before the scenarios are checked (:func:`early_pool`: ``kinsim run``
opens it first), each loading what a run needs
(:func:`~kinsim.jobs.pool.warm_worker`), so that their start-up overlaps the parent's
checks; they compile and check the models themselves, side by side
(:func:`prepare_on`), each keeping what it compiled for a run it then gets; the runs are
handed out longest first (by steps), so the last one to start is a short one.
"""

from __future__ import annotations

import logging
import queue
import threading
import warnings
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import Future
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from kinsim.errors import KinsimError, RemoteError
from kinsim.jobs.pool import WorkerPool, cores, send_progress, task_scope

if TYPE_CHECKING:  # a worker imports this module before it may load numba
    from kinsim.jobs.preflight import Estimate, Prepared
    from kinsim.physics.harness import Simulation
    from kinsim.scenario.result import ScenarioResult
    from kinsim.scenario.spec import Scenario

Report = Callable[[str, int, int], None]
"""Progress of one run: its name, the samples done, the samples of the run."""

AUTO_PARALLEL_STEPS = 400_000
"""Steps of all runs together above which ``kinsim run`` uses every core by default: a
worker process takes 2-3 s to start (MuJoCo, Rerun, the compiled IK), which shorter
batches would not win back."""


def default_jobs(steps: int, runs: int) -> int:
    """Processes for ``runs`` runs of ``steps`` steps in all, when ``-j`` is not given."""
    return min(cores(), runs) if steps >= AUTO_PARALLEL_STEPS else 1


@dataclass(frozen=True)
class Task:
    """One run for a worker: the scenario's file and how to run it."""

    path: str
    name: str
    logs: str | None
    keep: str
    workspace: bool = False
    ik: str | None = None
    """A user's IK function to solve with (``kinsim run --ik``), or None."""


CHECKED_KEPT = 16
"""Compiled simulations a worker keeps from its checks for the runs it gets (each a few MB)."""
_CHECKED: dict[tuple[str, str | None], Simulation] = {}  # the worker's, by (file, --ik)


def _load(path: str, ik: str | None) -> Scenario:
    """A worker's scenario: reloaded from its file (the parent checked it), ``ik`` given."""
    from kinsim.scenario.load import load_scenario
    from kinsim.scenario.tables import with_solver

    try:
        scenario = load_scenario(path)
        return scenario if ik is None else with_solver(scenario, ik)
    except KinsimError as exc:
        raise RemoteError(str(exc)) from None


def check_task(path: str, ik: str | None) -> Estimate:
    """Compile and check one scenario's model in a worker
    (:func:`kinsim.jobs.preflight.estimate`), keeping it for a run of it there."""
    with task_scope():
        from kinsim.jobs.preflight import estimate
        from kinsim.physics.harness import Simulation

        logging.getLogger("absl").setLevel(logging.CRITICAL)
        sc = _load(path, ik)
        try:
            sim = Simulation(sc.simulated, sc.sim, sc.obstacles)
            est = estimate(sc, sim)
        except KinsimError as exc:
            raise RemoteError(str(exc)) from None
        if len(_CHECKED) >= CHECKED_KEPT:
            del _CHECKED[next(iter(_CHECKED))]
        _CHECKED[(path, ik)] = sim
        return est


def prepare_on(
    pool: WorkerPool, scenarios: list[Scenario], logs: Path | None, ik: str | None = None
) -> list[Prepared]:
    """:func:`kinsim.jobs.preflight.prepare` of a batch to run on ``pool``: the same
    checks with the same words, each model compiled and checked by a worker, side by side
    and longest first (the worker keeps it for a run it then gets), none in this process;
    a problem is the first in the order given."""
    from kinsim.jobs.preflight import (
        Prepared,
        check_disk,
        check_logs,
        check_mechanism,
        check_memory,
        check_names,
    )
    from kinsim.model.memory import available_bytes

    check_names(scenarios)
    if logs is not None:
        check_logs(logs)
    for sc in scenarios:
        check_mechanism(sc)
    steps = [round(sc.motion.duration / sc.sim.timestep) + 1 for sc in scenarios]
    order = sorted(range(len(scenarios)), key=lambda i: -steps[i])
    checks = {i: pool.executor.submit(check_task, str(scenarios[i].path), ik) for i in order}
    memory = available_bytes()
    need_disk = 0.0
    for i, sc in enumerate(scenarios):
        est = checks[i].result()
        check_memory(sc, est, memory)
        need_disk += est.disk
    check_disk(logs, need_disk)
    return [Prepared(sc, None) for sc in scenarios]


def run_task(task: Task) -> ScenarioResult:
    """Run one task in a worker (see the module docstring)."""
    with task_scope():
        return _run_task(task)


def _run_task(task: Task) -> ScenarioResult:
    # Imported here: a worker imports this module before NUMBA_NUM_THREADS is set, and
    # these load numba (and MuJoCo), which read it once.
    from kinsim.jobs.run import run_scenario

    logging.getLogger("absl").setLevel(logging.CRITICAL)
    scenario = _load(task.path, task.ik)
    sim = _CHECKED.pop((task.path, task.ik), None)  # compiled by this worker's check

    def report(done: int, total: int) -> None:
        send_progress((task.name, done, total))

    try:
        with warnings.catch_warnings(), np.errstate(all="ignore"):
            warnings.simplefilter("ignore")
            logs = None if task.logs is None else Path(task.logs)
            return run_scenario(
                scenario, logs, sim=sim, keep=task.keep, progress=report, workspace=task.workspace
            )
    except KinsimError as exc:
        # Errors with fields do not unpickle; the message is what the user sees.
        raise RemoteError(str(exc)) from None


def run_all(
    prepared: Sequence[Prepared],
    logs: Path | None,
    *,
    jobs: int,
    keep: str = "none",
    spawn: bool = False,
    viewer_port: int = 9876,  # Rerun's default (kinsim.recording.stream.VIEWER_PORT)
    workspace: bool = False,
    ik: str | None = None,
    report: Report | None = None,
    done: Callable[[ScenarioResult], None] | None = None,
    pool: WorkerPool | None = None,
) -> list[ScenarioResult]:
    """Run every prepared scenario; results in the order given.

    Args:
        prepared: Checked scenarios (:func:`kinsim.jobs.preflight.prepare`).
        logs: Folder of the recordings, or None.
        jobs: Processes to run on; 1 runs here, one scenario after the other.
        keep: What each result keeps of its arrays (see :func:`kinsim.jobs.run.run_scenario`).
        spawn: Stream each recording to a live viewer too (runs here, one at a time).
        viewer_port: The live viewer's port (one already listening there is used).
        workspace: Overlay each mechanism's workspace section in its recording.
        ik: The user's IK function the scenarios were given (``--ik``): workers reload
            each scenario from its file and give it again.
        report: Progress of the runs, piece by piece.
        done: Called with each result as it finishes (in the order given).
        pool: The workers to run on, started before the scenarios were checked
            (:func:`early_pool`); None: started here where ``jobs`` asks for them.
    """
    from kinsim.jobs.run import run_scenario  # see run_task: numba loads after the pool

    if pool is None and not pooled(jobs, len(prepared), spawn):
        out = []
        for item in prepared:
            name = item.scenario.name

            def each(d: int, t: int, name: str = name) -> None:
                if report is not None:
                    report(name, d, t)

            res = run_scenario(
                item.scenario,
                logs,
                spawn=spawn,
                viewer_port=viewer_port,
                sim=item.sim,
                keep=keep,
                progress=each,
                workspace=workspace,
            )
            out.append(res)
            if done is not None:
                done(res)
        return out
    tasks = [
        Task(
            str(p.scenario.path),
            p.scenario.name,
            None if logs is None else str(logs),
            keep,
            workspace,
            ik,
        )
        for p in prepared
    ]
    steps = [p.steps for p in prepared]
    if pool is not None:
        return _pool(tasks, steps, pool, report, done)
    with early_pool(jobs, len(prepared), spawn, logs) as own:
        assert own is not None
        return _pool(tasks, steps, own, report, done)


def pooled(jobs: int, runs: int, spawn: bool) -> bool:
    """Whether :func:`run_all` runs on worker processes (else here, one run at a time)."""
    return jobs > 1 and runs > 1 and not spawn


@contextmanager
def early_pool(
    jobs: int, runs: int, spawn: bool = False, logs: Path | None = None
) -> Iterator[WorkerPool | None]:
    """The workers :func:`run_all` will run ``runs`` runs on, started and warming up now
    (None where it runs them here, :func:`pooled`). On the way out they are shut down, or
    stopped (what they were writing in ``logs`` removed) where an exception leaves."""
    if not pooled(jobs, runs, spawn):
        yield None
        return
    pool = WorkerPool(min(jobs, runs), progress=True)
    pool.warm_up()
    try:
        yield pool
    except BaseException:
        pool.stop(logs)  # each worker removes its half-written recording first
        raise
    pool.executor.shutdown()


def _pool(
    tasks: list[Task],
    steps: list[int],
    pool: WorkerPool,
    report: Report | None,
    done: Callable[[ScenarioResult], None] | None,
) -> list[ScenarioResult]:
    """``tasks`` on ``pool``, the longest first (by ``steps``: the last to start is a short
    one, not the run every other worker waits for); results in the order given."""
    progress = pool.progress
    stop = threading.Event()

    def relay() -> None:
        while not stop.is_set() or not progress.empty():
            try:
                msg = progress.get() if not progress.empty() else None
            except (EOFError, OSError, queue.Empty):
                return
            if msg is None:
                stop.wait(0.05)
            elif report is not None:
                report(*msg)

    listener = threading.Thread(target=relay, daemon=True)
    listener.start()
    try:
        order = sorted(range(len(tasks)), key=lambda i: -steps[i])
        futures: dict[int, Future[ScenarioResult]] = {
            i: pool.executor.submit(run_task, tasks[i]) for i in order
        }
        results = []
        for i in range(len(tasks)):
            results.append(futures[i].result())
            if done is not None:
                done(results[-1])
        return results
    finally:  # an exception: early_pool stops the workers on its way out
        stop.set()
        listener.join(timeout=1.0)
