"""What the world and motor checks cost a run, against the same run without them.

For each scenario, the best of ``--repeat`` runs end to end (plan, simulate, measure,
judge; no recording) twice in the same process: with the checks (the world clearance at
every sample that can matter, the torque tally and the inverse-dynamics preflight) and
with them switched off (``Simulation.world`` answering None and no motor limits), the
same IK and physics otherwise. Prints both times and the checks' share of the run
(target: at most 15%), at the scenario's own duration and stretched to ``--long`` seconds
(the same path, slower: what a long run pays a step).

    python benchmarks/world_cost.py [--repeat 5] [--long 60]
"""

from __future__ import annotations

import argparse
import dataclasses
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
SCENARIOS = ("puma_circle", "ur5e_poses", "panda_line", "stanford_line")
"""Scenarios whose IK is the same without the checks (a collision_free policy's is not)."""


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--repeat", type=int, default=5, help="timed runs; the best is kept")
    parser.add_argument("--long", type=float, default=60.0, help="[s] the stretched duration")
    args = parser.parse_args()

    from kinsim.physics.harness import Simulation
    from kinsim.scenario.load import load_scenario
    from kinsim.scenario.stream import stream_run

    def best(scenario: object, checks: bool) -> float:
        times = []
        for _ in range(args.repeat):
            sim = Simulation(scenario.simulated, scenario.sim, scenario.obstacles)  # type: ignore[attr-defined]
            if not checks:
                sim.world = lambda: None  # type: ignore[method-assign]
                sim.torque_limits = np.full_like(sim.torque_limits, np.inf)
            t0 = time.perf_counter()
            stream_run(scenario, sim)  # type: ignore[arg-type]
            times.append(time.perf_counter() - t0)
        return min(times)

    print(f"{'scenario':<16} {'steps':>6} {'with [s]':>9} {'without [s]':>11} {'share':>7}")
    for name in SCENARIOS:
        base = load_scenario(ROOT / "scenarios" / f"{name}.toml")
        stream_run(base)  # warm: kernels, caches
        stretched = dataclasses.replace(
            base, motion=dataclasses.replace(base.motion, duration=args.long)
        )
        for sc in (base, stretched):
            on, off = best(sc, True), best(sc, False)
            steps = round(sc.motion.duration / sc.sim.timestep) + 1
            print(f"{name:<16} {steps:>6} {on:>9.3f} {off:>11.3f} {(on - off) / on:>7.1%}")


if __name__ == "__main__":
    main()
