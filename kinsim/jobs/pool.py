"""kinsim's pool of worker processes, and how its workers live and die.

:class:`WorkerPool` is a ``ProcessPoolExecutor`` of ``spawn``ed processes (MuJoCo's and
numba's threads do not survive a ``fork``), each set up by :func:`init_worker` (one numba
thread: the processes share the cores instead) and warmed up on request
(:func:`warm_worker`: what every run and sweep variant loads). :func:`task_scope` wraps a
task in a worker; :func:`send_progress` sends its progress to the parent.

No worker outlives the parent: each asks the kernel for SIGTERM when the parent dies
(SIGKILL included; :func:`kinsim.ik.user_solvers.process_tree.die_with_parent`), unwinds
what it was writing and exits; a user's IK function it runs ends with it (its sandbox's
lifeline). Ctrl-C or SIGTERM of the parent stops the workers the same way
(:meth:`WorkerPool.stop`: a worker that has not unwound within :data:`STOP_GRACE_S` is
killed, and what it was writing removed), so an interrupted batch leaves no temporary
file and no recording of a run it did not finish. A terminal's Ctrl-C reaches the workers
too (the whole foreground group): they leave it to the parent (:class:`WorkerPool` starts
them with SIGINT blocked, and :func:`init_worker` ignores it), so that it prints one
line, not one traceback a worker. A worker the pool shuts down ends without the
interpreter's teardown (:mod:`kinsim.jobs.quick_exit`), which the shutdown waited for.
"""

from __future__ import annotations

import multiprocessing as mp
import os
import signal
import threading
import time
from collections.abc import Iterator
from concurrent.futures import Future, ProcessPoolExecutor
from contextlib import contextmanager
from pathlib import Path
from types import FrameType
from typing import Any

import numpy as np

from kinsim.ik.user_solvers.process_tree import die_with_parent, wait_for_kills
from kinsim.jobs.quick_exit import exit_status, leave_quickly

_QUEUE: Any = None  # the worker's end of the progress queue
_PARENT: int | None = None  # the pid of the process that started the worker
_BUSY = False  # the worker is running a task (SIGTERM unwinds it)
_STOPPING = False  # a SIGTERM is unwinding the task already
_LOGS: str | None = None  # the batch's recordings, which the parent writes too
_STOPPED: Any = None  # set by the parent when it stops the workers itself


def cores() -> int:
    """Cores this process may run on."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):
        return max(1, os.cpu_count() or 1)


class WorkerStop(BaseException):
    """SIGTERM reached a worker: unwind, so that its recording leaves no temp file."""


_RAISE_LATER = (f"{os.sep}llvmlite{os.sep}", "<frozen importlib")
"""Code a signal's exception must not be raised in (as in :mod:`kinsim.cli`): llvmlite's
callbacks from C swallow it, a C extension's initialisation turns it into an ImportError."""


def _on_term(signum: int, frame: FrameType | None) -> None:
    global _STOPPING
    if not _BUSY:  # idle: nothing of its own to clean up
        wait_for_kills()
        _sweep_for_parent()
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
        _sweep_for_parent()
        os._exit(128 + signal.SIGTERM)
    finally:
        _BUSY = False


PARENT_GONE_S = 2.0
"""How long a worker whose parent died waits to see it gone before sweeping [s]."""


def _sweep_for_parent() -> None:
    """The parent was killed outright (SIGKILL): the recording of a run it was making
    itself (:mod:`kinsim.jobs.parallel`) is left as a temporary file, which its worker
    removes on its way out (:func:`kinsim.recording.files.sweep_stale`). Not when the
    parent stops the workers itself (:meth:`WorkerPool.stop` says so first): it removes
    its own. The kernel's signal for a parent's death comes as its first thread exits,
    while the worker's parent is still the dying process: the worker waits (at most
    :data:`PARENT_GONE_S`) until it is another one."""
    if _LOGS is None or _PARENT is None or _STOPPED is None or _STOPPED.is_set():
        return
    deadline = time.monotonic() + PARENT_GONE_S
    while os.getppid() == _PARENT:
        if time.monotonic() > deadline:
            return
        time.sleep(0.01)
    from kinsim.recording.files import sweep_stale  # loaded already (warm_worker)

    sweep_stale(Path(_LOGS), gone=_PARENT)


class _WorkerProcess(mp.context.SpawnProcess):
    """A spawned worker whose SIGINT is blocked from its first instruction: the mask is
    inherited through fork and exec, so a Ctrl-C while it starts (importing kinsim, seconds)
    cannot raise a traceback in it; :func:`init_worker` then ignores SIGINT for good."""

    def _bootstrap(self, parent_sentinel: Any = None) -> int:
        # The worker's side, first thing: once its work is done it ends without the
        # interpreter's teardown (~0.2 s that its pool's shutdown waited for).
        leave_quickly()
        status = int(super()._bootstrap(parent_sentinel))  # type: ignore[misc]
        exit_status(status)
        return status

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
        self.closed = False
        """Set as the pool stops: no worker is made after it (the executor's spawn fails)."""

    def Process(self, *args: Any, **kwargs: Any) -> _WorkerProcess:  # type: ignore[override]
        if self.closed:
            raise RuntimeError("kinsim's worker pool is stopping: no new worker")
        proc = _WorkerProcess(*args, **kwargs)
        self.workers.append(proc)
        return proc


