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

Nor does ``unreachable`` stand for a silent solver: it says the workspace ends there. A
run none of whose samples was reached judged nothing of its path and fails; so does a run
whose user IK function failed a target that kinsim's own IK reaches within the joint
limits (:class:`~kinsim.ik.user_solvers.user.SolverCheck`), whatever the scenario expects.

One function decides: :func:`judge` takes the run's :class:`Tally` and everything the run
found beside it (:class:`Findings`: world, torque, rates, a user solver's misses, a
divergence) and returns the :class:`Verdict`, whose :attr:`Verdict.ok` says whether the
run went as its scenario expects. Nothing else in kinsim makes a verdict or compares a
figure with its bound to decide one (``tests/scenario/test_verdict_one_place.py``).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from fractions import Fraction

import numpy as np

from kinsim.ik.user_solvers.user import SolverCheck
from kinsim.model.bounds import MIN_JUDGED_SAMPLES
from kinsim.model.mechanism import Task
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
    task_rot: FloatArray | None = None
    """(T,) rotation part of the task error [rad] where the target is a tool pose (NaN
    where ``task`` is); None otherwise."""


@dataclass(frozen=True)
class Verdict:
    """The judged figures of one run (lengths [m], angles [rad]), the bound each keeps to,
    and what they mean against what the scenario expects. Made by :func:`judge` only."""

    verdict: str
    """``pass``, ``fail``, ``unreachable``, ``collision`` or ``torque`` (:func:`decide`)."""
    expected: str
    """The verdict the scenario expects (its ``expect``)."""
    reasons: tuple[str, ...]
    max_consistency: float
    max_tracking: float
    rms_tracking: float
    max_tracking_rot: float
    rms_tracking_rot: float
    max_task: float
    """NaN where the path has no target."""
    max_task_rot: float
    """The task error's rotation part [rad]; NaN where the target is not a tool pose."""
    ik_failures: int
    branch_switches: int
    physical: Mapping[str, float | str] = field(default_factory=dict)
    """The world and motor figures (:mod:`kinsim.scenario.physical`): ``min_clearance``
    [m], ``max_torque_ratio``, where and when; empty where they were not judged."""
    limits: Mapping[str, float] = field(default_factory=dict)
    """The bound each judged figure keeps to, by figure name (``max_tracking`` [m], ...,
    ``min_clearance`` [m] a lower bound, ``max_torque_ratio`` 1); empty where nothing was
    judged (a divergence)."""

    @property
    def ok(self) -> bool:
        """True when the verdict is what the scenario expects (:func:`as_expected`)."""
        return as_expected(self.verdict, self.expected)


def as_expected(verdict: str, expected: str) -> bool:
    """Whether a run went as its scenario expects: its verdict is the one expected (a
    recording's summary is read by this rule too)."""
    return verdict == expected


def breaks(value: float, bound: float, *, lower: bool = False) -> bool:
    """Whether a figure breaks its bound: above an upper bound, below a ``lower`` one. NaN
    breaks nothing (a figure not measured; a non-finite series fails a run on its own)."""
    return value < bound if lower else value > bound


@dataclass(frozen=True)
class Findings:
    """What a run found beside its error series, each a list of reasons (empty: none)."""

    world: tuple[str, ...] = ()
    """Collisions and clearances (:class:`~kinsim.scenario.physical.WorldTally`)."""
    torque: tuple[str, ...] = ()
    """Saturated motors, found in the run or before it (inverse dynamics)."""
    rates: tuple[str, ...] = ()
    """Joint or tool rates past their limits (:mod:`kinsim.scenario.rates`)."""
    diverged: str = ""
    """Why MuJoCo could not finish the run, in one line; empty when it did. A run that
    diverged judged nothing: its figures are NaN and this is its one reason."""
    solver: SolverCheck | None = None
    """A user's IK function's failures against kinsim's own IK; None for kinsim's IK."""
    figures: Mapping[str, float | str] = field(default_factory=dict)
    """The world and motor figures, for :attr:`Verdict.physical`."""


