"""Could a real robot make this motion? The world and motor checks of a run.

Two tallies, gathered piece by piece along a run like the verdict's
(:class:`~kinsim.scenario.verdict.Tally`), each judged at every simulated sample:

* :class:`WorldTally` — the smallest distance between the robot's collision geometry and
  the floor, its pedestal, the obstacles and its own non-adjacent links
  (:meth:`kinsim.physics.world.World.clearance`, exact wherever it can matter). A
  distance below ``tolerances.clearance`` (0 by default: touching passes, any
  penetration fails) fails the run, naming the time, the two parts and the depth [mm].
* :class:`TorqueTally` — the torque each motor is asked for (servo, feed-forward and
  gravity, as MuJoCo sums them before its limit clamps them) against the motor's limit
  (the model file's ``torque``). A sample that asks for more fails the run, naming the
  time, the joint, the torque needed and the torque available.

Their reasons reach the verdict through :func:`kinsim.scenario.verdict.decide`.
"""

from __future__ import annotations

import math

import numpy as np

from kinsim.model.transforms import FloatArray
from kinsim.physics.harness import Simulation

PREFLIGHT_STRIDE = 50
"""Samples between two inverse-dynamics evaluations of the commands before they run."""
SATURATION = 1.0 + 1e-9
"""A motor is saturated when it is asked for more than this share of its limit."""


class WorldTally:
    """The smallest clearance of a run and its first violation."""

    def __init__(self, pair_names: tuple[str, ...], limit: float) -> None:
        self.pair_names, self.limit = pair_names, limit
        self.min_distance = math.inf
        self.min_time = math.nan
        self.min_pair = ""
        self.proven = math.inf
        self._first: tuple[float, float, str] | None = None

    def add(
        self, time: FloatArray, distance: FloatArray, pair: np.ndarray, floor: FloatArray
    ) -> None:
        """Take the next samples: their times, smallest distances [m] (inf where not
        evaluated: proven clear), closest pairs (index into :attr:`pair_names`) and the
        proven floor under each sample's distance [m]."""
        if not len(time):
            return
        self.proven = min(self.proven, float(floor.min()))
        k = int(np.argmin(distance))
        if distance[k] < self.min_distance:
            self.min_distance = float(distance[k])
            self.min_time = float(time[k])
            self.min_pair = self.pair_names[int(pair[k])] if pair[k] >= 0 else ""
        bad = distance < self.limit
        if bad.any() and self._first is None:
            j = int(np.argmax(bad))
            self._first = (float(time[j]), float(distance[j]), self.pair_names[int(pair[j])])

    @property
    def figures(self) -> dict[str, float | str]:
        """``min_clearance`` [m] (negative: the deepest penetration) over the evaluated
        samples, where and when; ``min_clearance_proven`` [m], a floor under the distance
        of every sample (the motion bound between evaluations)."""
        return {
            "min_clearance": self.min_distance,
            "min_clearance_time": self.min_time,
            "min_clearance_pair": self.min_pair,
            "min_clearance_proven": self.proven,
        }

    def reasons(self) -> tuple[str, ...]:
        """Why the run could not happen, if it could not: where it first went below the
        limit, and its worst sample."""
        if self._first is None:
            return ()
        when, _, pair = self._first
        worst = f"{self.min_pair} at t = {self.min_time:.6g} s"
        if self.min_distance < 0.0:
            return (
                f"collision: {pair} from t = {when:.6g} s; {-self.min_distance * 1e3:.1f} mm "
                f"deep at worst ({worst})",
            )
        return (
            f"clearance {self.min_distance * 1e3:.1f} mm < {self.limit * 1e3:.1f} mm: {worst} "
            f"(first below at t = {when:.6g} s, {pair})",
        )


