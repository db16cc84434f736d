"""Identification against hand-built perturbed tables (kinsim's own FK of a table made by
dataclasses.replace, independent of the calibration's parameterisation), noise-free and
noisy, position-only and with orientation; what cannot be identified is named."""

from __future__ import annotations

import math

import numpy as np
import pytest

import kinsim
from kinsim.calibration import calibrate
from kinsim.calibration.identify import measurements_of
from kinsim.calibration.kinematics import poses
from kinsim.calibration.parameters import ParameterSpace
from kinsim.calibration.simulate import true_robot
from kinsim.errors import MeasurementError
from kinsim.model.transforms import matrix_to_quat
from tests.calibration.helpers import perturbed, tool_points

MM, DEG = 1e-3, math.pi / 180.0


ROBOTS = ["puma560", "ur5e", "stanford", "panda"]


@pytest.mark.parametrize("name", ROBOTS)
def test_noise_free_poses_give_the_true_robot(name: str) -> None:
    """Every parameter of a hand-perturbed table errs and full poses are measured: with
    Hayati's beta the model reproduces them exactly; the written DH table (beta dropped,
    refitted) reproduces the true tool everywhere, also where it never measured."""
    robot = kinsim.load_robot(name)
    rng = np.random.default_rng(11)
    truth = perturbed(robot.table, rng, 0.5 * MM, 0.1 * DEG)
    q = robot.random_q(60, rng)
    pose = kinsim.Robot(truth).fk(q)
    cal = calibrate(robot, measurements_of(q, pose[:, :3, 3], matrix_to_quat(pose[:, :3, :3])))
    assert cal.before.position_rms > 0.5 * MM
    assert cal.after_hayati.position_max < 1e-12
    assert cal.after_hayati.rotation_max < 1e-12
    # A DH table cannot hold the tiny beta that a moved common normal becomes: < 1 um.
    assert cal.after.position_max < 1e-6
    qv = robot.random_q(500, rng)
    true_v, cal_v = kinsim.Robot(truth).fk(qv), kinsim.Robot(cal.table).fk(qv)
    assert np.abs(cal_v[:, :3, 3] - true_v[:, :3, 3]).max() < 2e-6
    assert kinsim.pose_error(cal_v, true_v).rotation.max() < 1e-6
    assert cal.table.name == f"{name}_calibrated"
    assert cal.table.joint_names == robot.joint_names
    assert cal.table.convention is robot.table.convention


@pytest.mark.parametrize("name", ROBOTS)
def test_noise_free_positions_give_the_true_robot(name: str) -> None:
    """Position-only: a truth with errors in every identifiable parameter comes back
    exactly (validated by kinsim's FK at configurations never measured)."""
    robot = kinsim.load_robot(name)
    rng = np.random.default_rng(12)
    truth = true_robot(robot, 0.5 * MM, 0.1 * DEG, rng).table
    q = robot.random_q(60, rng)
    cal = calibrate(robot, measurements_of(q, tool_points(truth, q)))
    assert cal.after.position_max < 1e-11
    qv = robot.random_q(500, rng)
    assert np.abs(tool_points(cal.table, qv) - tool_points(truth, qv)).max() < 1e-11


@pytest.mark.parametrize("name", ROBOTS)
def test_position_only_with_every_parameter_wrong(name: str) -> None:
    """Position-only with errors in every parameter (the tool's orientation too): those
    that only move the tool to second order (a PUMA's wrist offsets, the twist that
    d3 stands for at first order) leave a few micrometres (measured: 11 um on the PUMA,
    under 3 um on the others); bounded here at 20 um."""
    robot = kinsim.load_robot(name)
    rng = np.random.default_rng(11)
    truth = perturbed(robot.table, rng, 0.5 * MM, 0.1 * DEG)
    q = robot.random_q(60, rng)
    cal = calibrate(robot, measurements_of(q, tool_points(truth, q)))
    assert cal.before.position_max > 1.0 * MM
    assert cal.after.position_max < 0.02 * MM


def test_standard_table_parallel_offset_is_named_without_hayati() -> None:
    """UR5e (standard DH) with plain DH parameters: the pure offset of the parallel axes
    2, 3, 4 (d2, d3, d4 slide the common normals along them) is found by the rank test."""
    robot = kinsim.load_robot("ur5e")
    rng = np.random.default_rng(5)
    q = robot.random_q(80, rng)
    cal = calibrate(robot, measurements_of(q, tool_points(robot.table, q)), hayati=False)
    reasons = {u.name: u.reason for u in cal.unidentifiable}
    assert reasons["joint3.d"] == "indistinguishable from joint2.d"
    assert reasons["joint4.d"] == "indistinguishable from joint2.d"
    assert not cal.held


