"""The baseline of the run and sweep benchmarks: a bare ``mujoco.rollout`` step.

:func:`bare_step` steps a scenario's own compiled model with MuJoCo's ``rollout`` on one
thread, its servos holding the path's first command: what the physics alone costs a step,
with nothing of kinsim's around it (``benchmarks/run.py`` and ``benchmarks/sweep.py``
compare a run's cost a step with it, measured in the same run).
"""

from __future__ import annotations

import time

import numpy as np

from kinsim.physics.engine import mujoco
from kinsim.physics.harness import Simulation
from kinsim.scenario.plan import plan
from kinsim.scenario.spec import Scenario
from kinsim.scenario.trajectory import sample_times


def bare_step(sc: Scenario, steps: int) -> tuple[float, float]:
    """Wall and CPU seconds a step of a bare rollout of ``sc``'s model, over at least
    ``steps`` steps (in pieces of 20,000)."""
    from mujoco import rollout

    sim = Simulation(sc.mechanism, sc.sim)
    model, data = sim.model, mujoco.MjData(sim.model)
    q0 = plan(sc, sample_times(sc.sim.timestep, sc.sim.timestep)).commands[0]
    qpos, qvel = sim.rig.initial_state(model, q0[None], np.zeros((1, len(q0))), None)
    data.qpos[:], data.qvel[:] = qpos[0], qvel[0]
    spec = int(mujoco.mjtState.mjSTATE_FULLPHYSICS)
    state = np.empty(mujoco.mj_stateSize(model, spec))
    mujoco.mj_getState(model, data, state, spec)
    ctrl = sim.controls(q0[None, None], np.zeros((1, 1, len(q0))))
    chunk = 20_000
    out = np.empty((1, chunk, len(state)))
    w0, c0 = time.perf_counter(), time.process_time()
    done = 0
    while done < steps:
        rollout.rollout(model, data, state[None], ctrl, nstep=chunk, state=out)
        state = out[0, -1].copy()
        done += chunk
    return (time.perf_counter() - w0) / done, (time.process_time() - c0) / done
