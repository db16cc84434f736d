"""Velocity, acceleration and jerk along a run: the joints', the tool's, and the joints'
published limits.

Commanded rates are differences of the commanded samples, the setpoints the servos
receive at every step (second-order central differences, one-sided at the ends: exact
for quadratics, O(dt^2) otherwise). Simulated joint rates come from MuJoCo's own state:
``qvel`` as integrated, its first difference the acceleration the integrator applied
(exact for MuJoCo's semi-implicit Euler), the next the jerk. The tool's rates follow from
the joints' by the kinematics: ``v = J qd`` and ``a = J qdd + Jdot qd``
(:meth:`SerialChain.accelerations`); the tool's jerk is the difference of ``a``.

A command that jumps (a branch switch through the joints' limits, a step in a joint
path) has no finite rate: its rates are ``inf`` there, which a limit never passes.
"""

from __future__ import annotations

import weakref
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from kinsim.ik.track import JUMP
from kinsim.model.chain import SerialChain
from kinsim.model.transforms import FloatArray

if TYPE_CHECKING:
    from kinsim.model.acceleration import Constants

KINDS = ("velocity", "acceleration", "jerk")
# Units of each kind, revolute and prismatic.
_UNITS = {
    "velocity": ("rad/s", "m/s"),
    "acceleration": ("rad/s^2", "m/s^2"),
    "jerk": ("rad/s^3", "m/s^3"),
}


def differences(x: FloatArray, timestep: float) -> FloatArray:
    """``dx/dt`` of samples ``x (T, ...)`` taken every ``timestep`` [s] (central inside,
    one-sided second order at the ends)."""
    if len(x) < 3:
        return np.zeros_like(x) if len(x) < 2 else np.repeat(np.diff(x, axis=0) / timestep, 2, 0)
    return np.asarray(np.gradient(x, timestep, axis=0, edge_order=2))


def commanded_joint_rates(commands: FloatArray, timestep: float) -> tuple[FloatArray, ...]:
    """``(qd, qdd, qddd)`` of the commanded joint samples ``(T, n)``; ``inf`` where the
    command jumps by more than :data:`kinsim.ik.track.JUMP` in one step."""
    qd = differences(commands, timestep)
    qdd = differences(qd, timestep)
    qddd = differences(qdd, timestep)
    if len(commands) >= 2:
        step = np.abs(np.diff(commands, axis=0))
        jump = np.zeros(commands.shape, dtype=bool)
        jump[1:] |= step > JUMP
        jump[:-1] |= step > JUMP
        for x in (qd, qdd, qddd):
            x[jump] = np.inf
    return qd, qdd, qddd


def simulated_joint_rates(qvel: FloatArray, timestep: float) -> tuple[FloatArray, ...]:
    """``(qd, qdd, qddd)`` from MuJoCo's ``qvel (T, n)``: the velocities, the integrator's
    accelerations ``(qvel_{k+1} - qvel_k) / dt`` (the last repeated), their difference."""
    if len(qvel) < 2:
        zero = np.zeros_like(qvel)
        return qvel, zero, zero
    qdd = np.empty_like(qvel)
    qdd[:-1] = np.diff(qvel, axis=0) / timestep
    qdd[-1] = qdd[-2]
    return qvel, qdd, differences(qdd, timestep)


def tool_velocity_acceleration(
    chain: SerialChain, q: FloatArray, qd: FloatArray, qdd: FloatArray
) -> tuple[FloatArray, FloatArray]:
    """The tool point's velocity ``J qd`` and acceleration ``J qdd + Jdot qd`` ``(T, 3)``
    in one compiled walk a sample (:func:`kinsim.model.acceleration.tool_motion`): the
    velocity is the acceleration at rest (``qd = 0``, so ``Jdot = 0``) with ``qdd = qd``,
    the same bits as :meth:`SerialChain.accelerations` gives either (no Jacobian is
    formed)."""
    # Imported here: the kernel loads numba, which importing the rates does not need.
    from kinsim.model import acceleration

    consts = _CONSTANTS.get(chain)
    if consts is None:
        consts = _CONSTANTS[chain] = acceleration.constants(
            chain.table.to_modified(), chain.frame_offsets()
        )
    return acceleration.tool_motion(consts, q, qd, qdd)