def test_named_unidentifiables_position_only() -> None:
    robot = kinsim.load_robot("puma560")
    rng = np.random.default_rng(6)
    q = robot.random_q(80, rng)
    cal = calibrate(robot, measurements_of(q, tool_points(robot.table, q)))
    reasons = {u.name: u.reason for u in cal.unidentifiable}
    assert reasons["joint1.d"] == "indistinguishable from base.z"
    for k in ("rx", "ry", "rz"):  # tool orientation with position-only data
        assert reasons[f"tool.{k}"] == "no effect on what is measured"
    assert [h.name for h in cal.held] == ["joint2.d"]
    assert "joint3.beta" in [e.name for e in cal.estimates]
    assert 1.0 < cal.condition < 1e4
    assert cal.observability > 0.0


def test_orientation_makes_the_tool_rotation_identifiable() -> None:
    robot = kinsim.load_robot("ur5e")
    rng = np.random.default_rng(7)
    q = robot.random_q(50, rng)
    pose = robot.fk(q)
    cal = calibrate(robot, measurements_of(q, pose[:, :3, 3], matrix_to_quat(pose[:, :3, :3])))
    names = {e.name for e in cal.estimates}
    assert {"tool.rx", "tool.ry"} <= names


def hayati_truth(robot: kinsim.Robot, beta: float, rng: np.random.Generator) -> np.ndarray:
    """Changes of a PUMA whose axis 3 is tilted by ``beta`` about the normal's
    perpendicular (no DH table has it), with small errors elsewhere."""
    space = ParameterSpace(robot.table)
    x = np.zeros(space.size)
    for k, p in enumerate(space.parameters):
        x[k] = rng.normal(0, 0.3 * MM if p.kind.value == "length" else 0.05 * DEG)
    x[space.index("joint", 2, "beta")] = beta
    return x


def test_hayati_recovers_a_tilt_dh_cannot_express() -> None:
    """A PUMA whose axes 2 and 3 are not parallel the DH way (a tilt about y): with
    Hayati's beta the residual falls to the noise and beta is found within 3 sigma;
    with plain DH the ill-conditioned d cannot express it."""
    robot = kinsim.load_robot("puma560")
    rng = np.random.default_rng(8)
    space = ParameterSpace(robot.table)
    beta = 0.05 * DEG
    x = hayati_truth(robot, beta, rng)
    q = robot.random_q(120, rng)
    noise = 0.02 * MM
    p = poses(space, x, q)[:, :3, 3] + rng.normal(0, noise, (len(q), 3))
    meas = measurements_of(q, p)
    cal = calibrate(robot, meas)
    est = cal.estimate("joint3.beta")
    assert abs(est.value - beta) < 3 * est.sigma
    assert est.sigma < 0.01 * DEG
    assert cal.after_hayati.position_rms < 2.5 * noise
    plain = calibrate(robot, meas, hayati=False)
    assert plain.after.position_rms > 2.0 * cal.after_hayati.position_rms


@pytest.mark.slow
def test_standard_deviations_are_honest() -> None:
    """Over seeded noisy repeats, the spread of each estimate matches its reported sigma
    (ratio within 0.6 .. 1.6 for every parameter)."""
    robot = kinsim.load_robot("ur5e")
    rng = np.random.default_rng(9)
    truth = perturbed(robot.table, rng, 0.5 * MM, 0.1 * DEG)
    q = robot.random_q(100, rng)
    clean = tool_points(truth, q)
    values, sigmas = [], []
    for _ in range(40):
        cal = calibrate(robot, measurements_of(q, clean + rng.normal(0, 0.05 * MM, clean.shape)))
        values.append([e.value for e in cal.estimates])
        sigmas.append([e.sigma for e in cal.estimates])
    ratio = np.std(values, axis=0) / np.mean(sigmas, axis=0)
    assert np.all((ratio > 0.6) & (ratio < 1.6)), ratio


def test_too_few_measurements_and_one_configuration_are_refused() -> None:
    robot = kinsim.load_robot("puma560")
    q = robot.random_q(5, np.random.default_rng(1))
    with pytest.raises(MeasurementError, match=r"expected at least 8 measurements for 21"):
        calibrate(robot, measurements_of(q, tool_points(robot.table, q)))
    one = np.tile(q[:1], (30, 1))
    with pytest.raises(MeasurementError, match="all 30 measurements are at one configuration"):
        calibrate(robot, measurements_of(one, tool_points(robot.table, one)))