class WorkerPool:
    """kinsim's pool of worker processes (see the module): a ``ProcessPoolExecutor`` on
    :class:`_WorkerContext`, each worker set up by :func:`init_worker`.

    Args:
        jobs: Worker processes.
        progress: Give the workers a queue to send progress on (:attr:`progress`).
        logs: The folder of the batch's recordings, where the parent writes too: a worker
            whose parent is killed removes what it left there.
    """

    def __init__(self, jobs: int, progress: bool = False, logs: Path | None = None) -> None:
        self._context = _WorkerContext()
        self.jobs = jobs
        self.progress: Any = self._context.SimpleQueue() if progress else None
        self._stopped = self._context.Event()
        self.ready: list[Future[None]] = []
        """Done as the workers have warmed up (:meth:`warm_up`; empty: not asked)."""
        self.executor = ProcessPoolExecutor(
            jobs,
            mp_context=self._context,
            initializer=init_worker,
            initargs=(
                self.progress,
                os.getpid(),
                None if logs is None else str(logs),
                self._stopped,
            ),
        )

    def warm_up(self) -> None:
        """Start every worker now, each importing what a run needs (MuJoCo, the IK, Rerun
        where the batch records): what the parent does meanwhile (checking the scenarios)
        hides their start-up. :attr:`ready` holds one future a worker, done as it has
        warmed up."""
        self.ready = [self.executor.submit(warm_worker) for _ in range(self.jobs)]

    @property
    def stopped(self) -> bool:
        """Whether :meth:`stop` has been called."""
        return bool(self._context.closed)

    def stop(self, logs: Path | None = None) -> None:
        """End every worker: SIGTERM (each removes what it was writing), SIGKILL after
        :data:`STOP_GRACE_S`, sweep what a killed one left in ``logs``, then shut the pool
        down without waiting for work not started. Ctrl-C may have reached the workers
        too, SIGTERM only this process: all are stopped alike.

        No new worker starts meanwhile (a task that failed as its worker ended would
        otherwise have a done-callback hand out the next one, and the executor spawn a
        worker for it, which nothing here would stop: left starting after this process
        had gone, it printed a traceback on the user's terminal); one still being spawned
        on another thread is waited for, then stopped."""
        self._context.closed = True
        self._stopped.set()  # the workers' SIGTERM is this, not their parent's death
        ended: set[int] = set()
        while True:
            procs = [p for p in self._context.workers if id(p) not in ended]
            if not procs:
                break
            ended.update(id(p) for p in procs)
            self._end(procs)
        if logs is not None:
            from kinsim.recording.files import sweep_stale  # loads Rerun: only when needed

            sweep_stale(logs)
        self.executor.shutdown(wait=True, cancel_futures=True)

    @staticmethod
    def _end(procs: list[_WorkerProcess]) -> None:
        """SIGTERM, then SIGKILL after :data:`STOP_GRACE_S`, to workers (one being spawned
        on another thread, without a pid yet, is given a moment to get one)."""
        deadline = time.monotonic() + STOP_GRACE_S
        for proc in procs:
            spawned = min(deadline, time.monotonic() + 1.0)
            while proc.pid is None and time.monotonic() < spawned:
                time.sleep(0.01)
            if proc.is_alive():
                proc.terminate()
        for proc in procs:
            if proc.pid is not None:
                proc.join(max(0.0, deadline - time.monotonic()))
        for proc in procs:
            if proc.is_alive():
                proc.kill()
                proc.join(1.0)


def init_worker(
    progress: Any, parent: int | None = None, logs: str | None = None, stopped: Any = None
) -> None:
    """A new worker: one numba thread, quiet libraries, progress sent to ``progress``,
    SIGTERM when the process ``parent`` dies (then the recordings it left in ``logs`` are
    removed, unless ``stopped`` is set: :func:`_sweep_for_parent`)."""
    global _QUEUE, _PARENT, _LOGS, _STOPPED
    os.environ["NUMBA_NUM_THREADS"] = "1"
    os.environ.setdefault("RUST_LOG", "off")
    os.environ.setdefault("MUJOCO_GL", "egl")
    signal.signal(signal.SIGTERM, _on_term)
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the parent's to handle (see the module)
    signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})
    _QUEUE = progress
    _PARENT = parent
    _LOGS = logs
    _STOPPED = stopped
    if parent is not None:
        die_with_parent(signal.SIGTERM, parent)
        threading.Thread(target=_orphan_watch, args=(parent,), daemon=True).start()
    # Imported here, after NUMBA_NUM_THREADS: the worker's runs share their models.
    from kinsim.jobs.models import share_for_good

    share_for_good()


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
    """Load, in a worker, what every run and sweep variant loads (see :mod:`kinsim.jobs.parallel`):
    the modules (the recording layer, Rerun's ~0.6 s, where the batch records), and numba
    with its first kernel (its first cached kernel in a process loads numba's registries:
    ~1 s, then ~0.1 s for a run's first one; measured). Not a task: a SIGTERM meanwhile
    ends the worker at once (it has written nothing)."""
    import kinsim.jobs.run
    import kinsim.scenario.load

    if _LOGS is not None:
        import kinsim.recording.stream  # noqa: F401
    from kinsim.model.pose_kernels import pose_errors  # every run's tracking measure

    eye = np.eye(4)[None]
    pose_errors(eye, eye)


STOP_GRACE_S = 5.0
"""How long a worker may take to unwind its run when the batch is stopped [s]."""


def send_progress(message: tuple[str, int, int]) -> None:
    """Send a worker's progress to the parent (nothing where it asked for none)."""
    if _QUEUE is not None:
        _QUEUE.put(message)
