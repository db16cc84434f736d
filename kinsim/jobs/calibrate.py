"""Calibration jobs: the proof by simulation (``kinsim calibrate ROBOT --simulate N``).

:func:`prove` builds a true robot with random errors (:mod:`kinsim.calibration.simulate`),
plans ``N`` configurations (:mod:`kinsim.calibration.plan`), measures the true robot's
tool site in MuJoCo there with noise, calibrates the nominal table from those
measurements, and checks the result where it was not measured: the position error of the
nominal and the calibrated table against MuJoCo's true tool at validation configurations
drawn within the limits, every identified parameter against the truth (in sigmas), and
a scenario run three times with the true robot as MuJoCo's plant, planned with the
nominal table, the calibrated table and the true table itself (the servo's own floor).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np

from kinsim.calibration.identify import calibrate
from kinsim.calibration.measurements import Measurements
from kinsim.calibration.plan import Plan, plan
from kinsim.calibration.result import Calibration
from kinsim.calibration.simulate import Bench, Truth, true_robot
from kinsim.errors import KinsimError
from kinsim.ik.robot import Robot
from kinsim.jobs.run import run_scenario
from kinsim.model.dh import DHTable
from kinsim.model.transforms import FloatArray
from kinsim.scenario.load import load_scenario, scenario_files
from kinsim.scenario.spec import Scenario

VALIDATION = 1000
"""Validation configurations, drawn within the limits."""
SIGMAS = 3.0
"""An identified parameter agrees with the truth within this many standard deviations."""


@dataclass(frozen=True)
class ScenarioRun:
    """One run of the scenario with the true robot as the plant.

    Attributes:
        table: Which table planned it: ``nominal``, ``calibrated`` or ``true``.
        max_task: Largest distance of the simulated tool from the path [m].
        max_tracking: Largest distance of the simulated tool from FK of the commands [m].
        passed: The run's verdict.
    """

    table: str
    max_task: float
    max_tracking: float
    passed: bool


@dataclass(frozen=True)
class Proof:
    """The outcome of :func:`prove`.

    Attributes:
        truth: The true robot.
        plan: The measured configurations.
        measurements: What was measured (MuJoCo plus noise).
        calibration: The calibration of the nominal table.
        noise: Position noise per coordinate [m].
        nominal_error: RMS and max position error [m] of the nominal table at the
            validation configurations (against MuJoCo's true tool).
        calibrated_error: The same for the calibrated table.
        within: Identified parameters within :data:`SIGMAS` of the truth.
        compared: Identified parameters compared (each a table parameter or ``beta``).
        scenario: The scenario's name ("" when none was run).
        runs: Its runs, planned with each table.
        validation: How many validation configurations.
    """

    truth: Truth
    plan: Plan = field(repr=False)
    measurements: Measurements = field(repr=False)
    calibration: Calibration = field(repr=False)
    noise: float
    nominal_error: tuple[float, float]
    calibrated_error: tuple[float, float]
    within: int
    compared: int
    scenario: str
    runs: tuple[ScenarioRun, ...]
    validation: int = VALIDATION


def default_scenario(robot: Robot) -> Scenario | None:
    """The first built-in scenario of this robot expected to pass (None if there is none)."""
    for path in scenario_files():
        try:
            sc = load_scenario(path)
        except KinsimError:  # a broken built-in file is not this job's to report
            continue
        if sc.mechanism.name == robot.name and sc.expect == "pass" and sc.plant is None:
            return sc
    return None


def _error(table: DHTable, bench: Bench, q: FloatArray) -> tuple[float, float]:
    dist = np.linalg.norm(Robot(table).fk(q)[:, :3, 3] - bench.tool_poses(q)[:, :3, 3], axis=1)
    return float(np.sqrt(np.mean(dist**2))), float(np.max(dist))


def agreement(cal: Calibration, truth: Truth) -> tuple[int, int]:
    """How many identified parameters lie within :data:`SIGMAS` of the truth, of how many."""
    names = cal.space.names
    inside = 0
    for e in cal.estimates:
        k = names.index(e.name)
        if abs(e.change - truth.changes[k]) <= SIGMAS * e.sigma:
            inside += 1
    return inside, len(cal.estimates)


def prove(
    robot: Robot,
    n: int,
    length: float,
    angle: float,
    noise: float,
    *,
    seed: int = 0,
    scenario: Scenario | None = None,
    validation: int = VALIDATION,
    measured: Plan | None = None,
    name: str | None = None,
    rotation_noise: float | None = None,
) -> Proof:
    """The proof by simulation (see the module doc).

    Args:
        robot: The nominal robot.
        n: Configurations to measure.
        length: Standard deviation of the truth's length errors [m].
        angle: Standard deviation of its angle errors [rad].
        noise: Standard deviation of each measured coordinate [m].
        seed: Seed of the errors, the plan's pool, the noise and the validation set.
        scenario: Run with each table (None: none run).
        validation: Validation configurations.
        measured: A plan made already (reused across truths of one robot).
        name: The calibrated table's name (default ``<robot>_calibrated``).
        rotation_noise: Measure the orientation too, with this noise per rotation
            component [rad] (None: positions only).
    """
    rng = np.random.default_rng(seed)
    orientation = rotation_noise is not None
    truth = true_robot(robot, length, angle, rng, orientation=orientation)
    chosen = (
        measured if measured is not None else plan(robot, n, seed=seed, orientation=orientation)
    )
    bench = Bench(truth.table)
    meas = bench.measure(np.asarray(chosen.q), noise, rng, rotation_noise)
    cal = calibrate(robot, meas, name=name)
    qv = robot.random_q(validation, rng)
    within, compared = agreement(cal, truth)
    runs: list[ScenarioRun] = []
    if scenario is not None:
        plant = Robot(truth.table)
        for label, table in (
            ("nominal", robot.table),
            ("calibrated", cal.table),
            ("true", truth.table),
        ):
            sc = dataclasses.replace(scenario, mechanism=Robot(table), plant=plant)
            res = run_scenario(sc, logs=None, keep="none")
            runs.append(ScenarioRun(label, res.max_task, res.max_tracking, res.ok))
    return Proof(
        truth=truth,
        plan=chosen,
        measurements=meas,
        calibration=cal,
        noise=noise,
        nominal_error=_error(robot.table, bench, qv),
        calibrated_error=_error(cal.table, bench, qv),
        within=within,
        compared=compared,
        scenario="" if scenario is None else scenario.name,
        runs=tuple(runs),
        validation=validation,
    )


def proof_lines(proof: Proof) -> list[str]:
    """The proof's figures as text lines (mm)."""
    mm = 1e3
    lines = [
        f"  simulated: a true robot with errors in {len(proof.truth.perturbed)} parameters, "
        f"measured in MuJoCo at {len(proof.measurements)} planned configurations "
        f"(O1 {proof.plan.observability:.4g} m; random ones {proof.plan.random_observability:.4g}"
        f" m), noise {proof.noise * mm:.4g} mm per coordinate",
        f"  validation at {proof.validation} random configurations, position error RMS / max:",
        f"    nominal table     {proof.nominal_error[0] * mm:.4f} / "
        f"{proof.nominal_error[1] * mm:.4f} mm",
        f"    calibrated table  {proof.calibrated_error[0] * mm:.4f} / "
        f"{proof.calibrated_error[1] * mm:.4f} mm"
        f"  (twice the noise: {2 * proof.noise * mm:.4g} mm)",
        f"  identified parameters within {SIGMAS:g} sigma of the truth: {proof.within} of "
        f"{proof.compared}",
    ]
    if proof.runs:
        lines.append(f"  scenario {proof.scenario} with the true robot in MuJoCo, planned with:")
        for run in proof.runs:
            verdict = "pass" if run.passed else "FAIL"
            task = "n/a" if math.isnan(run.max_task) else f"{run.max_task * mm:.4f} mm"
            lines.append(
                f"    {run.table + ' table':<18}max task error {task}, max tracking "
                f"{run.max_tracking * mm:.4f} mm, {verdict}"
            )
    return lines
