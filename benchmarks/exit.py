"""How long kinsim's processes take to end, with and without the quick exit.

``kinsim.jobs.quick_exit`` ends a process without the interpreter's teardown. Measured in
the same run, best of ``--repeat``:

- a process that loaded what a run loads (``kinsim.jobs.run`` and one compiled kernel):
  the time from its last line to its end, the interpreter's way and the quick way;
- ``kinsim run --no-record puma_circle_too_fast`` (a 0.25 s run) end to end: ``python -m
  kinsim`` (the quick exit) against the same command through ``kinsim.cli.main`` in a
  plain ``python -c`` (the interpreter's exit);
- a pool's shutdown once its one worker has run a scenario: kinsim's
  :class:`~kinsim.jobs.pool.WorkerPool` against a plain ``spawn`` pool whose worker loaded
  the same (``warm_worker``) and ran the same scenario.

    python benchmarks/exit.py [--repeat 5]
"""

from __future__ import annotations

import argparse
import multiprocessing as mp
import subprocess
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

from alternate import alternated

ROOT = Path(__file__).resolve().parent.parent
LOADED = """
import sys, time
import numpy as np
import kinsim.jobs.run
from kinsim.jobs.quick_exit import exit_status, leave_quickly
from kinsim.model.pose_kernels import pose_errors
if sys.argv[1] == "quick":
    leave_quickly()
    exit_status(0)
eye = np.eye(4)[None]
pose_errors(eye, eye)
sys.stdout.write(f"{time.time():.6f}\\n")
sys.stdout.flush()
"""
PLAIN_MAIN = "import sys\nfrom kinsim.cli import main\nraise SystemExit(main())"
RUN = ["run", "--no-record", "puma_circle_too_fast"]


def _teardown(mode: str) -> float:
    """Seconds from a loaded process's last line to its end."""
    proc = subprocess.Popen([sys.executable, "-c", LOADED, mode], stdout=subprocess.PIPE, text=True)
    assert proc.stdout is not None
    last = float(proc.stdout.readline())
    proc.wait()
    return time.time() - last


def _command(argv: list[str]) -> float:
    t0 = time.perf_counter()
    subprocess.run(argv, check=True, capture_output=True, cwd=ROOT)
    return time.perf_counter() - t0


def _run_one(path: str) -> None:
    from kinsim.jobs.parallel import Task, run_task

    run_task(Task(path, Path(path).stem, None, "none"))


def _shutdown(kinsim_pool: bool) -> float:
    """Seconds a pool's shutdown takes once its worker has run a short scenario."""
    from kinsim.jobs.pool import WorkerPool, init_worker, warm_worker

    path = str(ROOT / "scenarios" / "puma_circle_too_fast.toml")
    if kinsim_pool:
        pool = WorkerPool(1)
        executor = pool.executor
    else:
        executor = ProcessPoolExecutor(
            1, mp_context=mp.get_context("spawn"), initializer=init_worker, initargs=(None,)
        )
    executor.submit(warm_worker).result()
    executor.submit(_run_one, path).result()
    t0 = time.perf_counter()
    executor.shutdown()
    return time.perf_counter() - t0


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--repeat", type=int, default=5)
    args = parser.parse_args()
    rows = {
        "a loaded process's end": (lambda: _teardown("plain"), lambda: _teardown("quick")),
        "kinsim run (a short one), end to end": (
            lambda: _command([sys.executable, "-c", PLAIN_MAIN, *RUN]),
            lambda: _command([sys.executable, "-m", "kinsim", *RUN]),
        ),
        "a pool's shutdown after a run": (lambda: _shutdown(False), lambda: _shutdown(True)),
    }
    for name, (plain, quick) in rows.items():
        a, b = alternated(plain, quick, args.repeat)
        print(
            f"{name:37s} the interpreter's exit {min(a) * 1e3:7.1f} ms, the quick exit "
            f"{min(b) * 1e3:7.1f} ms (best of {args.repeat}): {min(a) - min(b):+.3f} s",
            flush=True,
        )


if __name__ == "__main__":
    main()
