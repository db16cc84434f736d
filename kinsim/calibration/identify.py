"""Identification: Levenberg-Marquardt over the identifiable parameters.

:func:`calibrate` goes from a nominal robot and measurements to a :class:`Calibration`:

1. the parameters (:class:`~kinsim.calibration.parameters.ParameterSpace`): every DH
   parameter, the base and the tool, Hayati's ``beta`` for nearly parallel axes;
2. which of them any measurements of this kind could identify (the factorisation of
   :mod:`kinsim.calibration.identifiability` at :data:`POOL` seeded configurations), then
   which these measurements do identify; too few measurements, or all at one
   configuration, is a :class:`~kinsim.errors.MeasurementError`;
3. Levenberg-Marquardt (Marquardt's diagonal scaling) on the weighted residuals
   ``(model - measured) / sigma``: positions [m], orientations as the rotation vector of
   ``R_model R_measured^T`` [rad], with the analytic Jacobian
   (:mod:`kinsim.calibration.kinematics`). The noise of positions and of orientations is
   estimated from the residuals (one refit re-weights them) unless given;
4. standard deviations from ``s^2 (J^T J)^-1`` at the solution, ``s^2`` the residuals'
   variance per degree of freedom;
5. a DH table cannot hold a Hayati ``beta``: the table written is refitted with every
   ``beta`` at zero (exact for a robot that is a DH table; the report gives both
   residuals, so a robot whose axes really are tilted that way shows it).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike

from kinsim.calibration.identifiability import Rank, Unidentifiable, observability, rank
from kinsim.calibration.kinematics import pose_jacobian, poses
from kinsim.calibration.measurements import Measurements
from kinsim.calibration.parameters import Kind, ParameterSpace
from kinsim.calibration.result import Calibration, Estimate, residuals
from kinsim.model.bounds import name_problem
from kinsim.model.chain import SerialChain
from kinsim.model.transforms import FloatArray, quat_to_matrix, rotation_log

POOL = 64
"""Seeded configurations that decide what measurements of a kind can identify at all."""
POOL_SEED = 20240
"""Their seed (fixed: the same robot always has the same identifiable set)."""
PRIOR_NOISE = (1e-4, 1e-3)
"""Weights of the first fit: position [m] and rotation [rad] noise (then estimated)."""
MAX_ITERATIONS = 200
"""Levenberg-Marquardt iterations at most."""
STEP_TOLERANCE = 1e-10
"""Converged when the scaled step is below this (relative to the scaled parameters + 1)."""
COST_TOLERANCE = 1e-12
"""Converged when the cost falls by less than this fraction (a millionth of a micrometre
in a 0.05 mm residual)."""
MAX_REJECTIONS = 12
"""Rejected steps in a row (damping raised tenfold each) before descent counts as done."""


class Problem:
    """Weighted residuals and their Jacobian for one measurement set."""

    def __init__(
        self, space: ParameterSpace, meas: Measurements, weights: tuple[float, float]
    ) -> None:
        self.space = space
        self.q = np.asarray(meas.q)
        self.p = np.asarray(meas.position)
        quat = meas.quaternions_normalised()
        self.r_meas = None if quat is None else quat_to_matrix(quat)
        self.weights = weights

    def _residual(self, pose: FloatArray) -> FloatArray:
        wp, wr = self.weights
        parts = [((pose[:, :3, 3] - self.p) / wp).ravel()]
        if self.r_meas is not None:
            rel = pose[:, :3, :3] @ np.swapaxes(self.r_meas, 1, 2)
            parts.append((rotation_log(rel) / wr).ravel())
        return np.concatenate(parts)

    def residual(self, x: FloatArray) -> FloatArray:
        return self._residual(poses(self.space, x, self.q))

    def residual_jacobian(self, x: FloatArray) -> tuple[FloatArray, FloatArray]:
        pose, jac = pose_jacobian(self.space, x, self.q)
        wp, wr = self.weights
        blocks = [(jac[:, :3, :] / wp).reshape(-1, self.space.size)]
        if self.r_meas is not None:
            blocks.append((jac[:, 3:, :] / wr).reshape(-1, self.space.size))
        return self._residual(pose), np.concatenate(blocks)


def levenberg_marquardt(
    problem: Problem, x0: FloatArray, keep: Sequence[int]
) -> tuple[FloatArray, int]:
    """Levenberg-Marquardt over the columns ``keep``; the others stay as in ``x0``.

    Returns:
        The solution (all ``P`` changes) and the iterations taken.
    """
    idx = np.asarray(keep, dtype=int)
    x = np.array(x0, dtype=float)
    r, jac = problem.residual_jacobian(x)
    cost = float(r @ r)
    lam = 1e-3
    diag = np.zeros(len(idx))
    eye = np.eye(len(idx))
    it = 0
    for it in range(1, MAX_ITERATIONS + 1):  # noqa: B007 (the count is returned)
        j = jac[:, idx]
        a = j.T @ j
        g = j.T @ r
        diag = np.maximum(diag, np.diag(a))  # Marquardt: scale-invariant damping
        scale = np.sqrt(np.where(diag > 0, diag, 1.0))
        a_s = a / np.outer(scale, scale)
        g_s = g / scale
        accepted = None
        for _ in range(MAX_REJECTIONS):
            try:
                step_s = np.linalg.solve(a_s + lam * eye, -g_s)
            except np.linalg.LinAlgError:
                lam *= 10.0
                continue
            trial = x.copy()
            trial[idx] += step_s / scale
            r_t = problem.residual(trial)
            cost_t = float(r_t @ r_t)
            if math.isfinite(cost_t) and cost_t < cost:
                accepted = (trial, r_t, cost_t, step_s)
                break
            lam *= 10.0
        if accepted is None:
            break  # no descent left at the working precision: converged
        trial, r_t, cost_t, step_s = accepted
        small_step = np.linalg.norm(step_s) <= STEP_TOLERANCE * (
            np.linalg.norm(x[idx] * scale) + 1.0
        )
        small_cost = cost - cost_t <= COST_TOLERANCE * cost
        x, r, cost = trial, r_t, cost_t
        lam = max(lam / 10.0, 1e-12)
        if small_step or small_cost:
            break
        r, jac = problem.residual_jacobian(x)
    return x, it


def _pool(chain: SerialChain, orientation: bool) -> Measurements:
    """Seeded configurations within the limits (poses are not needed, only the Jacobian)."""
    q = chain.random_q(POOL, np.random.default_rng(POOL_SEED))
    quat = np.tile([1.0, 0.0, 0.0, 0.0], (POOL, 1)) if orientation else None
    return Measurements(q, np.zeros((POOL, 3)), quat)


def structural_rank(space: ParameterSpace, chain: SerialChain, orientation: bool) -> Rank:
    """What measurements of this kind (positions, or full poses) could identify at all."""
    problem = Problem(space, _pool(chain, orientation), PRIOR_NOISE)
    _, jac = problem.residual_jacobian(np.zeros(space.size))
    return rank(jac, space.names)


def _check_count(meas: Measurements, identifiable: int) -> None:
    per = 6 if meas.has_orientation else 3
    if len(meas) * per <= identifiable:
        need = identifiable // per + 1
        kind = "pose" if meas.has_orientation else "position"
        raise meas.fail(
            None,
            f"expected at least {need} measurements for {identifiable} identifiable "
            f"parameters ({per} equations a {kind} measurement), got {len(meas)}",
        )
    if len(meas) > 1 and np.all(np.ptp(meas.q, axis=0) == 0.0):
        raise meas.fail(
            None,
            f"all {len(meas)} measurements are at one configuration; expected measurements "
            "at different joint configurations",
        )


def _unit_scale(space: ParameterSpace, reach: float) -> FloatArray:
    return np.array([1.0 if p.kind is Kind.LENGTH else reach for p in space.parameters])


def _residual_parts(
    space: ParameterSpace, meas: Measurements, x: FloatArray
) -> tuple[FloatArray, FloatArray]:
    pose = poses(space, x, np.asarray(meas.q))
    dp = np.asarray(meas.position) - pose[:, :3, 3]
    quat = meas.quaternions_normalised()
    if quat is None:
        return dp, np.zeros(0)
    rel = pose[:, :3, :3] @ np.swapaxes(quat_to_matrix(quat), 1, 2)
    return dp, np.linalg.norm(rotation_log(rel), axis=1)


def calibrate(
    robot: SerialChain,
    measurements: Measurements,
    *,
    name: str | None = None,
    noise: tuple[float, float] | None = None,
    hayati: bool = True,
) -> Calibration:
    """Identify ``robot``'s table from measured tool poses.

    Args:
        robot: The nominal robot (a :class:`~kinsim.ik.robot.Robot` or any chain).
        measurements: Joint readings and measured tool positions (and orientations).
        name: The calibrated table's name (default ``<robot>_calibrated``).
        noise: Known noise of one position coordinate [m] and one rotation component
            [rad]; None: estimated from the residuals. Sets the weights (and, given,
            the standard deviations: then ``s = 1``).
        hayati: Use Hayati's ``beta`` for nearly parallel axes (False: plain DH with the
            ill-conditioned ``d`` left to the rank test).

    Returns:
        The :class:`~kinsim.calibration.result.Calibration`.

    Raises:
        MeasurementError: the measurements are malformed, outside the joint limits, too
            few for the identifiable parameters, or all at one configuration.
        ParameterError: ``name`` is not a valid model name.
    """
    from kinsim.errors import ParameterError

    new_name = name if name is not None else f"{robot.name}_calibrated"
    problem_text = name_problem(new_name)
    if problem_text:
        raise ParameterError("calibrate.name", problem_text)
    measurements.check(robot)
    space = ParameterSpace(robot.table, hayati=hayati)
    structural = structural_rank(space, robot, measurements.has_orientation)
    _check_count(measurements, len(structural.kept))
    weights = noise if noise is not None else PRIOR_NOISE
    problem = Problem(space, measurements, weights)
    x0 = np.zeros(space.size)
    _, jac0 = problem.residual_jacobian(x0)
    data = rank(jac0, space.names, structural.kept, "not excited by these measurements")
    keep = data.kept
    x, iterations = levenberg_marquardt(problem, x0, keep)
    if noise is None and measurements.has_orientation:
        # Re-weight positions against orientations by their residuals' own scatter.
        r = problem.residual(x)
        m3 = 3 * len(measurements)
        share = 1.0 - len(keep) / len(r)
        sp = math.sqrt(float(r[:m3] @ r[:m3]) / (m3 * share)) * weights[0]
        so = math.sqrt(float(r[m3:] @ r[m3:]) / (m3 * share)) * weights[1]
        weights = (max(sp, 1e-12), max(so, 1e-12))
        problem = Problem(space, measurements, weights)
        x, more = levenberg_marquardt(problem, x, keep)
        iterations += more
    r, jac = problem.residual_jacobian(x)
    j = jac[:, list(keep)]
    dof = len(r) - len(keep)
    s2 = 1.0 if noise is not None else float(r @ r) / max(dof, 1)
    col = np.linalg.norm(j, axis=0)
    _, sv, vt = np.linalg.svd(j / col, full_matrices=False)
    cov = (vt.T / sv**2) @ vt / np.outer(col, col) * s2
    sigma = np.sqrt(np.diag(cov))
    condition = float(sv[0] / sv[-1])
    # The noise estimate: the a-posteriori variance back in physical units.
    m3 = 3 * len(measurements)
    scatter = math.sqrt(s2)
    est_noise = (
        weights[0] * scatter,
        weights[1] * scatter if measurements.has_orientation else math.nan,
    )
    # Physical scale for O1: positions in m, orientations in rad times the reach.
    phys = np.concatenate([jac[:m3] * weights[0], jac[m3:] * (weights[1] * robot.reach)])
    o1 = observability(
        phys[:, list(keep)], _unit_scale(space, robot.reach)[list(keep)], len(measurements)
    )
    betas = [k for k in keep if space.parameters[k].field == "beta"]
    x_table = x
    if betas:
        x_table = x.copy()
        x_table[betas] = 0.0
        rest = [k for k in keep if k not in betas]
        x_table, more = levenberg_marquardt(problem, x_table, rest)
        iterations += more
    estimates = tuple(
        Estimate(
            name=space.parameters[k].name,
            kind=space.parameters[k].kind,
            nominal=space.parameters[k].nominal,
            value=space.parameters[k].nominal + float(x[k]),
            sigma=float(sigma[i]),
            in_table=space.parameters[k].field != "beta",
        )
        for i, k in enumerate(keep)
    )
    unidentifiable: tuple[Unidentifiable, ...] = structural.unidentifiable + data.unidentifiable
    unidentifiable = tuple(sorted(unidentifiable, key=lambda u: u.index))
    pb, rb = _residual_parts(space, measurements, x0)
    pa, ra = _residual_parts(space, measurements, x_table)
    ph, rh = _residual_parts(space, measurements, x)
    orient = measurements.has_orientation
    return Calibration(
        robot=robot.name,
        table=space.table_at(x_table, new_name),
        estimates=estimates,
        unidentifiable=unidentifiable,
        held=space.held,
        before=residuals(pb, rb if orient else None),
        after=residuals(pa, ra if orient else None),
        after_hayati=residuals(ph, rh if orient else None),
        condition=condition,
        observability=o1,
        noise=est_noise,
        iterations=iterations,
        measurements=len(measurements),
        orientation=orient,
        position_before=pb,
        position_after=pa,
        rotation_before=rb,
        rotation_after=ra,
        measured=np.asarray(measurements.position),
        changes=x_table,
        space=space,
    )


def measurements_of(
    q: ArrayLike, position: ArrayLike, orientation: ArrayLike | None = None
) -> Measurements:
    """:class:`Measurements` from arrays (SI units; quaternions ``wxyz``)."""
    return Measurements(
        np.asarray(q, dtype=float),
        np.asarray(position, dtype=float),
        None if orientation is None else np.asarray(orientation, dtype=float),
    )
