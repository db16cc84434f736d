"""What a run measures: the commanded velocities it drives, and its error series.

Both work on any stretch of samples: :func:`velocities` is exact inside a window one
sample wider than what it is asked for, :func:`measure` sample by sample.
"""

from __future__ import annotations

import numpy as np

from kinsim.ik.track import JUMP
from kinsim.model import fastfk
from kinsim.model.mechanism import Task
from kinsim.model.pose_kernels import pose_errors
from kinsim.model.transforms import FloatArray
from kinsim.physics.harness import Simulation
from kinsim.physics.rig import SimTrace
from kinsim.scenario.plan import Plan
from kinsim.scenario.spec import Scenario
from kinsim.scenario.verdict import Measured, settled_mask


def velocities(commands: FloatArray, timestep: float) -> FloatArray:
    """Commanded velocities by differences; zero across discontinuities (a jump is no speed)."""
    if len(commands) < 2:
        return np.zeros_like(commands)
    qd = np.gradient(commands, timestep, axis=0)
    steps = np.abs(np.diff(commands, axis=0)).max(axis=1)
    jumps = np.flatnonzero(steps > JUMP)
    qd[jumps] = 0.0
    qd[np.minimum(jumps + 1, len(commands) - 1)] = 0.0
    return qd


def measure(
    sim: Simulation, scenario: Scenario, p: Plan, trace: SimTrace
) -> tuple[Measured, FloatArray, FloatArray]:
    """The error series of a run, and the commanded and simulated outputs ``(T, 4, 4)``.

    Tracking compares the simulated output with the output of the commands on the
    simulated mechanism (``sim.mechanism``: the plant, which a tolerance study perturbs);
    task compares it with the targets IK planned for.
    """
    # A piece is a large batch: the compiled FK (the same numbers as numpy's chain, ~5x
    # faster on a piece) is worth loading, once a process (~0.07 s with numba in).
    fastfk.kernels()
    out_sim = sim.rig.output(trace)
    out_cmd = sim.mechanism.output(p.commands)
    track = pose_errors(out_sim, out_cmd)
    cons = sim.rig.consistency(trace)
    settle = scenario.tolerances.settle
    t0, t1 = (float(p.time[0]), float(p.time[-1])) if len(p.time) else (0.0, 0.0)
    # Only the events that can touch these samples (a long run may have many).
    near = tuple(e for e in p.events if t0 - settle <= e.time <= t1)
    settled = settled_mask(p.time, near, settle)
    task = task_rot = None
    if p.targets is not None:
        on_target = pose_errors(out_sim, p.targets)
        task = np.where(p.task_mask, on_target.position, np.nan)
        if scenario.mechanism.task is Task.POSE:  # a tool pose: its orientation is judged
            task_rot = np.where(p.task_mask, on_target.rotation, np.nan)
    measured = Measured(
        consistency=cons.position,
        consistency_rot=cons.rotation,
        tracking=track.position,
        tracking_rot=track.rotation,
        task=task,
        task_rot=task_rot,
        judged=settled,
        task_judged=p.task_mask & settled,
    )
    return measured, out_cmd, out_sim
