"""The verdict of a run: one set of rules for every mechanism.

Errors measured at every step (:class:`Measured`):

* **consistency** — MuJoCo's state against the analytic model of the *same* state
  (:meth:`kinsim.physics.rig.Rig.consistency`): is the MuJoCo model the mechanism?
* **tracking** — the simulated output against the output of the *commands* (the
  mechanism's forward map) [m, rad]: how far do the servos lag the commands?
* **task** — the simulated output against the target [m] (only where IK found a solution):
  does the whole chain do what was asked?

Tracking and task verdicts skip ``tolerances.settle`` seconds at the start and after every
discontinuity of the commands (a branch switch, or the return from an unreachable stretch),
where a servo cannot follow by construction; consistency is judged at every step.

A verdict never passes what it did not judge: any non-finite figure fails the run with
the time it first appears, and so does a tracking verdict that looked at fewer than
:data:`~kinsim.model.bounds.MIN_JUDGED_SAMPLES` samples.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from kinsim.model.bounds import MIN_JUDGED_SAMPLES
from kinsim.model.transforms import FloatArray
from kinsim.scenario.events import Event
from kinsim.scenario.spec import Tolerances


@dataclass(frozen=True)
class Measured:
    """The error series of one run, and the samples each verdict looks at."""

    consistency: FloatArray
    """(T,) MuJoCo against the analytic model of the simulated state [m]."""
    tracking: FloatArray
    """(T,) simulated output against the commanded output [m]."""
    tracking_rot: FloatArray
    """(T,) rotation part of tracking [rad]."""
    task: FloatArray | None
    """(T,) simulated output against the target [m], NaN where there is no target (e.g.
    unreachable samples); None without a target path."""
    judged: np.ndarray
    """(T,) bool: samples the tracking verdict looks at (settled)."""
    task_judged: np.ndarray
    """(T,) bool: samples the task verdict looks at (settled, on target, reachable)."""
    consistency_rot: FloatArray | None = None
    """(T,) rotation part of consistency [rad], where the model has orientations."""


@dataclass(frozen=True)
class Verdict:
    """The judged figures of one run (lengths [m], angles [rad]) and what they mean."""

    verdict: str
    """``pass``, ``fail`` or ``unreachable``."""
    reasons: tuple[str, ...]
    max_consistency: float
    max_tracking: float
    rms_tracking: float
    max_tracking_rot: float
    rms_tracking_rot: float
    max_task: float
    """NaN where the path has no target."""
    ik_failures: int
    branch_switches: int


def settled_mask(time: FloatArray, events: tuple[Event, ...], settle: float) -> np.ndarray:
    """Samples at least ``settle`` seconds after the start and after every discontinuity."""
    mask = time >= settle
    for e in events:
        mask &= ~((time >= e.time) & (time < e.time + settle))
    return mask


def _rms(x: FloatArray) -> float:
    return float(np.sqrt(np.mean(x * x))) if len(x) else 0.0


def _max(x: FloatArray) -> float:
    return float(np.max(x)) if len(x) else 0.0


def _not_finite(name: str, series: FloatArray, mask: np.ndarray, time: FloatArray) -> list[str]:
    """A reason when a judged value of ``series`` is NaN or infinite."""
    bad = mask & ~np.isfinite(series)
    if not bad.any():
        return []
    k = int(np.argmax(bad))
    return [f"{name} is not finite ({series[k]}) at t = {time[k]:.6g} s: nothing was judged there"]


def judge(
    err: Measured,
    tol: Tolerances,
    expect: str,
    unreachable: np.ndarray,
    events: tuple[Event, ...],
    time: FloatArray,
) -> Verdict:
    """The verdict against the tolerances and what the scenario expects."""
    reasons: list[str] = []
    every = np.ones(len(time), dtype=bool)
    reasons += _not_finite("consistency", err.consistency, every, time)
    if err.consistency_rot is not None:
        reasons += _not_finite("consistency (rotation)", err.consistency_rot, every, time)
    reasons += _not_finite("tracking", err.tracking, err.judged, time)
    reasons += _not_finite("tracking (rotation)", err.tracking_rot, err.judged, time)
    if err.task is not None:
        reasons += _not_finite("task error", err.task, err.task_judged, time)
    n_judged = int(err.judged.sum())
    if n_judged < MIN_JUDGED_SAMPLES:
        reasons.append(
            f"only {n_judged} samples were judged (at least {MIN_JUDGED_SAMPLES} are needed): "
            "the settle time and the events leave too little of the run"
        )
    cmax = float(err.consistency.max())
    crot = 0.0 if err.consistency_rot is None else float(err.consistency_rot.max())
    if max(cmax, crot) > tol.consistency:
        reasons.append(f"consistency {max(cmax, crot):.3g} > {tol.consistency:.3g}")
    tmax = _max(err.tracking[err.judged])
    rmax = _max(err.tracking_rot[err.judged])
    if tmax > tol.tracking:
        reasons.append(f"tracking {tmax * 1e3:.3f} mm > {tol.tracking * 1e3:.3f} mm")
    if rmax > tol.tracking_rot:
        reasons.append(
            f"tracking {math.degrees(rmax):.4f} deg > {math.degrees(tol.tracking_rot):.4f} deg"
        )
    task_max = math.nan
    if err.task is not None:
        task_max = _max(err.task[err.task_judged])
        if task_max > tol.task:
            reasons.append(f"task error {task_max * 1e3:.3f} mm > {tol.task * 1e3:.3f} mm")
    n_fail = int(unreachable.sum())
    verdict = "fail" if reasons else ("unreachable" if n_fail else "pass")
    if n_fail and expect == "pass":
        reasons.append(f"{n_fail} samples unreachable")
    return Verdict(
        verdict=verdict,
        reasons=tuple(reasons),
        max_consistency=cmax,
        max_tracking=tmax,
        rms_tracking=_rms(err.tracking[err.judged]),
        max_tracking_rot=rmax,
        rms_tracking_rot=_rms(err.tracking_rot[err.judged]),
        max_task=task_max,
        ik_failures=n_fail,
        branch_switches=sum(e.kind == "branch_switch" for e in events),
    )
