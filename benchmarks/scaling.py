"""How cost grows with the size of the work: time and memory, and the fitted exponents.

Four series, each timed as a user would call it, with the memory it needs beside it:

- numeric IK against the number of joints (6, 7, 9, 12: random revolute DH chains, 40
  reachable targets from FK of random configurations, ``kinsim.ik.numeric.solver.solve_numeric``
  with 8 restarts): time a target, tracemalloc peak;
- a run against its duration (the PUMA circle of ``scenarios/puma_circle.toml`` with its
  duration set to 1 to 600 s, no recording, each in a fresh process): wall time, peak RSS;
- FK against the batch (1 to 10^6 PUMA configurations, ``robot.fk``): time, tracemalloc
  peak (the result itself is 128 bytes a configuration);
- a sweep against its variants (1 to 100 random 0.1 s PUMA circles on one worker, as
  ``benchmarks/sweep.py``): wall time, the parent's tracemalloc peak.

Each exponent is the least-squares slope of log(cost) against log(size) over the upper
half of the sizes (where fixed start-up costs no longer dominate); expected: IK time about
1 to 2 in the joints (a Jacobian is 6 x n, its normal matrix n x n, the FK walk n links),
run, FK and sweep time and FK memory 1, run and sweep memory 0 to 1 (a run keeps its
per-sample arrays; a sweep one row a variant). The picture goes to ``docs/scaling.png``.

Findings on the development machine (2 cores): see the printed ``note`` lines; a cost that
grows faster than expected is named there.

    python benchmarks/scaling.py [--quick] [--out docs/scaling.png]
"""

from __future__ import annotations

import argparse
import json
import math
import os
import re
import subprocess
import sys
import tempfile
import time
import tracemalloc
from collections.abc import Callable
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent

Series = dict[str, object]


