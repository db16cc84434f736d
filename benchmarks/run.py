"""End-to-end speed of scenario runs.

Prints, on this machine:

* the wall time of the PUMA 560 circle scenario end to end (IK, simulation, comparison,
  recording), per run and normalised to 2,000 steps (target <= 1 s for 2,000 steps), and
  against a bare ``mj_step`` loop of the same model and step count measured in the same
  run (what the physics alone costs);
* the share of it spent writing the recording (target <= 10%);
* the wall time of the whole default suite, every file in scenarios/ (target <= 30 s);
* a run's cost a step, start-up excluded: the PUMA circle made ``--long`` s long minus the
  same circle ``--short`` s long (the difference of their wall and CPU times over the
  difference of their steps), against a bare ``mujoco.rollout`` step of the same model
  holding the circle's first command, one thread, measured in the same run. "Speed" is
  the bare step's cost over the run's (target >= 0.5 in wall time); CPU time counts every
  thread (the physics steps on a second one).

Rerun and MuJoCo are imported before any clock starts: the first import of rerun alone
takes ~0.7 s, which is start-up, not the cost of a run.

    python benchmarks/run.py [--repeat 3] [--short 60 --long 600] [--only-cost]

``--repeat`` is the timed runs of the circle, and with ``--only-cost`` the rounds of the cost
a step.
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
    parser.add_argument("--short", type=float, default=60.0, help="short circle [s]")
    parser.add_argument("--long", type=float, default=600.0, help="long circle [s]")
    parser.add_argument("--only-cost", action="store_true", help="only the cost a step")
    args = parser.parse_args()
    if args.only_cost:
        cost_a_step(args.short, args.long, args.repeat)
        return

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


def timed_run(text: str, logs: Path) -> tuple[int, float, float]:
    """Steps, wall [s] and CPU [s] (every thread) of one run of scenario ``text``."""
    from kinsim.jobs.preflight import prepare
    from kinsim.jobs.run import run_scenario
    from kinsim.scenario.load import load_scenario

    path = logs / "circle.toml"
    path.write_text(text)
    sc = load_scenario(path)
    (item,) = prepare([sc], logs)
    w0, c0 = time.perf_counter(), time.process_time()
    r = run_scenario(sc, logs, sim=item.sim, keep="none")
    wall, cpu = time.perf_counter() - w0, time.process_time() - c0
    assert r.verdict == "pass", r.verdict
    return r.steps, wall, cpu


def cost_a_step(short: float, long: float, rounds: int = 1) -> None:
    """A run's marginal cost a step against a bare ``mujoco.rollout`` step, over
    ``rounds`` rounds (short run, long run, bare rollout, one after the other): each
    round's figures, then the median round's and the best round's. A run keeps two
    threads busy, so it feels a machine whose second core is shared far more than the
    one-thread bare step does: the rounds show that spread."""
    import re

    import rerun  # noqa: F401  (start-up cost kept out of the timings)
    from bare import bare_step

    from kinsim.scenario.load import load_scenario

    base = (ROOT / "scenarios" / "puma_circle.toml").read_text()
    sc = load_scenario(ROOT / "scenarios" / "puma_circle.toml")
    print(
        f"cost a step (puma_circle {long:g} s minus {short:g} s, world and torque checks on, "
        f"recording written; bare: mujoco.rollout of the same model, one thread)"
    )
    figures = []
    with tempfile.TemporaryDirectory() as tmp:
        logs = Path(tmp)
        timed_run(re.sub(r"duration = [0-9.]+", "duration = 2", base), logs)  # warm
        for r in range(rounds):
            n1, w1, c1 = timed_run(re.sub(r"duration = [0-9.]+", f"duration = {short}", base), logs)
            n2, w2, c2 = timed_run(re.sub(r"duration = [0-9.]+", f"duration = {long}", base), logs)
            steps = n2 - n1
            run_wall, run_cpu = (w2 - w1) / steps, (c2 - c1) / steps
            # The bare physics: the same model, one thread, the servos holding the first
            # command.
            bare_wall, bare_cpu = bare_step(sc, steps)
            figures.append((bare_wall / run_wall, run_wall, run_cpu, bare_wall, bare_cpu))
            print(
                f"  round {r + 1}: run {run_wall * 1e6:6.2f} us wall, {run_cpu * 1e6:6.2f} us CPU; "
                f"bare {bare_wall * 1e6:5.2f} us wall, {bare_cpu * 1e6:5.2f} us CPU "
                f"({steps:,} steps)"
            )
    ranked = sorted(figures)
    picks = [("median", ranked[len(ranked) // 2])] if rounds > 1 else []
    for label, (speed, run_wall, run_cpu, bare_wall, bare_cpu) in [*picks, ("best", ranked[-1])]:
        print(
            f"  {label:6s} run at {speed:.2f} of a bare step in wall time (target >= 0.5: "
            f"{'PASS' if speed >= 0.5 else 'MISS'}), {bare_cpu / run_cpu:.2f} in CPU time: "
            f"{run_wall * 1e6:.2f} us wall and {run_cpu * 1e6:.2f} us CPU a step against "
            f"{bare_wall * 1e6:.2f}"
        )


if __name__ == "__main__":
    main()
