"""Sweeps and ``kinsim run -j``: throughput on every core, start-up measured apart.

A random sweep of short PUMA 560 circles (0.1 s, 101 steps each; radius, height and servo
bandwidth drawn, seeded), run with ``run_sweep`` as ``kinsim sweep`` runs it, each into a
fresh folder:

- on the local pool with 1 worker and with every core's worth (2 here), each twice: with
  one variant (start-up: spawning the workers, importing MuJoCo, Rerun and the IK, loading
  the kernels, plus one variant) and with ``--variants`` (start-up plus the rest). A
  variant's steady cost is the difference over ``variants - 1``; the speed-up 1 -> N
  workers is that of the steady throughput (target >= 1.8x on 2 cores), and of the
  whole sweep as a user sees it;
- with ``--ray``, on a local Ray instance: ``ray.init`` timed on its own, Ray's workers
  started by a short sweep (timed; they outlive a sweep in the session), then the same
  two sweeps in that session; what a batch costs to send (the pickled sweep and its
  variants) and what its rows cost to return (pickled rows) are measured on their own;
  target: Ray's steady throughput within 1.2x of the pool's.
- throughput a core, with every core busy: a sweep of ``--long`` s circles (thousands of
  steps each, so that a variant's own start is small beside its steps) on every core's
  worth of workers, 6 variants a worker; the steady steps a second a core (from the
  variants' own wall times, less each worker's first and the last ones) against a bare
  ``mujoco.rollout`` step of the same model on one thread, measured in the same run
  (target >= 0.5);
- ``kinsim run --no-record -j 1`` and ``-j N`` of the default suite (every file in
  ``scenarios/``), alternated, best of ``--repeat`` (target: ``-j N`` faster).

The rows of every sweep are compared: the same verdicts and figures whatever runs them.

    python benchmarks/sweep.py [--variants 1000] [--repeat 2] [--ray]
"""

from __future__ import annotations

import argparse
import os
import pickle
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
SCENARIO = """robot = "puma560"
angle_unit = "deg"
length_unit = "m"
[path]
kind = "circle"
duration = 0.1
center = [0.5, 0.1, 0.3]
radius = 0.05
rpy = [180, 0, 0]
[tolerances]
settle = 0.05
"""
SWEEP = """scenario = "base.toml"
angle_unit = "deg"
length_unit = "m"
mode = "random"
samples = {n}
seed = 1
[[parameters]]
field = "path.radius"
range = [0.02, 0.1]
[[parameters]]
field = "path.center[2]"
range = [0.2, 0.4]
[[parameters]]
field = "sim.bandwidth"
range = [80.0, 160.0]
"""


def _sweeps(folder: Path, n: int) -> tuple[Any, Any]:
    """The one-variant and the ``n``-variant sweep (the same first variant)."""
    from kinsim.jobs.sweep_file import load_sweep

    (folder / "base.toml").write_text(SCENARIO)
    (folder / "one.toml").write_text(SWEEP.format(n=1))
    (folder / "all.toml").write_text(SWEEP.format(n=n))
    return load_sweep(folder / "one.toml"), load_sweep(folder / "all.toml")


def _timed(run: Callable[[], Any]) -> tuple[float, Any]:
    t0 = time.perf_counter()
    out = run()
    return time.perf_counter() - t0, out


def _measure(
    label: str, one: Any, all_: Any, folder: Path, **kw: Any
) -> tuple[float, float, float, list[Any]]:
    """Start-up, steady seconds a variant, the whole sweep's seconds, and its rows."""
    from kinsim.jobs.sweep import run_sweep

    tag = label.replace(" ", "_")
    t1, _ = _timed(lambda: run_sweep(one, folder / f"{tag}_1", **kw))
    tn, run = _timed(lambda: run_sweep(all_, folder / f"{tag}_n", **kw))
    n = len(run.rows)
    steady = (tn - t1) / (n - 1)
    start = t1 - steady
    print(
        f"{label:<14} start-up {start:5.2f} s, then {1 / steady:6.1f} variants/s "
        f"({steady * 1e3:5.1f} ms a variant); {n} variants in {tn:5.1f} s "
        f"({n / tn:5.1f} variants/s as a user sees it)",
        flush=True,
    )
    return start, steady, tn, [(r["verdict"], r["max_tracking"]) for r in run.rows]


def _ray(one: Any, all_: Any, folder: Path) -> tuple[float, list[Any]]:
    import ray

    from kinsim.jobs.pool import cores
    from kinsim.jobs.sweep import split_batches

    t_init, _ = _timed(
        lambda: ray.init(
            include_dashboard=False,
            log_to_driver=False,
            runtime_env={"env_vars": {"NUMBA_NUM_THREADS": "1", "RUST_LOG": "off"}},
        )
    )
    print(f"{'Ray (local)':<14} ray.init {t_init:5.2f} s (Ray's own start, apart)", flush=True)
    try:
        from kinsim.jobs.sweep import run_sweep
        from kinsim.jobs.sweep_file import load_sweep

        # Ray's workers outlive a sweep in its session: started here, by a sweep of a few
        # variants a core, they are not counted in the steady figure below.
        (folder / "warm.toml").write_text(SWEEP.format(n=4 * cores()))
        warm = load_sweep(folder / "warm.toml")
        t_warm, _ = _timed(lambda: run_sweep(warm, folder / "ray_warm", ray_address=""))
        print(f"{'':<14} its workers started by a sweep of {4 * cores()}: {t_warm:5.2f} s")
        _, steady, _, rows = _measure("Ray (local)", one, all_, folder, ray_address="")
        batches = split_batches(list(enumerate(all_.variants())), cores())  # as Ray gets them
        sent = pickle.dumps((all_, batches[0]))
        t_send, _ = _timed(lambda: [pickle.loads(pickle.dumps((all_, b))) for b in batches])
        back = pickle.dumps(rows[: len(batches[0])])
        print(
            f"{'':<14} a batch of {len(batches[0])} variants sent: {len(sent) / 1e3:.1f} kB "
            f"(all {len(batches)} pickled and unpickled in {t_send * 1e3:.1f} ms); its "
            f"rows back ~{len(back) / 1e3:.1f} kB",
            flush=True,
        )
    finally:
        ray.shutdown()
    return steady, rows