_CONSTANTS: weakref.WeakKeyDictionary[SerialChain, Constants] = weakref.WeakKeyDictionary()
"""The acceleration kernel's constants of each chain, made once (a run asks every piece)."""


def tool_rates(
    chain: SerialChain, q: FloatArray, qd: FloatArray, qdd: FloatArray, timestep: float
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """The tool point's speed, acceleration and jerk magnitudes ``(T,)`` [m/s, m/s^2,
    m/s^3] at ``q, qd, qdd (T, n)`` (non-finite joint rates give ``inf``)."""
    finite: np.ndarray = np.asarray(np.isfinite(qd).all(axis=1) & np.isfinite(qdd).all(axis=1))
    every = bool(finite.all())  # the usual piece: nothing to mask
    if every:
        qd_f, qdd_f = qd, qdd
    else:
        qd_f, qdd_f = np.where(finite[:, None], qd, 0.0), np.where(finite[:, None], qdd, 0.0)
    v, a = tool_velocity_acceleration(chain, q, qd_f, qdd_f)
    j = differences(a, timestep)
    speed, acc, jerk = (np.linalg.norm(x, axis=1) for x in (v, a, j))
    if every:
        return speed, acc, jerk
    bad = ~finite
    # A jerk difference reaches one sample beyond a non-finite one on either side.
    near = bad | np.r_[bad[1:], False] | np.r_[False, bad[:-1]]
    return np.where(bad, np.inf, speed), np.where(bad, np.inf, acc), np.where(near, np.inf, jerk)


@dataclass(frozen=True)
class Breach:
    """The first sample where a joint's commanded rate exceeds its limit."""

    kind: str
    """``velocity``, ``acceleration`` or ``jerk``."""
    joint: str
    time: float
    """[s]"""
    value: float
    """The rate there (its magnitude) [SI]."""
    limit: float
    prismatic: bool

    def reason(self) -> str:
        """One line for the verdict."""
        unit = _UNITS[self.kind][1 if self.prismatic else 0]
        return (
            f"joint {self.kind} limit broken by the command: {self.joint} at t = "
            f"{self.time:.6g} s, |{self.kind}| {self.value:.6g} {unit} > {self.limit:.6g} {unit}"
        )


def breaches(
    rates: tuple[FloatArray, ...],
    limits: FloatArray,
    time: FloatArray,
    names: tuple[str, ...],
    prismatic: np.ndarray,
) -> list[Breach]:
    """For each kind with a finite limit, the earliest breach ``|rate| > limit`` (one per
    kind; a NaN rate is a breach: it was not judged within the limit)."""
    out = []
    for k, (kind, rate) in enumerate(zip(KINDS, rates, strict=True)):
        lim = limits[:, k]
        judged = np.isfinite(lim)
        if not judged.any():
            continue
        over = ~(np.abs(rate[:, judged]) <= lim[judged])
        if not over.any():
            continue
        t, j = np.unravel_index(int(np.argmax(over.reshape(-1))), over.shape)
        joint = int(np.flatnonzero(judged)[j])
        out.append(
            Breach(
                kind,
                names[joint],
                float(time[t]),
                float(abs(rate[t, joint])),
                float(lim[joint]),
                bool(prismatic[joint]),
            )
        )
    return out


WINDOW = 3
"""Samples of commands beyond each end of a piece that its rates need: the jerk is a
third nested central difference, exact there as if the path were differentiated whole."""


def commanded_window(
    window: FloatArray, first: int, n: int, timestep: float
) -> tuple[FloatArray, ...]:
    """``(qd, qdd, qddd)`` of ``n`` samples starting at ``window[first]``, differentiated
    over the whole ``window`` (commands with up to :data:`WINDOW` more on each side)."""
    qd, qdd, qddd = commanded_joint_rates(window, timestep)
    return qd[first : first + n], qdd[first : first + n], qddd[first : first + n]


class SimulatedRates:
    """Simulated joint and tool rates piece by piece, the same whatever the cuts.

    Causal differences of MuJoCo's ``qvel``: the acceleration at sample ``k`` is
    ``(qvel_k - qvel_(k-1)) / dt`` (what the integrator applied over the step into ``k``),
    the jerk its difference; the tool's jerk the difference of its acceleration. Before
    there is a previous sample, both are 0. The last samples of a piece are carried.
    """

    def __init__(self, chain: SerialChain, timestep: float) -> None:
        self.chain, self.timestep = chain, timestep
        self._qvel: FloatArray | None = None
        self._qdd: FloatArray | None = None
        self._acc: FloatArray | None = None

    def add(
        self, q: FloatArray, qvel: FloatArray
    ) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray, FloatArray, FloatArray]:
        """``(qd, qdd, qddd, tool speed, tool acceleration, tool jerk)`` of one piece."""
        dt = self.timestep
        prev = qvel[:1] if self._qvel is None else self._qvel
        qdd = (qvel - np.concatenate([prev, qvel[:-1]])) / dt
        prev_qdd = qdd[:1] if self._qdd is None else self._qdd
        qddd = (qdd - np.concatenate([prev_qdd, qdd[:-1]])) / dt
        if self._qdd is None:
            qddd[:2] = 0.0
        v, a = tool_velocity_acceleration(self.chain, q, qvel, qdd)
        prev_a = a[:1] if self._acc is None else self._acc
        j = (a - np.concatenate([prev_a, a[:-1]])) / dt
        if self._acc is None:
            j[:2] = 0.0
        self._qvel, self._qdd, self._acc = qvel[-1:], qdd[-1:], a[-1:]
        speed, acc, jerk = (np.linalg.norm(x, axis=1) for x in (v, a, j))
        return qvel, qdd, qddd, speed, acc, jerk