class TorqueTally:
    """The largest share of its limit any motor is asked for, and the first saturation."""

    def __init__(self, joint_names: tuple[str, ...], limits: FloatArray, unit: tuple[str, ...]):
        self.joint_names, self.limits, self.unit = joint_names, np.asarray(limits, float), unit
        self.peak = np.zeros(len(joint_names))
        self.max_ratio = 0.0
        self.max_time = math.nan
        self.max_joint = ""
        self._first: tuple[float, int, float] | None = None

    def add(
        self, time: FloatArray, needed: FloatArray, keep: np.ndarray | None = None
    ) -> FloatArray:
        """Take the next samples: times and the torque each motor is asked for ``(T, n)``
        [N m | N], judged where ``keep`` ``(T,)`` (default: everywhere). Returns each
        sample's largest share of a motor's limit, NaN where not judged."""
        share = np.abs(needed) / self.limits
        largest = share.max(axis=1) if len(time) else np.zeros(0)
        if keep is not None and keep.all():
            keep = None  # the usual piece, away from every event: nothing to take out
        if keep is not None:
            time, needed, share = time[keep], needed[keep], share[keep]
        if len(time):
            self.peak = np.maximum(self.peak, np.abs(needed).max(axis=0))
            flat = int(np.argmax(share))
            k, j = divmod(flat, share.shape[1])
            if share[k, j] > self.max_ratio:
                self.max_ratio = float(share[k, j])
                self.max_time, self.max_joint = float(time[k]), self.joint_names[j]
            over = (share > SATURATION).any(axis=1)
            if self._first is None and over.any():
                k = int(np.argmax(over))
                j = int(np.argmax(share[k]))
                self._first = (float(time[k]), j, float(needed[k, j]))
        return largest if keep is None else np.where(keep, largest, np.nan)

    @property
    def figures(self) -> dict[str, float | str]:
        """``max_torque_ratio``: the largest share of a motor's limit asked for, where."""
        return {
            "max_torque_ratio": self.max_ratio,
            "max_torque_time": self.max_time,
            "max_torque_joint": self.max_joint,
        }

    def reasons(self) -> tuple[str, ...]:
        """Why the motors could not make the run, if they could not."""
        if self._first is None:
            return ()
        when, j, needed = self._first
        unit = self.unit[j]
        return (
            f"torque: {self.joint_names[j]} needs {abs(needed):.1f} {unit} at t = {when:.6g} s; "
            f"its motor has {self.limits[j]:.1f} {unit} (the largest demand: "
            f"{self.max_ratio:.2f}x its limit, {self.max_joint} at t = {self.max_time:.6g} s)",
        )


class Preflight:
    """The torque the commands need, from inverse dynamics, before they are simulated.

    Each piece of commands is evaluated at every :data:`PREFLIGHT_STRIDE`-th sample of the
    path
    (:meth:`~kinsim.physics.harness.Simulation.inverse_dynamics` of the commanded
    positions, velocities and accelerations) before MuJoCo steps it: a path too fast for
    its motors is named before its first step. A prediction, between samples; the run's
    own :class:`TorqueTally` judges every step.
    """

    def __init__(self, sim: Simulation, unit: tuple[str, ...]) -> None:
        self.sim, self.unit = sim, unit
        self._first: tuple[float, int, float] | None = None

    def add(self, time: FloatArray, q: FloatArray, qd: FloatArray, qdd: FloatArray) -> None:
        """Evaluate commanded positions, velocities and accelerations ``(T, nact)`` at
        times ``time`` (the caller's samples: one in :data:`PREFLIGHT_STRIDE` of the path,
        outside the windows of its events)."""
        if self._first is not None or not len(time):
            return
        needed = self.sim.inverse_dynamics(q, qd, qdd)
        ratio = np.abs(needed) / self.sim.torque_limits
        over = (ratio > SATURATION).any(axis=1)
        if over.any():
            k = int(np.argmax(over))
            j = int(np.argmax(ratio[k]))
            self._first = (float(time[k]), j, float(needed[k, j]))

    def reasons(self) -> tuple[str, ...]:
        """The first sample whose commands need more than a motor has, if any."""
        if self._first is None:
            return ()
        when, j, needed = self._first
        name, unit = self.sim.actuated_names[j], self.unit[j]
        return (
            f"preflight (inverse dynamics of the commands): {name} needs {abs(needed):.1f} "
            f"{unit} at t = {when:.6g} s; its motor has {self.sim.torque_limits[j]:.1f} {unit}",
        )