def _per_core(folder: Path, duration: float, n_cores: int) -> None:
    """Steady throughput a core of a sweep of long variants on every core, against a bare
    rollout step (see the module).

    From the variants' own wall times, not from the difference of two sweeps' totals
    (start-up overlaps the first variants there, and made that difference meaningless):
    a sweep of 6 variants a worker, all workers busy, less the first variant each worker
    takes (it builds and loads its model) and the last ones (they may run alone)."""
    from bare import bare_step

    from kinsim.jobs.sweep import run_sweep
    from kinsim.jobs.sweep_file import load_sweep
    from kinsim.scenario.load import load_scenario

    folder = folder / "long"  # its own base.toml
    folder.mkdir()
    (folder / "base.toml").write_text(SCENARIO.replace("duration = 0.1", f"duration = {duration}"))
    n = 6 * n_cores
    (folder / "long.toml").write_text(SWEEP.format(n=n))
    run = run_sweep(load_sweep(folder / "long.toml"), folder / "long_out", jobs=n_cores)
    rows = sorted(run.rows, key=lambda r: int(r["variant"]))
    steady = rows[n_cores:-n_cores]  # variants are handed out in order, one at a time
    steps = sum(int(r["steps"]) for r in steady)
    wall = sum(float(r["wall_time"]) for r in steady)  # each on its own worker
    per_core = steps / wall  # steps a second of one worker, as many workers as cores
    bare, _ = bare_step(load_scenario(folder / "base.toml"), steps // len(steady))
    share = per_core * bare
    first = [float(r["wall_time"]) for r in rows[:n_cores]]
    print(
        f"throughput a core ({duration:g} s circles, {len(steady)} of {n} variants on "
        f"{n_cores} workers, each {steps // len(steady):,} steps in {wall / len(steady):.2f} s; "
        f"a worker's first {min(first):.2f}-{max(first):.2f} s): {per_core:,.0f} steps/s a "
        f"core against a bare rollout's {1 / bare:,.0f} on one thread: {share:.2f} of bare "
        f"(target >= 0.5: {'met' if share >= 0.5 else 'MISSED'})",
        flush=True,
    )


def _suite(jobs: int, repeat: int) -> float:
    best = float("inf")
    env = {**os.environ, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")}
    cmd = [sys.executable, "-m", "kinsim", "run", "--no-record", "-j", str(jobs)]
    for _ in range(repeat):
        t, proc = _timed(lambda: subprocess.run(cmd, cwd=ROOT, env=env, capture_output=True))
        if proc.returncode != 0:
            raise SystemExit(f"kinsim run -j {jobs} failed:\n{proc.stderr.decode()[-2000:]}")
        best = min(best, t)
    return best


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--variants", type=int, default=1000)
    parser.add_argument("--repeat", type=int, default=2, help="kinsim run -j: best of")
    parser.add_argument("--ray", action="store_true", help="also run on a local Ray instance")
    parser.add_argument("--no-suite", action="store_true", help="skip kinsim run -j")
    parser.add_argument("--long", type=float, default=20.0, help="throughput's circles [s]")
    args = parser.parse_args()
    from kinsim.jobs.pool import cores

    n_cores = cores()
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        one, all_ = _sweeps(folder, args.variants)
        _, s1, w1, rows1 = _measure("1 worker", one, all_, folder, jobs=1)
        _, sn, wn, rowsn = _measure(f"{n_cores} workers", one, all_, folder, jobs=n_cores)
        assert rowsn == rows1, "rows differ between 1 and N workers"
        target = 0.9 * n_cores
        print(
            f"speed-up 1 -> {n_cores} workers: x{s1 / sn:.2f} steady (target >= {target:.1f}: "
            f"{'met' if s1 / sn >= target else 'MISSED'}), x{w1 / wn:.2f} whole sweeps"
        )
        _per_core(folder, args.long, n_cores)
        if args.ray:
            sr, rowsr = _ray(one, all_, folder)
            assert rowsr == rows1, "rows differ between the pool and Ray"
            print(
                f"Ray / pool, steady a variant: x{sr / sn:.2f} (target <= 1.2: "
                f"{'met' if sr / sn <= 1.2 else 'MISSED'})"
            )
    if not args.no_suite:
        t1 = tn = 0.0
        for _ in range(args.repeat):  # alternated, so that both see the same machine
            t1 = _suite(1, 1) if not t1 else min(t1, _suite(1, 1))
            tn = _suite(n_cores, 1) if not tn else min(tn, _suite(n_cores, 1))
        print(
            f"kinsim run (default suite): -j 1 {t1:.1f} s, -j {n_cores} {tn:.1f} s: "
            f"x{t1 / tn:.2f} (target > 1: {'met' if tn < t1 else 'MISSED'})"
        )


if __name__ == "__main__":
    main()
