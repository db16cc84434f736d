"""Where a run's time goes, a step, on one core: what bounds a sweep's throughput a core.

A sweep keeps every core busy with variants, so a variant's run has one core for both
of its threads (planning, and MuJoCo with the measures). This script pins itself to one
core and runs the PUMA 560 circle (``scenarios/puma_circle.toml``, world and torque
checks on, no recording) made ``--short`` and ``--long`` seconds long; each stage's CPU
time (its thread's own, summed over its calls) over the difference of the two runs'
steps is its cost a step, start-up excluded. Beside it, a bare ``mujoco.rollout`` step of
the same model on the same core (``benchmarks/bare.py``), measured in the same run.

The stages are a run's own methods, timed from outside (wrapped here, not changed):

- MuJoCo's steps and their records (``Stepper.advance``);
- the rest of the physics thread: the measures against FK, the world's clearance, the
  model's consistency, inverse dynamics and the torque preflight;
- planning (``PlanStream``): the IK of every closed-form branch (of which the compiled
  IK alone, ``Binding.solve``, is printed apart), tracking each branch and the world's
  planning;
- the commanded rates (differentiated on the main thread while MuJoCo steps);
- judging a piece and handing it out.

It prints the rounds' median of each, the whole run's CPU a step, its ratio to the bare
step of its round (measured before and after it, the faster kept: the host's speed
drifts), and what 0.5 of a bare step (the issue's target a core) leaves against what
MuJoCo and the IK alone take.

    python benchmarks/run_stages.py [--short 30] [--long 150] [--repeat 3]
"""

from __future__ import annotations

import argparse
import functools
import os
import tempfile
import time
from collections import defaultdict
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
STAGES = (
    ("physics", "MuJoCo's steps and their records"),
    ("physics thread, rest", "measures vs FK, clearance, consistency, inverse dynamics"),
    ("planning", "IK of every branch, tracking, world planning"),
    ("  of which IK kernel", "the compiled IK of every branch"),
    ("commanded rates", "differentiated while MuJoCo steps"),
    ("judging, pieces", "tallies and each piece handed out"),
)


def _timed(owner: Any, name: str, into: defaultdict[str, float], key: str) -> None:
    """Wrap ``owner.name`` so that its calling thread's CPU time adds up in ``into[key]``."""
    func: Callable[..., Any] = getattr(owner, name)

    @functools.wraps(func)
    def timed(*args: Any, **kwargs: Any) -> Any:
        t0 = time.thread_time()
        try:
            return func(*args, **kwargs)
        finally:
            into[key] += time.thread_time() - t0

    setattr(owner, name, timed)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--short", type=float, default=30.0, help="short circle [s]")
    parser.add_argument("--long", type=float, default=150.0, help="long circle [s]")
    parser.add_argument("--repeat", type=int, default=3, help="rounds (medians printed)")
    args = parser.parse_args()
    core = min(os.sched_getaffinity(0))
    os.sched_setaffinity(0, {core})  # before any thread starts: all of them on it

    from bare import bare_step

    from kinsim.ik.closed_form import geometric
    from kinsim.jobs.run import run_scenario
    from kinsim.physics import rollout
    from kinsim.scenario import plan, stream
    from kinsim.scenario.load import load_scenario

    spent: defaultdict[str, float] = defaultdict(float)
    _timed(rollout.Stepper, "advance", spent, "physics")
    _timed(stream._Pipeline, "_simulate", spent, "physics thread")
    _timed(plan.PlanStream, "__call__", spent, "planning")
    _timed(geometric.Binding, "solve", spent, "  of which IK kernel")
    _timed(stream._Pipeline, "_commanded_rates", spent, "commanded rates")
    _timed(stream._Pipeline, "_finish", spent, "judging, pieces")

    base = (ROOT / "scenarios" / "puma_circle.toml").read_text()

    def circle(seconds: float) -> Any:
        text = base.replace("duration = 4.0", f"duration = {seconds}")
        assert text != base
        with tempfile.TemporaryDirectory() as tmp:
            path = Path(tmp) / "puma_circle.toml"
            path.write_text(text)
            return load_scenario(path)

    short, long = circle(args.short), circle(args.long)
    run_scenario(short, None, keep="none")  # warm: kernels loaded, model text kept

    def measured(sc: Any) -> tuple[dict[str, float], float, int]:
        spent.clear()
        c0 = time.process_time()
        result = run_scenario(sc, None, keep="none")
        assert result.ok, result.reasons
        return dict(spent), time.process_time() - c0, result.steps

    rounds: dict[str, list[float]] = {k: [] for k, _ in STAGES}
    rounds["whole run"] = []
    bare: list[float] = []
    ratios: list[float] = []
    for r in range(args.repeat):
        before = bare_step(short, 60_000)[1]
        (s_spent, s_cpu, s_n), (l_spent, l_cpu, l_n) = measured(short), measured(long)
        # The host's speed drifts: the bare step on either side of the round, the faster.
        bare.append(min(before, bare_step(short, 60_000)[1]))
        steps = l_n - s_n

        def a_step(
            key: str, ls: dict[str, float] = l_spent, ss: dict[str, float] = s_spent, n: int = steps
        ) -> float:
            return (ls.get(key, 0.0) - ss.get(key, 0.0)) / n * 1e6

        rest = a_step("physics thread") - a_step("physics")
        got = {k: a_step(k) for k, _ in STAGES if k != "physics thread, rest"}
        got["physics thread, rest"] = rest
        got["whole run"] = (l_cpu - s_cpu) / steps * 1e6
        for k, v in got.items():
            rounds[k].append(v)
        ratios.append(bare[-1] * 1e6 / got["whole run"])
        print(
            f"round {r + 1}: whole run {got['whole run']:.2f} us CPU a step, bare "
            f"{bare[-1] * 1e6:.2f} us: {ratios[-1]:.2f} of bare",
            flush=True,
        )
    med = {k: float(np.median(v)) for k, v in rounds.items()}
    b = float(np.median(bare)) * 1e6
    print(
        f"PUMA circle {args.long:g} s minus {args.short:g} s, one core (core {core}), medians of "
        f"{args.repeat} rounds, CPU a step:"
    )
    for k, what in STAGES:
        print(f"  {k:22s} {med[k]:6.2f} us   ({what})")
    listed = sum(med[k] for k, _ in STAGES if not k.startswith("  "))
    print(f"  {'other':22s} {med['whole run'] - listed:6.2f} us   (the rest of the run's loop)")
    print(f"  {'whole run':22s} {med['whole run']:6.2f} us")
    print(
        f"bare mujoco.rollout step: {b:.2f} us; a run a core: {np.median(ratios):.2f} of bare "
        f"(target 0.5 leaves {2 * b:.2f} us a step; MuJoCo's steps and the IK kernel alone "
        f"take {med['physics'] + med['  of which IK kernel']:.2f})"
    )


if __name__ == "__main__":
    main()
