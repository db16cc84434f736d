"""Many runs on every core: a pool of worker processes, each running whole scenarios.

:func:`run_all` runs prepared scenarios one after another in this process (``jobs=1``),
or on a pool of ``jobs`` processes (``spawn``ed: MuJoCo's and numba's threads do not
survive a ``fork``). A worker reloads its scenario from its file (the parent checked
it already), runs it exactly as a serial run would, writes its recording, and sends its
progress to the parent piece by piece; the results come back in the order given, the
same figures and verdicts as a serial run. Each worker's numba runs one thread
(``NUMBA_NUM_THREADS=1``): the processes share the cores instead.

The workers start before the scenarios are checked (:func:`early_pool`: ``kinsim run``
opens it first), each loading what a run needs (:func:`warm_worker`: MuJoCo, Rerun,
the IK modules, numba and its first kernel, ~3 s of CPU a process), so that their start-up
overlaps the parent's checks; the runs are handed out longest first (by steps), so the
last one to start is a short one.

No worker outlives the parent: each asks the kernel for SIGTERM when the parent dies
(SIGKILL included; :func:`kinsim.ik.user_solvers.process_tree.die_with_parent`), unwinds what it was
writing and exits; a user's IK function it runs ends with it (its sandbox's lifeline).
Ctrl-C or SIGTERM of the parent stops the workers the same way (a worker that has not
unwound within :data:`STOP_GRACE_S` is killed, and what it was writing removed), so an
interrupted batch leaves no temporary file and no recording of a run it did not finish.
A terminal's Ctrl-C reaches the workers too (the whole foreground group): they leave it
to the parent (:class:`WorkerPool` starts them with SIGINT blocked, and
:func:`init_worker` ignores it), so that it prints one line, not one traceback a worker.
"""

from __future__ import annotations

import logging
import multiprocessing as mp
import os
import queue
import signal
import threading
import time
import warnings
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import Future, ProcessPoolExecutor
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from types import FrameType
from typing import TYPE_CHECKING, Any

import numpy as np

from kinsim.errors import KinsimError, RemoteError
from kinsim.ik.user_solvers.process_tree import die_with_parent, wait_for_kills

if TYPE_CHECKING:  # a worker imports this module before it may load numba
    from kinsim.jobs.preflight import Estimate, Prepared
    from kinsim.physics.harness import Simulation
    from kinsim.scenario.result import ScenarioResult
    from kinsim.scenario.spec import Scenario

Report = Callable[[str, int, int], None]
"""Progress of one run: its name, the samples done, the samples of the run."""

_QUEUE: Any = None  # the worker's end of the progress queue
_PARENT: int | None = None  # the pid of the process that started the worker
_BUSY = False  # the worker is running a task (SIGTERM unwinds it)
_STOPPING = False  # a SIGTERM is unwinding the task already


def cores() -> int:
    """Cores this process may run on."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):
        return max(1, os.cpu_count() or 1)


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


class WorkerStop(BaseException):
    """SIGTERM reached a worker: unwind, so that its recording leaves no temp file."""


_RAISE_LATER = (f"{os.sep}llvmlite{os.sep}", "<frozen importlib")
"""Code a signal's exception must not be raised in (as in :mod:`kinsim.cli`): llvmlite's
callbacks from C swallow it, a C extension's initialisation turns it into an ImportError."""


def _on_term(signum: int, frame: FrameType | None) -> None:
    global _STOPPING
    if not _BUSY:  # idle: nothing to clean up
        wait_for_kills()
        os._exit(128 + signal.SIGTERM)
    if _STOPPING:
        # The task is unwinding already: a second SIGTERM (the kernel's for the parent's
        # death, then the orphan watch's) must not cut its cleanup short, such as a
        # sandbox's process tree stopped but not yet killed.
        return
    while frame is not None:
        if any(part in frame.f_code.co_filename for part in _RAISE_LATER):
            timer = threading.Timer(0.02, os.kill, (os.getpid(), signum))
            timer.daemon = True
            timer.start()
            return
        frame = frame.f_back
    _STOPPING = True
    raise WorkerStop


@contextmanager
def task_scope() -> Iterator[None]:
    """A task in a worker: SIGTERM unwinds it (its files are cleaned up on the way), then
    the worker exits. SIGTERM means the parent is stopping the batch or is gone; back in
    the pool's loop the worker would wait on a call queue whose lock another worker,
    ended while waiting there, may hold forever (the parent's shutdown then hung)."""
    global _BUSY
    _BUSY = True
    try:
        yield
    except WorkerStop:
        wait_for_kills()  # a thread closing a sandbox: let it end the sandbox's tree
        os._exit(128 + signal.SIGTERM)
    finally:
        _BUSY = False