def fit(sizes: list[float], costs: list[float]) -> float:
    """Slope of log(cost) on log(size) over the upper half of the points."""
    k = max(2, len(sizes) // 2)
    x, y = np.log(sizes[-k:]), np.log(np.maximum(costs[-k:], 1e-30))
    return float(np.polyfit(x, y, 1)[0])


def peak_bytes(fn: Callable[[], object]) -> tuple[float, int]:
    """(seconds, tracemalloc peak [bytes]) of one call; the time from a run untraced."""
    t0 = time.perf_counter()
    fn()
    seconds = time.perf_counter() - t0
    tracemalloc.start()
    fn()
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    return seconds, peak


def random_arm(dof: int, rng: np.random.Generator):  # type: ignore[no-untyped-def]
    from kinsim.model.chain import SerialChain
    from kinsim.model.dh import Convention, DHRow, DHTable, JointType

    rows = []
    for _ in range(dof):
        alpha = float(rng.choice([math.pi / 2, -math.pi / 2, rng.uniform(-3, 3)]))
        rows.append(
            DHRow(
                JointType.REVOLUTE,
                alpha,
                float(rng.uniform(0.05, 0.4)),
                float(rng.uniform(-0.2, 0.2)),
                0.0,
                -math.pi,
                math.pi,
            )
        )
    return SerialChain(DHTable(f"random{dof}", Convention.MODIFIED, tuple(rows)))


def ik_series(quick: bool) -> Series:
    from kinsim.ik.numeric.solver import solve_numeric

    sizes = [6, 7, 9, 12]
    times, mems, solved = [], [], []
    m = 10 if quick else 40
    for dof in sizes:
        arm = random_arm(dof, np.random.default_rng(dof))
        targets = arm.fk(arm.random_q(m, np.random.default_rng(100 + dof)))
        solve_numeric(arm, targets[:2], None, restarts=8, every_seed=False)  # compile, seeds
        call = lambda a=arm, t=targets: solve_numeric(a, t, None, restarts=8, every_seed=False)  # noqa: E731
        seconds = min(peak_bytes(call)[0] for _ in range(5))
        peak = peak_bytes(call)[1]
        ok = solve_numeric(arm, targets, None, restarts=8, every_seed=False)[1]
        times.append(seconds / m)
        mems.append(peak / m)
        solved.append(float(ok.mean()))
    return {
        "name": "numeric IK vs joints",
        "unit": "joints",
        "sizes": sizes,
        "time": times,
        "memory": mems,
        "extra": [f"{s:.0%} solved" for s in solved],
        "expected": "1-2",
    }


CHILD = """
import json, resource, sys, time
from pathlib import Path
from kinsim.jobs.run import run_scenario
from kinsim.scenario.load import load_scenario
s = load_scenario(sys.argv[1])
t0 = time.perf_counter()
r = run_scenario(s, None, keep="none")  # as `kinsim run` runs it
wall = time.perf_counter() - t0
print(json.dumps({"wall": wall, "steps": r.steps,
                  "rss": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024}))
"""


def run_series(quick: bool) -> Series:
    text = (ROOT / "scenarios" / "puma_circle.toml").read_text()
    sizes = [1.0, 10.0, 60.0] if quick else [1.0, 10.0, 60.0, 200.0, 600.0]
    times, mems, steps = [], [], []
    with tempfile.TemporaryDirectory() as tmp:
        for duration in sizes:
            path = Path(tmp) / f"circle_{duration:g}.toml"
            path.write_text(re.sub(r"(?m)^duration = .*$", f"duration = {duration}", text))
            out = subprocess.run(
                [sys.executable, "-c", CHILD, str(path)],
                capture_output=True,
                text=True,
                check=True,
                env={**os.environ, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")},
            )
            row = json.loads(out.stdout.strip().splitlines()[-1])
            times.append(row["wall"])
            mems.append(row["rss"])
            steps.append(row["steps"])
    return {
        "name": "run vs duration",
        "unit": "s simulated",
        "sizes": sizes,
        "time": times,
        "memory": mems,
        "extra": [f"{n:,} steps" for n in steps],
        "expected": "1 (time), 0-1 (memory)",
    }


def fk_series(quick: bool) -> Series:
    import kinsim
    from kinsim.model import fastfk

    robot = kinsim.load_robot("puma560")
    fastfk.kernels()
    top = 5 if quick else 6
    sizes = [10**e for e in range(top + 1)]
    times, mems = [], []
    for n in sizes:
        q = robot.random_q(n, np.random.default_rng(n))
        robot.fk(q)
        best = min(peak_bytes(lambda q=q: robot.fk(q))[0] for _ in range(3 if n >= 10**5 else 20))
        times.append(best)
        mems.append(peak_bytes(lambda q=q: robot.fk(q))[1])
    return {
        "name": "FK vs batch",
        "unit": "configurations",
        "sizes": sizes,
        "time": times,
        "memory": mems,
        "extra": [f"{t / n * 1e9:.0f} ns/config" for t, n in zip(times, sizes, strict=True)],
        "expected": "1",
    }


def sweep_series(quick: bool) -> Series:
    sys.path.insert(0, str(ROOT / "benchmarks"))
    from sweep import SCENARIO, SWEEP  # type: ignore[import-not-found]

    from kinsim.jobs.sweep import run_sweep
    from kinsim.jobs.sweep_file import load_sweep

    sizes = [1, 3, 10, 30] if quick else [1, 3, 10, 30, 100]
    times, mems = [], []
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        (folder / "base.toml").write_text(SCENARIO)
        # One sweep first: the parent's own imports are not a sweep's cost.
        (folder / "s.toml").write_text(SWEEP.format(n=1))
        run_sweep(load_sweep(folder / "s.toml"), folder / "warm", jobs=1)
        for n in sizes:
            (folder / "s.toml").write_text(SWEEP.format(n=n))
            sweep = load_sweep(folder / "s.toml")
            tracemalloc.start()
            t0 = time.perf_counter()
            run_sweep(sweep, folder / f"out{n}", jobs=1)
            times.append(time.perf_counter() - t0)
            mems.append(tracemalloc.get_traced_memory()[1])
            tracemalloc.stop()
    return {
        "name": "sweep vs variants",
        "unit": "variants",
        "sizes": sizes,
        "time": times,
        "memory": mems,
        "extra": [f"{t / n:.2f} s/variant" for t, n in zip(times, sizes, strict=True)],
        "expected": "1 (time), 0-1 (memory)",
    }


def draw(series: list[Series], out: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(series), figsize=(4.2 * len(series), 3.8))
    for ax, s in zip(np.atleast_1d(axes), series, strict=True):
        sizes = s["sizes"]
        ax.loglog(sizes, s["time"], "o-", color="tab:blue", label="time [s]")
        ax.set_xlabel(str(s["unit"]))
        ax.set_ylabel("time [s]", color="tab:blue")
        ax2 = ax.twinx()
        ax2.loglog(sizes, np.asarray(s["memory"]) / 1e6, "s--", color="tab:orange")
        ax2.set_ylabel("memory [MB]", color="tab:orange")
        ax.set_title(
            f"{s['name']}\ntime ~ n^{s['time_exp']:.2f}, memory ~ n^{s['mem_exp']:.2f}",
            fontsize=9,
        )
        ax.grid(True, which="both", alpha=0.3)
        if max(sizes) / min(sizes) < 10:  # type: ignore[operator]
            ax.set_xticks(sizes, [str(v) for v in sizes])  # type: ignore[arg-type]
            ax.minorticks_off()
    fig.suptitle("kinsim: how cost grows (benchmarks/scaling.py)", fontsize=10)
    fig.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=110)


NOTES = {
    "numeric IK vs joints": (
        "IK memory is a target's share of the batch's arrays (a (6, n) Jacobian, an "
        "(n, n) normal matrix per target); time also counts the iterations and restarts a "
        "harder random arm needs, so the exponent mixes cost a step with steps."
    ),
    "run vs duration": (
        "time is linear in the steps; memory is flat run as `kinsim run` runs it "
        "(keep='none': the verdict's tallies are streamed; kept arrays, keep='full', the "
        "Python API's default, grow by ~2.4 kB a 1 kHz step by design)"
    ),
    "FK vs batch": (
        "FK below 512 configurations is the numpy kernel's fixed per-call cost (time "
        "flat: ~150 Python-level array operations, 0.1-0.3 ms, the same for 1 as for 100 "
        "configurations; a compiled path for small batches would need a traced copy of "
        "the numpy kernel to keep its bits); above, the compiled program: linear, memory "
        "= the result (128 B a configuration)"
    ),
    "sweep vs variants": (
        "a sweep pays its worker's start-up (MuJoCo, Rerun, compiled IK: 2-3 s) once, "
        "then a variant each: the slope approaches 1 as the variants outweigh the start-up "
        "(below ~30 variants the start-up dominates); the parent keeps one row a variant"
    ),
}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help="fewer and smaller sizes")
    parser.add_argument("--out", type=Path, default=ROOT / "docs" / "scaling.png")
    parser.add_argument(
        "--only", nargs="*", choices=["ik", "run", "fk", "sweep"], help="some series only"
    )
    args = parser.parse_args()
    makers = {"ik": ik_series, "run": run_series, "fk": fk_series, "sweep": sweep_series}
    chosen = args.only or list(makers)
    series = []
    print(f"load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores")
    for key in chosen:
        t0 = time.perf_counter()
        s = makers[key](args.quick)
        sizes = [float(v) for v in s["sizes"]]  # type: ignore[attr-defined]
        s["time_exp"] = fit(sizes, s["time"])  # type: ignore[arg-type]
        s["mem_exp"] = fit(sizes, s["memory"])  # type: ignore[arg-type]
        series.append(s)
        print(f"\n{s['name']} ({time.perf_counter() - t0:.0f} s to measure)")
        for size, t, mem, extra in zip(
            s["sizes"],  # type: ignore[call-overload]
            s["time"],  # type: ignore[call-overload]
            s["memory"],  # type: ignore[call-overload]
            s["extra"],  # type: ignore[call-overload]
            strict=True,
        ):
            print(f"  {size:>10,} {s['unit']}: {t:10.4g} s  {mem / 1e6:9.3f} MB  {extra}")
        print(
            f"  exponent: time {s['time_exp']:.2f}, memory {s['mem_exp']:.2f} "
            f"(expected {s['expected']})"
        )
        print(f"  note: {NOTES[str(s['name'])]}")
    draw(series, args.out)
    print(f"\npicture: {args.out}")


if __name__ == "__main__":
    main()