def decide(
    untrusted: Sequence[str],
    world: Sequence[str],
    torque: Sequence[str],
    other: Sequence[str],
    unreachable: int,
    *,
    reached: int | None = None,
    missed: int = 0,
) -> str:
    """The one rule that names a run's verdict from its reasons, most telling first.

    ``fail`` when the run could not be judged (non-finite figures, too few samples, a
    divergence), when no sample of its path was reached (``reached == 0`` beside
    ``unreachable`` samples: nothing of the path was judged), or when a user's IK
    function failed ``missed`` targets that kinsim's own IK reaches (its silence is not
    the workspace's); ``collision`` when the robot met the world or itself; ``torque``
    when a motor could not give what the motion asks; ``fail`` for any other broken
    tolerance; ``unreachable`` when IK found no solution somewhere and kinsim's own IK
    agrees; ``pass`` otherwise. A scenario expects one of them (``expect``): ``fail``
    is never expected, so a run that judged nothing never meets its expectation; a
    consequence (the tracking a saturated motor loses) does not hide its cause.
    """
    if untrusted or missed or (unreachable and reached == 0):
        return "fail"
    if world:
        return "collision"
    if torque:
        return "torque"
    if other:
        return "fail"
    return "unreachable" if unreachable else "pass"


def settled_mask(time: FloatArray, events: tuple[Event, ...], settle: float) -> np.ndarray:
    """Samples at least ``settle`` seconds after the start and after every discontinuity."""
    mask = time >= settle
    for e in events:
        mask &= ~((time >= e.time) & (time < e.time + settle))
    return mask


class ExactSum:
    """The exact sum of float64 values, added in any pieces, in any order.

    Every finite float64 is an integer multiple of ``2**-1126`` when its mantissa is
    written as a 53-bit integer: the sum is kept as one Python integer of such units, so
    that a mean over a path cut into pieces is the same number, bit for bit, as over the
    whole path (a float running sum, or numpy's pairwise sum, depends on the cuts).
    """

    def __init__(self) -> None:
        self._units = 0
        self.count = 0
        self._nan = False
        self._inf = False

    def add(self, x: FloatArray) -> None:
        """Add every value of ``x``."""
        x = np.asarray(x, dtype=np.float64).ravel()
        self.count += x.size
        finite = np.isfinite(x)
        if not finite.all():
            self._nan |= bool(np.isnan(x).any())
            self._inf |= bool(np.isinf(x).any())
            x = x[finite]
        if not x.size:
            return
        mant, exp = np.frexp(x)
        whole = (mant * 2.0**53).astype(np.int64)  # exact: |whole| < 2**53
        shift = (exp.astype(np.int64) + (1126 - 53)).astype(np.intp)
        # Sum the mantissas by exponent in two 26-bit halves: exact in float64 as long as
        # a piece has fewer than 2**26 values.
        for lo in range(0, x.size, 1 << 25):
            sl = slice(lo, lo + (1 << 25))
            w, sh = whole[sl], shift[sl]
            hi_part = np.bincount(sh, weights=(w >> 26).astype(np.float64))
            lo_part = np.bincount(sh, weights=(w & ((1 << 26) - 1)).astype(np.float64))
            for k in np.flatnonzero((hi_part != 0) | (lo_part != 0)):
                self._units += ((int(hi_part[k]) << 26) + int(lo_part[k])) << int(k)

    def mean(self) -> float:
        """The mean, correctly rounded (NaN if a value was NaN, inf if one was infinite)."""
        if self._nan:
            return math.nan
        if self._inf:
            return math.inf
        if not self.count:
            return 0.0
        return float(Fraction(self._units, self.count << 1126))


def _max(x: FloatArray) -> float:
    return float(np.max(x)) if len(x) else 0.0


def _first_not_finite(
    series: FloatArray, mask: np.ndarray, time: FloatArray
) -> tuple[float, float]:
    """``(time, value)`` of the first judged non-finite value; NaN time if there is none."""
    bad = mask & ~np.isfinite(series)
    if not bad.any():
        return math.nan, math.nan
    k = int(np.argmax(bad))
    return float(time[k]), float(series[k])


