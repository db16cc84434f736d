"""How long a kinsim process takes to start running, against the same process made to
import what kinsim no longer loads at start-up.

A process that runs a scenario used to import two packages it does not use there:

- all of ``scipy.linalg``, when numba's CPU target first loads (its BLAS check imports
  ``scipy.linalg.cython_blas``, and Python imports the package first); kinsim now loads
  that module and ``cython_lapack`` alone (:func:`kinsim.model.jit.load_blas`);
- dm_control's ``mjcf``, which writes models, where a run reads its model's text from disk
  (:mod:`kinsim.physics.stored`); it is now imported on first use
  (:mod:`kinsim.physics.engine`).

The baseline is the same code in processes that import both first (what every process
paid before: a ``sitecustomize`` module on ``PYTHONPATH``, so that pool workers do too),
measured alternately with it in the same run; each figure the median and the best of
``--repeat`` fresh processes:

- a process that imports ``kinsim.jobs.run`` and loads the PUMA 560's compiled closed form
  (its first kernel) and its model (from the stored text);
- ``kinsim run --no-record puma_circle_too_fast`` (a 0.25 s run) end to end;
- a worker of ``kinsim run -j`` and of sweeps: from the pool's start until its warm-up is
  done (:class:`kinsim.jobs.pool.WorkerPool`).

    python benchmarks/start_up.py [--repeat 7]
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

from alternate import alternated

ROOT = Path(__file__).resolve().parent.parent
OLD_IMPORTS = "import scipy.linalg\nfrom dm_control import mjcf\n"
LOADS = """
import kinsim.jobs.run
from kinsim.ik.closed import closed_form
from kinsim.ik.robot import load_robot
from kinsim.physics.harness import Simulation
from kinsim.physics.settings import SimSettings
robot = load_robot("puma560")
closed_form(robot)
Simulation(robot, SimSettings())
"""
RUN = "import sys\nfrom kinsim.cli import program\nsys.argv[1:] = {argv!r}\nprogram()\n"
ARGV = ["run", "--no-record", "puma_circle_too_fast"]
WORKER = """
import time
from kinsim.jobs.pool import WorkerPool
t0 = time.perf_counter()
pool = WorkerPool(1)
pool.warm_up()
for ready in pool.ready:
    ready.result()
print(time.perf_counter() - t0)
pool.stop()
"""
CHECK = "import sys\nassert 'scipy.linalg' in sys.modules and 'dm_control.mjcf' in sys.modules\n"


def _env(old: Path | None) -> dict[str, str]:
    env = {**os.environ, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")}
    if old is not None:
        env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(old), env.get("PYTHONPATH")]))
    return env


def _wall(code: str, old: Path | None) -> float:
    t0 = time.perf_counter()
    subprocess.run(
        [sys.executable, "-c", code], check=True, capture_output=True, cwd=ROOT, env=_env(old)
    )
    return time.perf_counter() - t0


def _printed(code: str, old: Path | None) -> float:
    done = subprocess.run(
        [sys.executable, "-c", code],
        check=True,
        capture_output=True,
        cwd=ROOT,
        env=_env(old),
        text=True,
    )
    return float(done.stdout.split()[-1])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--repeat", type=int, default=7)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        old = Path(tmp)
        (old / "sitecustomize.py").write_text(OLD_IMPORTS)
        _wall(CHECK, old)  # the baseline does import them, and kinsim now does not:
        _wall(LOADS + CHECK.replace("assert", "assert not").replace(" and ", " or "), None)
        rows: dict[str, Callable[[Path | None], float]] = {
            "import, first kernel and model": lambda o: _wall(LOADS, o),
            "kinsim run (a short one), end to end": lambda o: _wall(RUN.format(argv=ARGV), o),
            "a pool worker's start and warm-up": lambda o: _printed(WORKER, o),
        }
        for name, measure in rows.items():
            _report(
                name, *alternated(lambda m=measure: m(old), lambda m=measure: m(None), args.repeat)
            )


def _report(name: str, a: list[float], b: list[float]) -> None:
    before, now = statistics.median(a), statistics.median(b)
    print(
        f"{name:37s} with the old imports {before:6.3f} s (best {min(a):.3f}), now "
        f"{now:6.3f} s (best {min(b):.3f}): median {before - now:+.3f} s, x{before / now:.2f}",
        flush=True,
    )


if __name__ == "__main__":
    main()
