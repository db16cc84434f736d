"""Benchmark: MJCF build time, `kinsim check puma560`, simulation harness throughput.

Run: /tmp/venv/bin/python benchmarks/sim.py

Prints, measured in the same run:
* the time to generate (and compile) each built-in robot's MJCF;
* `kinsim check puma560` with 10,000 samples: in-process (target < 1 s) and as a fresh
  process (including Python and MuJoCo imports);
* steps per second of :meth:`kinsim.Simulation.run` (commands, feed-forward, recorded
  qpos/qvel/site and body poses) against a bare Python `mj_step` loop on the same model
  (target: the harness keeps >= 80 % of the bare rate).
"""

from __future__ import annotations

import math
import subprocess
import sys
import time

import numpy as np

from kinsim.ik.robot import load_mechanism, load_robot
from kinsim.model.catalog import builtin_models
from kinsim.physics.check import check
from kinsim.physics.engine import mujoco
from kinsim.physics.harness import Simulation
from kinsim.physics.rigs import rig_for


def best(fn: object, repeat: int = 3) -> float:
    """Best wall time [s] of ``repeat`` calls."""
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        fn()  # type: ignore[operator]
        times.append(time.perf_counter() - start)
    return min(times)


def main() -> None:
    print("MJCF build (generate + compile), best of 3:")
    for name in builtin_models():
        rig = rig_for(load_mechanism(name))
        t = best(lambda rig=rig: mujoco.MjModel.from_xml_string(rig.model_xml()))
        print(f"  {name:<12} {t * 1e3:7.1f} ms")

    robot = load_robot("puma560")
    t_check = best(lambda: check(robot, samples=10_000))
    print(f"kinsim check puma560 (10,000 samples), in process: {t_check:.3f} s (target < 1 s)")
    start = time.perf_counter()
    subprocess.run(
        [sys.executable, "-m", "kinsim", "check", "puma560", "--samples", "10000"],
        check=True,
        capture_output=True,
    )
    t_cli = time.perf_counter() - start
    print(f"kinsim check puma560 (10,000 samples), fresh process: {t_cli:.3f} s")

    sim = Simulation(robot)
    dt = sim.settings.timestep
    n = 20_000
    t = np.arange(n) * dt
    w = 2 * math.pi * 0.5
    q = np.array([0.0, -0.6, 0.4, 0.0, 0.3, 0.0]) + 0.5 * np.sin(w * t)[:, None]
    qd = 0.5 * w * np.cos(w * t)[:, None] * np.ones(6)
    t_harness = best(lambda: sim.run(t, q, qd))

    model = sim.model
    data = mujoco.MjData(model)

    def bare() -> None:
        mujoco.mj_resetData(model, data)
        data.qpos[:] = q[0]
        data.ctrl[:] = q[0]  # hold the start: the same constraint load as the harness
        step = mujoco.mj_step
        for _ in range(n - 1):
            step(model, data)

    t_bare = best(bare)
    rate_h, rate_b = (n - 1) / t_harness, (n - 1) / t_bare
    print(
        f"simulation, puma560, {n} steps: harness {rate_h:,.0f} steps/s, bare mj_step loop "
        f"{rate_b:,.0f} steps/s, ratio {rate_h / rate_b:.2f} (target >= 0.80)"
    )
    # A stricter baseline: MuJoCo's own C rollout of the same controls, recording nothing
    # but the state (the harness steps in C too, and records poses besides).
    from mujoco import rollout as mj_rollout

    state0 = np.zeros(mujoco.mj_stateSize(model, int(mujoco.mjtState.mjSTATE_FULLPHYSICS)))
    mujoco.mj_resetData(model, data)
    data.qpos[:] = q[0]
    mujoco.mj_getState(model, data, state0, int(mujoco.mjtState.mjSTATE_FULLPHYSICS))
    ctrl = q[None, :-1].copy()
    t_c = best(lambda: mj_rollout.rollout(model, data, state0[None], ctrl))
    rate_c = (n - 1) / t_c
    print(
        f"  against mujoco.rollout (C, state only): {rate_c:,.0f} steps/s, "
        f"harness/rollout {rate_h / rate_c:.2f}"
    )


if __name__ == "__main__":
    main()