_SERIES = (
    ("consistency", "consistency"),
    ("consistency (rotation)", "consistency_rot"),
    ("tracking", "tracking"),
    ("tracking (rotation)", "tracking_rot"),
    ("task error", "task"),
    ("task error (rotation)", "task_rot"),
)


class Tally:
    """The verdict's figures, gathered piece by piece along a run (:meth:`add`), judged
    at its end (:func:`judge`): the same figures, bit for bit, however the run is cut."""

    def __init__(self) -> None:
        self._first: dict[str, tuple[float, float]] = {}
        self._cmax = 0.0
        self._crot = 0.0
        self._tmax = 0.0
        self._rmax = 0.0
        self._task: float | None = None
        self._task_rot: float | None = None
        self._rms = ExactSum()
        self._rms_rot = ExactSum()
        self.judged = 0
        self.unreachable = 0
        self.samples = 0

    def add(self, err: Measured, unreachable: np.ndarray, time: FloatArray) -> None:
        """Take the next samples of a run: their errors, unreachable samples and times."""
        every = np.ones(len(time), dtype=bool)
        masks = {
            "consistency": (err.consistency, every),
            "consistency_rot": (err.consistency_rot, every),
            "tracking": (err.tracking, err.judged),
            "tracking_rot": (err.tracking_rot, err.judged),
            "task": (err.task, err.task_judged),
            "task_rot": (err.task_rot, err.task_judged),
        }
        for key, (series, mask) in masks.items():
            if series is not None and key not in self._first:
                when, value = _first_not_finite(series, mask, time)
                if not math.isnan(when):
                    self._first[key] = (when, value)
        if len(time):
            # np.maximum, not max(): a NaN is kept whichever piece it is in.
            self._cmax = float(np.maximum(self._cmax, err.consistency.max()))
            if err.consistency_rot is not None:
                self._crot = float(np.maximum(self._crot, err.consistency_rot.max()))
        tracking, rotation = err.tracking[err.judged], err.tracking_rot[err.judged]
        self._tmax = float(np.maximum(self._tmax, _max(tracking)))
        self._rmax = float(np.maximum(self._rmax, _max(rotation)))
        self._rms.add(tracking * tracking)
        self._rms_rot.add(rotation * rotation)
        if err.task is not None:
            task = _max(err.task[err.task_judged])
            self._task = task if self._task is None else float(np.maximum(self._task, task))
        if err.task_rot is not None:
            rot = _max(err.task_rot[err.task_judged])
            before = self._task_rot
            self._task_rot = rot if before is None else float(np.maximum(before, rot))
        self.judged += int(err.judged.sum())
        self.unreachable += int(unreachable.sum())
        self.samples += len(time)


def _unjudged(solver: SolverCheck | None, unreachable: int, samples: int) -> list[str]:
    """Why the path's unreachable samples say nothing of the workspace, in one line: a
    user's IK function that never answered or failed targets kinsim reaches, or a path
    none of whose samples was reached."""
    if solver is not None and solver.silent:
        reach = f"kinsim's own IK reaches {solver.missed} of them"
        return [
            f"IK by {solver.solver} answered none of its {solver.samples} targets "
            f"({reach}): nothing was judged; a solver that never answers fails the run"
        ]
    if solver is not None and solver.missed:
        return [
            f"IK by {solver.solver} failed {solver.missed} of {solver.samples} targets "
            f"that kinsim's own IK reaches within the joint limits (first at t = "
            f"{solver.first_missed:.6g} s): a failure of the solver, not the workspace"
        ]
    if samples and unreachable >= samples:
        return [
            f"every one of the {samples} samples was unreachable: nothing of the path was judged"
        ]
    return []