FIGURES = (
    "max_tool_speed_cmd",
    "max_tool_acc_cmd",
    "max_tool_jerk_cmd",
    "max_tool_speed_sim",
    "max_tool_acc_sim",
    "max_tool_jerk_sim",
)
"""The summary's rate figures [m/s, m/s^2, m/s^3]: the tool point's largest commanded and
simulated speed, acceleration and jerk (``inf`` where the command jumps)."""


class RateTally:
    """Rates gathered piece by piece: the tool's maxima, and against the scenario's limits
    the largest fraction of each limit used and the first breach of each kind."""

    def __init__(
        self, limits: FloatArray | None, names: tuple[str, ...], prismatic: np.ndarray
    ) -> None:
        self.limits, self.names, self.prismatic = limits, names, prismatic
        self._max = dict.fromkeys(FIGURES, 0.0)
        self._fraction = [0.0, 0.0, 0.0]
        self._breach: dict[str, Breach] = {}

    def add(
        self,
        time: FloatArray,
        joints_cmd: tuple[FloatArray, ...],
        tool_cmd: tuple[FloatArray, ...],
        tool_sim: tuple[FloatArray, ...],
    ) -> None:
        """The next piece: commanded joint rates, the tool's commanded and simulated
        speed, acceleration and jerk."""
        if not len(time):
            return
        for key, series in zip(FIGURES, (*tool_cmd, *tool_sim), strict=True):
            # np.maximum, not max(): a NaN is kept whichever piece it is in.
            self._max[key] = float(np.maximum(self._max[key], np.max(series)))
        if self.limits is None:
            return
        for k, rate in enumerate(joints_cmd):
            lim = self.limits[:, k]
            judged = np.isfinite(lim)
            if judged.any():
                used = np.abs(rate[:, judged]) / lim[judged]
                self._fraction[k] = float(np.maximum(self._fraction[k], np.max(used)))
        for b in breaches(joints_cmd, self.limits, time, self.names, self.prismatic):
            self._breach.setdefault(b.kind, b)  # pieces come in order: the first stays

    def figures(self) -> dict[str, float]:
        """The summary's figures: :data:`FIGURES`, and ``max_<kind>_fraction`` of each
        judged kind (the commanded rate over its limit, at its largest)."""
        out = dict(self._max)
        if self.limits is not None:
            for k, kind in enumerate(KINDS):
                if np.isfinite(self.limits[:, k]).any():
                    out[f"max_{kind}_fraction"] = self._fraction[k]
        return out

    def reasons(self) -> list[str]:
        """One line per kind whose limit a command broke (the first time and joint)."""
        return [self._breach[k].reason() for k in KINDS if k in self._breach]
