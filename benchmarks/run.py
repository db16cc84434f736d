"""End-to-end speed of scenario runs.

Prints, on this machine:

* the wall time of the PUMA 560 circle scenario end to end (IK, simulation, comparison,
  recording), per run and normalised to 2,000 steps (target <= 1 s for 2,000 steps), and
  against a bare ``mj_step`` loop of the same model and step count measured in the same
  run (what the physics alone costs);
* the share of it spent writing the recording (target <= 10%);
* the wall time of the whole default suite, every file in scenarios/ (target <= 30 s).

Rerun and MuJoCo are imported before any clock starts: the first import of rerun alone
takes ~0.7 s, which is start-up, not the cost of a run.

    python benchmarks/run.py [--repeat 3]
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--repeat", type=int, default=3, help="timed runs; the best is kept")
    args = parser.parse_args()

    import rerun  # noqa: F401  (start-up cost kept out of the timings)

    from kinsim.jobs.run import run_scenario
    from kinsim.physics.engine import mujoco
    from kinsim.physics.harness import Simulation
    from kinsim.scenario.load import load_scenario, scenario_files

    circle = load_scenario(ROOT / "scenarios" / "puma_circle.toml")
    with tempfile.TemporaryDirectory() as tmp:
        logs = Path(tmp)
        run_scenario(circle, logs)  # warm caches (model compile paths, numpy)
        best = None
        for _ in range(args.repeat):
            r = run_scenario(circle, logs)
            if best is None or r.wall_time < best.wall_time:
                best = r
        assert best is not None

        # Baseline: the bare physics, one mj_step per sample on the same compiled model.
        sim = Simulation(circle.mechanism, circle.sim)
        model, data = sim.model, mujoco.MjData(sim.model)
        bare = []
        for _ in range(args.repeat):
            mujoco.mj_resetData(model, data)
            t0 = time.perf_counter()
            for _ in range(best.steps):
                mujoco.mj_step(model, data)
            bare.append(time.perf_counter() - t0)
        t_bare = min(bare)

        per_2000 = best.wall_time / best.steps * 2000
        share = best.record_time / best.wall_time
        print(f"puma_circle: {best.steps} steps (dt {sim.settings.timestep * 1e3:g} ms)")
        print(
            f"  end to end        {best.wall_time:7.3f} s   ({per_2000:.3f} s per 2,000 steps; "
            f"target <= 1 s: {'PASS' if per_2000 <= 1.0 else 'MISS'})"
        )
        print(
            f"  bare mj_step loop {t_bare:7.3f} s   (end to end / bare physics "
            f"x{best.wall_time / t_bare:.2f})"
        )
        print(
            f"  recording         {best.record_time:7.3f} s   ({share * 100:.1f}% of the run; "
            f"target <= 10%: {'PASS' if share <= 0.10 else 'MISS'})"
        )

        files = scenario_files(ROOT / "scenarios")
        scenarios = [load_scenario(f) for f in files]
        t0 = time.perf_counter()
        results = [run_scenario(s, logs) for s in scenarios]
        suite = time.perf_counter() - t0
        print(
            f"default suite: {len(results)} scenarios, {sum(r.steps for r in results):,} steps, "
            f"{suite:.2f} s (target <= 30 s: {'PASS' if suite <= 30 else 'MISS'})"
        )
        slowest = sorted(results, key=lambda r: -r.wall_time)[:3]
        print("  slowest: " + ", ".join(f"{r.name} {r.wall_time:.2f} s" for r in slowest))
        assert all(np.isfinite(r.max_consistency) for r in results)


if __name__ == "__main__":
    main()