def judge(
    tally: Tally,
    tol: Tolerances,
    expect: str,
    events: tuple[Event, ...] = (),
    findings: Findings | None = None,
    *,
    task: Task,
) -> Verdict:
    """The verdict of a run: its tallied figures against the tolerances, what it found
    beside them (``findings``) and what the scenario expects (:func:`decide` names it).

    The one place a verdict is made. ``task`` is what the mechanism's path prescribes (a
    point has no orientation whose bound to report); ``events`` count the branch switches.
    A run that diverged (``findings.diverged``) judged nothing: its figures are NaN.
    """
    found = findings if findings is not None else Findings()
    if found.diverged:
        nan = math.nan
        kind = decide((found.diverged,), (), (), (), 0)
        return Verdict(kind, expect, (found.diverged,), nan, nan, nan, nan, nan, nan, nan, 0, 0)
    untrusted: list[str] = []
    for name, key in _SERIES:
        if key in tally._first:
            when, value = tally._first[key]
            untrusted.append(
                f"{name} is not finite ({value}) at t = {when:.6g} s: nothing was judged there"
            )
    untrusted += _unjudged(found.solver, tally.unreachable, tally.samples)
    n_judged = tally.judged
    if n_judged < MIN_JUDGED_SAMPLES:
        untrusted.append(
            f"only {n_judged} samples were judged (at least {MIN_JUDGED_SAMPLES} are "
            "needed): the settle time and the events leave too little of the run"
        )
    reasons: list[str] = []
    cmax, crot = tally._cmax, tally._crot
    if breaks(max(cmax, crot), tol.consistency):
        reasons.append(f"consistency {max(cmax, crot):.3g} > {tol.consistency:.3g}")
    tmax, rmax = tally._tmax, tally._rmax
    if breaks(tmax, tol.tracking):
        reasons.append(f"tracking {tmax * 1e3:.3f} mm > {tol.tracking * 1e3:.3f} mm")
    if breaks(rmax, tol.tracking_rot):
        reasons.append(
            f"tracking {math.degrees(rmax):.4f} deg > {math.degrees(tol.tracking_rot):.4f} deg"
        )
    task_max = math.nan if tally._task is None else tally._task
    if breaks(task_max, tol.task):
        reasons.append(f"task error {task_max * 1e3:.3f} mm > {tol.task * 1e3:.3f} mm")
    task_rot = math.nan if tally._task_rot is None else tally._task_rot
    if breaks(task_rot, tol.task_rot):
        reasons.append(
            f"task error {math.degrees(task_rot):.4f} deg > {math.degrees(tol.task_rot):.4f} deg"
        )
    reasons += found.rates
    n_fail = tally.unreachable
    missed = 0 if found.solver is None else found.solver.missed
    reached = tally.samples - n_fail
    verdict = decide(
        untrusted, found.world, found.torque, reasons, n_fail, reached=reached, missed=missed
    )
    every = [*untrusted, *found.world, *found.torque, *reasons]
    if n_fail and expect == "pass":
        every.append(f"{n_fail} samples unreachable")
    return Verdict(
        verdict=verdict,
        expected=expect,
        reasons=tuple(every),
        max_consistency=cmax,
        max_tracking=tmax,
        rms_tracking=math.sqrt(tally._rms.mean()),
        max_tracking_rot=rmax,
        rms_tracking_rot=math.sqrt(tally._rms_rot.mean()),
        max_task=task_max,
        max_task_rot=task_rot,
        ik_failures=n_fail,
        branch_switches=sum(e.kind == "branch_switch" for e in events),
        physical=dict(found.figures),
        limits=_limits(tol, task, tally, found.figures),
    )


def _limits(
    tol: Tolerances, task: Task, tally: Tally, figures: Mapping[str, float | str]
) -> dict[str, float]:
    """The bound of each figure the verdict judged (:attr:`Verdict.limits`)."""
    out = {"max_consistency": tol.consistency, "max_tracking": tol.tracking}
    if task is not Task.POINT:  # a point has no orientation to judge
        out["max_tracking_rot"] = tol.tracking_rot
    if tally._task is not None:  # the path has targets
        out["max_task"] = tol.task
        if tally._task_rot is not None:  # ... and they are tool poses
            out["max_task_rot"] = tol.task_rot
    if "min_clearance" in figures:
        out["min_clearance"] = tol.clearance
    if "max_torque_ratio" in figures:
        out["max_torque_ratio"] = 1.0
    return out
