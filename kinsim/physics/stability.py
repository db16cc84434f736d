"""Will the servos be stable? Checked from the compiled model before anything runs.

The position servos are ``M qdd = -Kp q - Kv qd`` with diagonal ``Kp = w^2 M_t`` and
``Kv = 2 zeta w M_t`` (``M_t`` the inertia each servo was tuned for). ``Kv`` is
proportional to ``Kp``, so the modes of ``M^-1 Kp`` (frequencies ``w_i``) decouple the
damped system too, with damping rates ``c_i = 2 zeta w_i^2 / w``. At each sampled state
(home and random ones; for a closed chain the inertia is projected onto the loop
constraints) the stiffest mode is checked against the integrator's stability bound for a
step ``h`` (Jury's criterion of each one-step map):

* ``implicitfast``, ``implicit`` (damping implicit): ``(h w_i)^2 < 4 + 2 h c_i``;
* ``Euler`` (semi-implicit, actuator damping explicit): ``(h w_i)^2 < 4 - 2 h c_i`` and
  ``h c_i < 2``;
* ``RK4``: ``|R(h lambda)| <= 1`` for both eigenvalues ``lambda`` of the mode, ``R`` the
  RK4 polynomial.

A closed chain's loops are soft equality constraints with a time constant of two steps;
they couple with the servos, and the stiffest mode must also keep ``h w_i < 1``
(:data:`CLOSED_LOOP_LIMIT`, measured: the quadruped diverged at ``h w_i = 1.7``). A margin
of :data:`MARGIN` on the step is kept. The criterion is sufficient, not necessary: it
holds for every sampled state of the workspace, so a path that stays near home may run
with settings it refuses. Measured over 864 runs (8 built-in mechanisms, 4 integrators,
3 timesteps, 9 bandwidths, 0.6 s of 0.1 rad sines): no run it accepts diverged; it
refused 99 that ran (most of them with the explicit integrators).
"""

from __future__ import annotations

import cmath
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from kinsim.model.transforms import FloatArray
from kinsim.physics.engine import mujoco

MARGIN = 1.25
"""The step is checked as if it were this much longer [-]."""
CLOSED_LOOP_LIMIT = 1.0
"""Largest ``h w_i`` of a closed chain's stiffest servo mode [-]."""
STATES = 16
"""Random states sampled besides home."""


@dataclass(frozen=True)
class Stability:
    """The stiffest servo mode and whether the integrator keeps it stable.

    Attributes:
        stable: The criterion holds at every sampled state.
        w_max: Frequency of the stiffest mode [rad/s].
        c_max: Its damping rate [1/s].
        joint: The actuated joint that moves most in that mode.
        max_bandwidth: The largest servo bandwidth that would be stable [rad/s].
        max_timestep: The largest timestep that would be stable [s].
    """

    stable: bool
    w_max: float
    c_max: float
    joint: str
    max_bandwidth: float
    max_timestep: float


def _stable(integrator: str, h: float, w: float, c: float, closed: bool) -> bool:
    x2, hc = (h * w) ** 2, h * c
    if closed and x2 >= CLOSED_LOOP_LIMIT**2:
        return False
    if integrator in ("implicitfast", "implicit"):
        return x2 < 4.0 + 2.0 * hc
    if integrator == "Euler":
        return x2 < 4.0 - 2.0 * hc and hc < 2.0
    # RK4: both roots of l^2 + c l + w^2 = 0 inside the stability region.
    disc = cmath.sqrt(c * c / 4.0 - w * w)
    for lam in (-c / 2.0 + disc, -c / 2.0 - disc):
        z = h * lam
        if abs(1 + z + z * z / 2 + z**3 / 6 + z**4 / 24) > 1.0:
            return False
    return True


def _modes(
    model: Any, qpos: FloatArray, act: np.ndarray, kp: FloatArray
) -> tuple[FloatArray, FloatArray]:
    """Squared mode frequencies ``(nact,)`` of ``M^-1 Kp`` at one state, and the modes."""
    data = mujoco.MjData(model)
    data.qpos[:] = qpos
    mujoco.mj_forward(model, data)
    full = np.zeros((model.nv, model.nv))
    mujoco.mj_fullM(model, data, full)
    minv = np.linalg.inv(full)
    if model.neq and data.nefc:
        # Closed loops: the inertia the servos feel, projected onto the constraints.
        jac = np.asarray(data.efc_J).reshape(data.nefc, model.nv)
        inner = np.linalg.pinv(jac @ minv @ jac.T, rcond=1e-10)
        minv = minv - minv @ jac.T @ inner @ jac @ minv
    a = minv[np.ix_(act, act)] * kp[None, :]
    values, vectors = np.linalg.eig(a)
    return np.maximum(values.real, 0.0), np.abs(vectors.real)


def servo_stability(
    model: Any,
    states: FloatArray,
    act_dofs: np.ndarray,
    joints: tuple[str, ...],
    bandwidth: float,
    dampratio: float,
    integrator: str,
    timestep: float,
) -> Stability:
    """Check the servos of a compiled model at the given states ``(K, nq)``."""
    kp = model.actuator_gainprm[: len(act_dofs), 0].copy()  # the servos come first
    w_max, joint = 0.0, joints[0]
    for qpos in states:
        w2, vectors = _modes(model, qpos, act_dofs, kp)
        k = int(np.argmax(w2))
        if w2[k] > w_max**2:
            w_max, joint = math.sqrt(float(w2[k])), joints[int(np.argmax(vectors[:, k]))]
    c_max = 2.0 * dampratio * w_max**2 / bandwidth
    h = MARGIN * timestep
    closed = bool(model.neq)
    stable = _stable(integrator, h, w_max, c_max, closed)
    # Mode frequencies scale with the bandwidth: w_i = w * r, c_i = 2 zeta w r^2.
    ratio = w_max / bandwidth

    def ok_bandwidth(w: float) -> bool:
        return _stable(integrator, h, w * ratio, 2.0 * dampratio * w * ratio**2, closed)

    def ok_step(step: float) -> bool:
        return _stable(integrator, MARGIN * step, w_max, c_max, closed)

    return Stability(
        stable=stable,
        w_max=w_max,
        c_max=c_max,
        joint=joint,
        max_bandwidth=_largest(ok_bandwidth, bandwidth),
        max_timestep=_largest(ok_step, timestep),
    )


def _largest(ok: Any, start: float) -> float:
    """The largest ``x`` with ``ok(x)`` (monotone: true below a threshold), near ``start``."""
    lo, hi = start, start
    if ok(start):
        while ok(hi) and hi < start * 1e6:
            lo, hi = hi, hi * 2.0
        if ok(hi):
            return hi
    else:
        while not ok(lo) and lo > start * 1e-9:
            hi, lo = lo, lo / 2.0
        if not ok(lo):
            return 0.0
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if ok(mid) else (lo, mid)
    return lo
