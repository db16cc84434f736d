"""Sweeps: variants a second for many short variants, and the speed-up from more workers.

A random sweep of ``--variants`` short PUMA 560 circles (0.1 s, 101 steps each; radius,
height and servo bandwidth drawn, seeded) run on the local pool with 1 worker, then with
2 (target: >= 1.8x on 2 cores), each into a fresh folder; the same rows both times.
Worker start-up (MuJoCo, Rerun, the compiled IK: 2-3 s a process) is included, as a
user sees it. With ``--ray`` the same sweep runs once more on a local Ray instance.

    python benchmarks/sweep.py [--variants 1000] [--ray]
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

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


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--variants", type=int, default=1000)
    parser.add_argument("--ray", action="store_true", help="also run on a local Ray instance")
    args = parser.parse_args()

    from kinsim.jobs.sweep import run_sweep
    from kinsim.jobs.sweep_file import load_sweep

    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        (folder / "base.toml").write_text(SCENARIO)
        (folder / "s.toml").write_text(SWEEP.format(n=args.variants))
        sweep = load_sweep(folder / "s.toml")
        seconds = {}
        rows = {}
        runs = [("1 worker", 1, None), ("2 workers", 2, None)]
        if args.ray:
            runs.append(("Ray (local)", None, ""))
        for label, jobs, ray in runs:
            t0 = time.perf_counter()
            run = run_sweep(sweep, folder / label.replace(" ", "_"), jobs=jobs, ray_address=ray)
            seconds[label] = time.perf_counter() - t0
            rows[label] = [(r["verdict"], r["max_tracking"]) for r in run.rows]
            per = sum(r["wall_time"] for r in run.rows) / len(run.rows)
            print(
                f"{label:<12} {len(run.rows)} variants in {seconds[label]:6.1f} s: "
                f"{len(run.rows) / seconds[label]:6.1f} variants/s "
                f"({per * 1e3:.0f} ms a variant in its worker)",
                flush=True,
            )
        speedup = seconds["1 worker"] / seconds["2 workers"]
        print(
            f"speed-up 1 -> 2 workers: x{speedup:.2f} (target >= 1.8: "
            f"{'PASS' if speedup >= 1.8 else 'MISS'})"
        )
        assert all(v == rows["1 worker"] for v in rows.values()), "rows differ between runs"


if __name__ == "__main__":
    main()
