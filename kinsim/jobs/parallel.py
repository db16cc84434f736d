"""Many runs on every core: scenarios run whole on a pool of worker processes.

:func:`run_all` runs prepared scenarios one after another in this process (``jobs=1``),
or on a :class:`~kinsim.jobs.pool.WorkerPool` of ``jobs`` processes. A worker reloads its
scenario from its file, runs it exactly as a serial run would, writes its recording, and
sends its progress to the parent piece by piece; the results come back in the order
given, the same figures and verdicts as a serial run.

``jobs`` processes are this one and ``jobs - 1`` workers: the parent has loaded what a
run needs to check the scenarios anyway, and a worker's start-up costs ~2.5 s of CPU
(MuJoCo, Rerun, the compiled IK), which on 2 cores is the time of most of a suite's runs.
The workers start before the scenarios are loaded and checked (:func:`early_pool`:
``kinsim run -j N`` opens it first), each loading what a run needs
(:func:`~kinsim.jobs.pool.warm_worker`), so that their start-up overlaps the parent's
loading and checks. The checks and then the runs are handed out longest first (by
:attr:`~kinsim.jobs.preflight.Prepared.cost`: a redundant arm's run solved at many values
of its redundant joint costs several times its steps), one at a time to each worker as it
becomes free and to this process between its own (:func:`_share`): the parent checks as
soon as it starts, a worker once it has warmed up (nothing this process could do waits for
a worker still starting), and each side runs first what it compiled and checked itself (a
model checked by a worker stays there for a run it then gets), so nothing waits and
little is built twice.
"""

from __future__ import annotations

import logging
import queue
import threading
import warnings
from collections.abc import Callable, Iterable, Iterator, Sequence
from concurrent.futures import Future
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, TypeVar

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

_T = TypeVar("_T")

AUTO_PARALLEL_STEPS = 400_000
"""Steps of all runs together above which ``kinsim run`` runs several at once by default:
a worker process takes ~1.5-2 s of CPU to start (MuJoCo, numba, the compiled IK), which
shorter batches rarely win back on 2 cores (2026-12-24: three 20 s PUMA circles take
2.8-3.0 s with ``-j 1``, 3.2-3.5 s with ``-j 2``), except many short runs, whose fixed
costs overlap (:func:`default_jobs`)."""


SHORT_RUN_STEPS = 10_000
"""Mean steps a run at or under which a batch of :data:`SHORT_RUNS` runs or more is many
short runs (see :func:`default_jobs`)."""
SHORT_RUNS = 4
"""Runs from which a batch of short ones runs on every core by default."""


