"""What the closed chains' rigs share: loop gaps, recorded names, settled check runs.

A closed chain's loop is closed by equality constraints, which act only in the dynamics,
not in ``mj_kinematics``: its ``kinsim check`` drives the model to random targets along
a smooth ramp and compares the *settled* state with the linkage solver.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from typing import Any

import numpy as np

from kinsim.model.mechanism import Mechanism
from kinsim.model.transforms import FloatArray
from kinsim.physics.rig import Runner, SimTrace

LOOP_TOLERANCE = 1e-5
"""Pass bound of the loop closure and of the simulated-vs-solver figures [m, rad]."""

LABELS = {
    "closure_error": "max loop gap [m]",
    "position_error": "max position error [m]",
    "angle_error": "max joint angle error [rad]",
    "tracking_error": "max tracking error [rad, m] (not judged)",
}
JUDGED = ("closure_error", "position_error", "angle_error")
MOVE = 0.4
"""Seconds of the smooth move to each random target."""
SETTLE = 0.3
"""Seconds the model settles at the target before it is compared."""


def all_recorded(model: Any) -> tuple[list[str], list[str]]:
    """Every site and every body but the world."""
    return (
        [model.site(s).name for s in range(model.nsite)],
        [model.body(b).name for b in range(1, model.nbody)],
    )


def loop_gap(trace: SimTrace, pairs: tuple[tuple[str, str], ...]) -> FloatArray:
    """``(T,)`` largest distance [m] between the sites of each loop-closing pair."""
    gaps = [
        np.linalg.norm(trace.site(a)[:, :3, 3] - trace.site(b)[:, :3, 3], axis=-1) for a, b in pairs
    ]
    return np.max(np.stack(gaps, axis=-1), axis=-1)


def check_time(timestep: float) -> tuple[FloatArray, FloatArray]:
    """Sample times of a check run [s] and its ramp ``(1, T, 1)`` from 0 to 1 (cosine)."""
    t: FloatArray = np.arange(round((MOVE + SETTLE) / timestep) + 1, dtype=float) * timestep
    s = np.clip(t / MOVE, 0.0, 1.0)
    return t, (0.5 - 0.5 * np.cos(np.pi * s))[None, :, None]


BLOCK = 32
"""Settled runs simulated at once: memory stays bounded whatever the sample count."""


Block = tuple[FloatArray, FloatArray | None]


def final_states(
    sim: Runner, time: FloatArray, samples: int, block: Callable[[int, int], Block]
) -> list[SimTrace]:
    """Run ``samples`` settled runs in blocks and keep each run's last sample only.

    ``block(lo, hi)`` gives the commands ``(hi - lo, T, nact)`` of runs ``lo .. hi - 1``
    and their first targets (or None): memory stays bounded whatever ``samples`` is.
    """
    out: list[SimTrace] = []
    for lo in range(0, samples, BLOCK):
        commands, first = block(lo, min(lo + BLOCK, samples))
        for tr in sim.run_many(time, commands, start=first):
            out.append(
                dataclasses.replace(
                    tr,
                    time=tr.time[-1:],
                    qpos=tr.qpos[-1:],
                    qvel=tr.qvel[-1:],
                    actuated=tr.actuated[-1:],
                    ctrl=tr.ctrl[-1:],
                    qfrc_feedforward=tr.qfrc_feedforward[-1:],
                    site_poses=tr.site_poses[-1:].copy(),
                    body_poses=tr.body_poses[-1:].copy(),
                )
            )
    return out


def task_xy(mechanism: Mechanism, world_T: FloatArray) -> FloatArray:
    """``(..., 2)`` points in the mechanism's plane of world poses ``(..., 4, 4)`` (the
    inverse of its ``task_frame``)."""
    frame = mechanism.task_frame
    local = (world_T[..., :3, 3] - frame[:3, 3]) @ frame[:3, :3]
    return np.asarray(local[..., :2], dtype=float)


def wrap(a: FloatArray) -> FloatArray:
    """Angles [rad] wrapped into (-pi, pi]."""
    return np.asarray(np.angle(np.exp(1j * a)), dtype=float)
