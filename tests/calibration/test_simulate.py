"""The proof by simulation: true robots with random errors measured in MuJoCo (its tool
site), calibrated, validated where they were not measured; and the tolerance study's
PUMA with a 1 mm long upper arm brought back onto its circle."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest

import kinsim
from kinsim.calibration import calibrate
from kinsim.calibration.plan import plan
from kinsim.calibration.simulate import Bench
from kinsim.jobs.calibrate import prove

MM, DEG = 1e-3, math.pi / 180.0
SCENARIOS = Path(__file__).parents[2] / "scenarios"


def test_mujoco_measures_what_kinsim_fk_says() -> None:
    robot = kinsim.load_robot("ur5e")
    q = robot.random_q(200, np.random.default_rng(0))
    bench = Bench(robot.table)
    np.testing.assert_allclose(bench.tool_poses(q), robot.fk(q), atol=1e-12)


@pytest.mark.slow
def test_one_hundred_perturbations() -> None:
    """100 seeded true PUMAs (0.5 mm, 0.1 deg errors), 100 planned position measurements
    each with 0.05 mm noise: the calibrated table is within twice the noise of MuJoCo's
    true tool at 1000 validation configurations (RMS and max), and >= 95% of the
    identified parameters lie within 3 sigma of the truth."""
    robot = kinsim.load_robot("puma560")
    chosen = plan(robot, 100, seed=0)
    noise = 0.05 * MM
    rms, worst, within, compared = [], [], 0, 0
    for seed in range(100):
        proof = prove(robot, 100, 0.5 * MM, 0.1 * DEG, noise, seed=seed, measured=chosen)
        rms.append(proof.calibrated_error[0])
        worst.append(proof.calibrated_error[1])
        within += proof.within
        compared += proof.compared
        assert proof.nominal_error[0] > 10 * noise
    assert max(worst) <= 2 * noise, max(worst)
    assert max(rms) <= noise
    assert within / compared >= 0.95, within / compared


@pytest.mark.slow
def test_tolerance_study_puma_comes_back_onto_its_circle() -> None:
    """sweeps/puma_a2_tolerance.toml's PUMA with a2 1 mm long: planned with the nominal
    table it leaves its circle by ~1 mm; calibrated from 100 MuJoCo measurements (0.05 mm
    noise) it is within 0.05 mm of what the true table itself achieves (the servo's lag,
    0.058 mm, is the floor of a run with the default feed-forward), and its table is within
    0.05 mm of the circle kinematically. With computed torque (the lag taken out: the true
    table 0.009 mm) the calibrated run itself stays within 0.05 mm of the circle."""
    robot = kinsim.load_robot("puma560")
    rows = list(robot.table.rows)
    rows[2] = dataclasses.replace(rows[2], a=rows[2].a + 1e-3)
    truth = dataclasses.replace(robot.table, name="puma_a2_long", rows=tuple(rows))
    rng = np.random.default_rng(0)
    meas = Bench(truth).measure(np.asarray(plan(robot, 100).q), 0.05 * MM, rng)
    cal = calibrate(robot, meas)
    assert abs(cal.table.rows[2].a - truth.rows[2].a) < 0.02 * MM
    scenario = kinsim.load_scenario(SCENARIOS / "puma_circle.toml")
    plant = kinsim.Robot(truth)
    task = {}
    for label, table in (("nominal", robot.table), ("calibrated", cal.table), ("true", truth)):
        sc = dataclasses.replace(scenario, mechanism=kinsim.Robot(table), plant=plant)
        task[label] = kinsim.run_scenario(sc, logs=None, keep="full")
    assert task["nominal"].max_task > 0.9 * MM
    assert task["calibrated"].max_task - task["true"].max_task < 0.05 * MM
    lagless = dataclasses.replace(scenario.sim, computed_torque=True)
    sc = dataclasses.replace(scenario, mechanism=kinsim.Robot(cal.table), plant=plant, sim=lagless)
    assert kinsim.run_scenario(sc, logs=None, keep="none").max_task < 0.05 * MM
    # Kinematically: the true robot at the calibrated table's commands, against the path.
    run = task["calibrated"].data
    assert run is not None
    assert run.target_path is not None
    drift = np.linalg.norm(plant.fk(run.q_cmd)[:, :3, 3] - run.target_path, axis=1)
    assert drift.max() < 0.05 * MM