def default_jobs(steps: int, runs: int) -> int:
    """Processes for ``runs`` runs of ``steps`` steps in all, when ``-j`` is not given.

    - Many short runs (at least :data:`SHORT_RUNS`, at most :data:`SHORT_RUN_STEPS` steps
      a run on average): one a core, and at most one for every :data:`SHORT_RUNS` runs
      (two at least), so that each process's start-up (~1.5 s of CPU and ~0.2 GB) serves
      several runs. Their fixed costs (each robot's model, its IK binding and compiled
      kernels, each map, each check) are most of their time, and overlap across
      processes. Measured on 2 cores (2026-12-24, alternated rounds): the
      built-in suite (18 runs, 74,268 steps) 4.23-4.68 s with ``-j 1``, 3.30-3.44 s with
      ``-j 2``; eight 10 s PUMA circles (80,008 steps) 2.15-2.63 against 1.95-2.73 s.
    - Otherwise one a pair of cores, and only from :data:`AUTO_PARALLEL_STEPS` steps: a
      run keeps two threads busy (it plans while MuJoCo steps). Four PUMA circles of 500
      s, 2,000,004 steps, take 16.7 s with ``-j 1`` and 17.4 s with ``-j 2`` (31.4 s of
      CPU against 26.6: the four threads contend); three of 20 s 2.8-3.0 against 3.2-3.5 s.
    """
    if runs >= SHORT_RUNS and steps <= SHORT_RUN_STEPS * runs:
        return _short_jobs(runs)
    return min(max(1, cores() // 2), runs) if steps >= AUTO_PARALLEL_STEPS else 1


def likely_jobs(runs: int) -> int:
    """:func:`default_jobs` of ``runs`` short runs, known before their files are read: so
    that the workers of the usual batch (the built-in suite) start while they are, as
    with ``-j`` (where the runs prove long, the caller stops them)."""
    return _short_jobs(runs) if runs >= SHORT_RUNS else 1


def _short_jobs(runs: int) -> int:
    return min(cores(), max(2, runs // SHORT_RUNS))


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
        from kinsim.jobs.models import simulation
        from kinsim.jobs.preflight import estimate

        logging.getLogger("absl").setLevel(logging.CRITICAL)
        sc = _load(path, ik)
        try:
            sim = simulation(sc)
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
    """:func:`kinsim.jobs.preflight.prepare` of a batch to run on ``pool`` and here: the
    same checks with the same words, each model compiled and checked here or by a worker,
    side by side and longest first (each keeps what it compiled for a run of it there:
    :attr:`~kinsim.jobs.preflight.Prepared.sim` is None where a worker has it); a problem
    is the first in the order given."""
    from kinsim.jobs.models import simulation
    from kinsim.jobs.preflight import (
        Prepared,
        check_disk,
        check_logs,
        check_mechanism,
        check_memory,
        check_names,
        estimate,
    )
    from kinsim.model.memory import available_bytes

    check_names(scenarios)
    if logs is not None:
        check_logs(logs)
    for sc in scenarios:
        check_mechanism(sc)
    steps = [round(sc.motion.duration / sc.sim.timestep) + 1 for sc in scenarios]
    order = sorted(range(len(scenarios)), key=lambda i: -steps[i])

    def here(i: int) -> tuple[Estimate, Simulation | None]:
        sc = scenarios[i]
        sim = simulation(sc)
        return estimate(sc, sim), sim

    def there(i: int) -> Future[tuple[Estimate, Simulation | None]]:
        out: Future[tuple[Estimate, Simulation | None]] = Future()
        check = pool.executor.submit(check_task, str(scenarios[i].path), ik)

        def copy(f: Future[Estimate]) -> None:
            exc = f.exception()
            if exc is None:
                out.set_result((f.result(), None))
            else:
                out.set_exception(exc)

        check.add_done_callback(copy)
        return out

    checks = _share(order, pool.jobs, here, there, ready=pool.ready)
    memory = available_bytes()
    need_disk = 0.0
    prepared = []
    for i, sc in enumerate(scenarios):
        est, sim = checks[i].result()
        check_memory(sc, est, memory)
        need_disk += est.disk
        prepared.append(Prepared(sc, sim))
    check_disk(logs, need_disk)
    return prepared


def _share(
    order: Iterable[int],
    workers: int,
    here: Callable[[int], _T],
    there: Callable[[int], Future[_T]],
    mine: Callable[[int], bool] = lambda i: False,
    between: Callable[[], None] = lambda: None,
    shared: dict[int, Future[_T]] | None = None,
    ready: Sequence[Future[None]] = (),
) -> dict[int, Future[_T]]:
    """Do every item of ``order`` (indices, first first) once: in this process
    (``here(i)``, one after the other) and on ``workers`` workers (``there(i)``: a future;
    each worker is given its first item once its ``ready`` future is done, where given,
    and its next one when its last one is done: an item is not left waiting for a worker
    still starting while this process could do it). This process takes the first item
    left that is ``mine`` (a model it compiled, say), else the first; a worker the first
    that is not, else the first. Returns when this process finds nothing left; the
    workers' futures may still be running. An exception is kept in its item's future (read
    them in the order given to see the first). ``between`` is called here after each item
    done here; the futures go into ``shared`` as they are made, where given."""
    lock = threading.Lock()
    left = list(order)
    out: dict[int, Future[_T]] = {} if shared is None else shared

    def take(here_side: bool) -> int | None:
        if not left:
            return None
        pick = next((k for k, i in enumerate(left) if mine(i) == here_side), 0)
        return left.pop(pick)

    def feed(_: object = None) -> None:
        while True:  # a loop, not a chain of callbacks, through items that cannot start
            with lock:
                i = take(False)
                if i is None:
                    return
                try:
                    fut = there(i)
                except Exception as exc:  # the pool is shut down or broken: kept, not lost
                    failed: Future[_T] = Future()
                    failed.set_exception(exc)
                    out[i] = failed
                    continue
                out[i] = fut
            fut.add_done_callback(feed)
            return

    if ready:
        for started in ready[:workers]:
            started.add_done_callback(feed)
    else:
        for _ in range(workers):
            feed()
    while True:
        with lock:
            i = take(True)
            if i is None:
                return out
            fut = out[i] = Future()
        try:
            fut.set_result(here(i))
        except Exception as exc:
            fut.set_exception(exc)
        between()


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
        jobs: Processes to run on: this one and ``jobs - 1`` workers; 1 runs here, one
            scenario after the other.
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

    def run_here(item: Prepared, progress: Report | None) -> ScenarioResult:
        name = item.scenario.name

        def each(d: int, t: int) -> None:
            if progress is not None:
                progress(name, d, t)

        return run_scenario(
            item.scenario,
            logs,
            spawn=spawn,
            viewer_port=viewer_port,
            sim=item.sim,
            keep=keep,
            progress=each,
            workspace=workspace,
        )

    if pool is None and not pooled(jobs, len(prepared), spawn):
        out = []
        for item in prepared:
            res = run_here(item, report)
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
    if pool is not None:
        return _pool(prepared, tasks, pool, run_here, report, done)
    with early_pool(jobs, len(prepared), spawn, logs) as own:
        assert own is not None
        return _pool(prepared, tasks, own, run_here, report, done)


def workers(jobs: int, runs: int, spawn: bool = False) -> int:
    """Worker processes :func:`run_all` starts for ``runs`` runs on ``jobs`` processes:
    this process is one of them, and there are no more processes than runs."""
    return min(jobs, runs) - 1 if pooled(jobs, runs, spawn) else 0


def pooled(jobs: int, runs: int, spawn: bool) -> bool:
    """Whether :func:`run_all` runs on worker processes too (else here, one run at a
    time)."""
    return jobs > 1 and runs > 1 and not spawn


@contextmanager
def early_pool(
    jobs: int, runs: int, spawn: bool = False, logs: Path | None = None
) -> Iterator[WorkerPool | None]:
    """The workers :func:`run_all` will run ``runs`` runs on beside this process (``jobs``
    processes in all), started and warming up now (None where it runs them here alone,
    :func:`pooled`). On the way out they are shut down, or stopped (what they were
    writing in ``logs`` removed) where an exception leaves."""
    if not pooled(jobs, runs, spawn):
        yield None
        return
    pool = WorkerPool(workers(jobs, runs), progress=True, logs=logs)
    try:
        # Inside: a signal raised as a worker starts (the CLI raises one that lands in the
        # spawn a moment later, often still here) stops it, or it outlived this process
        # and printed a traceback reading the semaphores this process had removed.
        pool.warm_up()
        yield pool
    except BaseException:
        pool.stop(logs)  # each worker removes its half-written recording first
        raise
    if pool.stopped:  # by the caller: the batch runs elsewhere
        return
    if all(started.done() for started in pool.ready):
        pool.executor.shutdown()
    else:  # a worker still starting was given nothing: ended now, not waited for (~1 s)
        pool.stop()


def _pool(
    prepared: Sequence[Prepared],
    tasks: list[Task],
    pool: WorkerPool,
    run_here: Callable[[Prepared, Report | None], ScenarioResult],
    report: Report | None,
    done: Callable[[ScenarioResult], None] | None,
) -> list[ScenarioResult]:
    """``tasks`` here and on ``pool``, the longest first (by their expected cost: the
    last to start is a short one, not the run every other process waits for), each side
    first what it checked (:func:`_share`); results in the order given, ``done`` called
    with each in that order, here (the progress it shares with the workers' is locked)."""
    progress = pool.progress
    stop = threading.Event()
    lock = threading.Lock()

    def locked(name: str, d: int, t: int) -> None:
        if report is not None:
            with lock:
                report(name, d, t)

    def relay() -> None:
        while not stop.is_set() or not progress.empty():
            try:
                msg = progress.get() if not progress.empty() else None
            except (EOFError, OSError, queue.Empty):
                return
            if msg is None:
                stop.wait(0.05)
            else:
                locked(*msg)

    results: list[ScenarioResult] = []
    futures: dict[int, Future[ScenarioResult]] = {}

    def finish(block: bool) -> None:
        """Collect the results, in order, as far as they are done (all: ``block``)."""
        while len(results) < len(tasks):
            fut = futures.get(len(results))
            if fut is None or not (block or fut.done()):
                return
            results.append(fut.result())
            if done is not None:
                with lock:
                    done(results[-1])

    listener = threading.Thread(target=relay, daemon=True)
    listener.start()
    try:
        order = sorted(range(len(tasks)), key=lambda i: -prepared[i].cost)
        futures.update(
            _share(
                order,
                pool.jobs,
                lambda i: run_here(prepared[i], locked),
                lambda i: pool.executor.submit(run_task, tasks[i]),
                mine=lambda i: prepared[i].sim is not None,
                between=lambda: finish(False),
                shared=futures,
                ready=pool.ready,
            )
        )
        finish(True)
        return results
    finally:  # an exception: early_pool stops the workers on its way out
        stop.set()
        listener.join(timeout=1.0)