class _WorkerProcess(mp.context.SpawnProcess):
    """A spawned worker whose SIGINT is blocked from its first instruction: the mask is
    inherited through fork and exec, so a Ctrl-C while it starts (importing kinsim, seconds)
    cannot raise a traceback in it; :func:`init_worker` then ignores SIGINT for good."""

    @staticmethod
    def _Popen(process_obj: Any) -> Any:
        # Blocked in this thread only (the one starting the worker): the parent's Ctrl-C
        # still reaches it through its other threads, and its handler runs as before.
        old = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
        try:
            return mp.context.SpawnProcess._Popen(process_obj)
        finally:
            signal.pthread_sigmask(signal.SIG_SETMASK, old)


class _WorkerContext(mp.context.SpawnContext):
    """``spawn``, each worker a :class:`_WorkerProcess`, every one started kept in
    :attr:`workers` (so that :class:`WorkerPool` stops them without reaching into the
    executor's private attributes)."""

    def __init__(self) -> None:
        super().__init__()
        self.workers: list[_WorkerProcess] = []

    def Process(self, *args: Any, **kwargs: Any) -> _WorkerProcess:  # type: ignore[override]
        proc = _WorkerProcess(*args, **kwargs)
        self.workers.append(proc)
        return proc


class WorkerPool:
    """kinsim's pool of worker processes (see the module): a ``ProcessPoolExecutor`` on
    :class:`_WorkerContext`, each worker set up by :func:`init_worker`.

    Args:
        jobs: Worker processes.
        progress: Give the workers a queue to send progress on (:attr:`progress`).
    """

    def __init__(self, jobs: int, progress: bool = False) -> None:
        self._context = _WorkerContext()
        self.jobs = jobs
        self.progress: Any = self._context.SimpleQueue() if progress else None
        self.executor = ProcessPoolExecutor(
            jobs,
            mp_context=self._context,
            initializer=init_worker,
            initargs=(self.progress, os.getpid()),
        )
        self._warm: list[Future[None]] = []

    def warm_up(self) -> None:
        """Start every worker now, each importing what a run needs (MuJoCo, Rerun, the IK):
        what the parent does meanwhile (checking the scenarios) hides their start-up."""
        self._warm = [self.executor.submit(warm_worker) for _ in range(self.jobs)]

    def stop(self, logs: Path | None = None) -> None:
        """End every worker: SIGTERM (each removes what it was writing), SIGKILL after
        :data:`STOP_GRACE_S`, sweep what a killed one left in ``logs``, then shut the pool
        down without waiting for work not started. Ctrl-C may have reached the workers
        too, SIGTERM only this process: all are stopped alike."""
        procs = list(self._context.workers)
        for proc in procs:
            if proc.is_alive():
                proc.terminate()
        deadline = time.monotonic() + STOP_GRACE_S
        for proc in procs:
            if proc.pid is not None:
                proc.join(max(0.0, deadline - time.monotonic()))
        for proc in procs:
            if proc.is_alive():
                proc.kill()
                proc.join(1.0)
        if logs is not None:
            from kinsim.recording.files import sweep_stale  # loads Rerun: only when needed

            sweep_stale(logs)
        self.executor.shutdown(wait=True, cancel_futures=True)


def init_worker(progress: Any, parent: int | None = None) -> None:
    """A new worker: one numba thread, quiet libraries, progress sent to ``progress``,
    SIGTERM when the process ``parent`` dies."""
    global _QUEUE, _PARENT
    os.environ["NUMBA_NUM_THREADS"] = "1"
    os.environ.setdefault("RUST_LOG", "off")
    os.environ.setdefault("MUJOCO_GL", "egl")
    signal.signal(signal.SIGTERM, _on_term)
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the parent's to handle (see the module)
    signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})
    _QUEUE = progress
    _PARENT = parent
    if parent is not None:
        die_with_parent(signal.SIGTERM, parent)
        threading.Thread(target=_orphan_watch, args=(parent,), daemon=True).start()


ORPHAN_GRACE_S = 5.0
"""How long an orphaned worker may take to unwind before it exits regardless [s]."""


def _orphan_watch(parent: int) -> None:
    """Where the kernel sends no signal (not Linux), or a C callback swallowed it: see
    the parent go, terminate this worker, and end it if it has not ended soon after."""
    while os.getppid() == parent:
        time.sleep(0.5)
    os.kill(os.getpid(), signal.SIGTERM)
    time.sleep(ORPHAN_GRACE_S)
    wait_for_kills()
    os._exit(128 + signal.SIGTERM)


def warm_worker() -> None:
    """Load, in a worker, what every run and sweep variant loads (see :func:`_run_task`):
    the modules, and numba with its first kernel (its first cached kernel in a process
    loads numba's registries: ~1 s, then ~0.1 s for a run's first one; measured). Not a
    task: a SIGTERM meanwhile ends the worker at once (it has written nothing)."""
    import kinsim.jobs.run
    import kinsim.recording.stream
    import kinsim.scenario.load  # noqa: F401
    from kinsim.model.pose_kernels import pose_errors  # every run's tracking measure

    eye = np.eye(4)[None]
    pose_errors(eye, eye)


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
        if _QUEUE is not None:
            _QUEUE.put((task.name, done, total))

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


STOP_GRACE_S = 5.0
"""How long a worker may take to unwind its run when the batch is stopped [s]."""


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
