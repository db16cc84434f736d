"""Long runs: duration against peak memory, wall time and recording size.

The PUMA 560 circle (``scenarios/puma_circle.toml``, 1 kHz) made longer, each duration in
a fresh process (so that each peak RSS is its own), recorded with the default ``[record]``
table. Prints one row per duration: steps, peak RSS, wall time of the run, end-to-end
steps a second against a bare ``mj_step`` loop on the same model measured in the same
process (target >= 0.5), the recording's share of the run (target <= 10%), the
recording's size and bytes a step, and the cost of the progress line (target <= 1%).
Targets: peak RSS <= 400 MB and flat, an hour's recording <= 200 MB.

    python benchmarks/long_run.py [--durations 4 40 400 3600] [--omp-active]
"""

from __future__ import annotations

import argparse
import io
import json
import os
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
BARE_STEPS = 200_000
"""Steps of the bare mj_step loop (its rate does not depend on the run's length)."""


def child(scenario: str, logs: str) -> None:
    """One run in this (fresh) process; prints its figures as JSON."""
    import resource

    import numpy as np
    import rerun  # noqa: F401  (start-up cost kept out of the timings)

    from kinsim.cli.progress import RunProgress
    from kinsim.jobs.preflight import prepare
    from kinsim.jobs.run import run_scenario
    from kinsim.physics.engine import mujoco
    from kinsim.scenario.load import load_scenario
    from kinsim.scenario.plan import plan
    from kinsim.scenario.trajectory import sample_times

    class Terminal(io.StringIO):
        def isatty(self) -> bool:
            return True

    sc = load_scenario(scenario)
    (item,) = prepare([sc], Path(logs))
    spent = [0.0]
    with RunProgress([item], stream=Terminal()) as bar:

        def report(done: int, total: int) -> None:
            t0 = time.perf_counter()
            bar.report(sc.name, done, total)
            spent[0] += time.perf_counter() - t0

        r = run_scenario(sc, Path(logs), sim=item.sim, keep="none", progress=report)
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
    # The bare loop steps the same model holding the path's first command (the servos
    # hold the arm there: the same dynamics as the run, without planning or measuring).
    sim = item.sim
    model, data = sim.model, mujoco.MjData(sim.model)
    q0 = plan(sc, sample_times(sc.sim.timestep, sc.sim.timestep)).commands[0]
    qpos, qvel = sim.rig.initial_state(model, q0[None], np.zeros((1, len(q0))), None)
    data.qpos[:], data.qvel[:] = qpos[0], qvel[0]
    data.ctrl[:] = sim.controls(q0[None, None], np.zeros((1, 1, len(q0))))[0, 0]
    n = min(BARE_STEPS, r.steps)
    t0 = time.perf_counter()
    for _ in range(n):
        mujoco.mj_step(model, data)
    bare = n / (time.perf_counter() - t0)
    size = Path(r.recording).stat().st_size
    print(
        json.dumps(
            {
                "steps": r.steps,
                "wall": r.wall_time,
                "record": r.record_time,
                "bare_rate": bare,
                "peak": peak,
                "size": size,
                "progress": spent[0],
                "verdict": r.verdict,
            }
        )
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--durations", type=float, nargs="+", default=[4, 40, 400, 3600])
    parser.add_argument(
        "--omp-active",
        action="store_true",
        help="also run each duration with OpenMP's idle threads spinning (its default)",
    )
    parser.add_argument("--child", nargs=2, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child:
        child(*args.child)
        return
    base = (ROOT / "scenarios" / "puma_circle.toml").read_text()
    print(
        f"{'duration':>9} {'steps':>10} {'peak RSS':>9} {'wall':>8} {'steps/s':>9} "
        f"{'vs bare':>7} {'record':>7} {'rrd':>9} {'B/step':>7} {'progress':>8}"
    )
    with tempfile.TemporaryDirectory() as tmp:
        for duration in args.durations:
            text = re.sub(r"duration = [0-9.]+", f"duration = {duration}", base)
            path = Path(tmp) / f"puma_{duration:g}s.toml"
            path.write_text(text)
            # As `kinsim run` (kinsim.cli) runs it: OpenMP's idle threads wait passively;
            # --omp-active measures OpenMP's default (spinning) for comparison.
            waits = ("PASSIVE", "ACTIVE") if args.omp_active else ("PASSIVE",)
            for wait in waits:
                env = {
                    **os.environ,
                    "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl"),
                    "OMP_WAIT_POLICY": wait,
                }
                out = subprocess.run(
                    [sys.executable, __file__, "--child", str(path), tmp],
                    capture_output=True,
                    text=True,
                    env=env,
                    check=True,
                )
                f = json.loads(out.stdout.strip().splitlines()[-1])
                rate = f["steps"] / f["wall"]
                tag = "" if len(waits) == 1 else f"  OpenMP {wait.lower()}"
                print(
                    f"{duration:>8g}s {f['steps']:>10,} {f['peak'] / 1e6:>6.0f} MB "
                    f"{f['wall']:>7.1f}s {rate:>9,.0f} {rate / f['bare_rate']:>7.2f} "
                    f"{100 * f['record'] / f['wall']:>6.1f}% {f['size'] / 1e6:>6.1f} MB "
                    f"{f['size'] / f['steps']:>7.1f} {100 * f['progress'] / f['wall']:>7.3f}%"
                    + tag,
                    flush=True,
                )
                assert f["verdict"] == "pass", f


if __name__ == "__main__":
    main()
