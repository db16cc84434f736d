"""`kinsim ik` of a redundant arm (the 7-joint Panda): the one answer nearest --q-ref
(default home), one line saying it is redundant, --list for every solution found,
columns labelled with their units (issue 23)."""

from __future__ import annotations

import json

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from kinsim.cli import main
from kinsim.ik.robot import load_robot

SEED = 2323


def _pose_arg(t: np.ndarray) -> str:
    rpy = Rotation.from_matrix(t[:3, :3]).as_euler("xyz")  # fixed-axis X-Y-Z, as --pose
    return ",".join(repr(float(v)) for v in [*t[:3, 3], *rpy])


def _fk_gap(robot, q: np.ndarray, target: np.ndarray) -> float:  # type: ignore[no-untyped-def]
    return float(np.abs(robot.fk(q) - target).max())


def test_redundant_arm_prints_one_answer_nearest_home(capsys: pytest.CaptureFixture[str]) -> None:
    robot = load_robot("panda")
    q0 = robot.random_q(1, np.random.default_rng(SEED))[0]
    target = robot.fk(q0)
    pose = _pose_arg(target)
    assert main(["ik", "panda", "--pose", pose]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert len(lines) == 4  # summary, redundancy, header, the answer
    assert "redundant (7 joints, 6 pose numbers)" in lines[1]
    assert "nearest to home" in lines[1]
    assert "--list" in lines[1]
    head = lines[2].split()
    assert head[0] == "branch"
    for k in range(1, 8):
        assert f"joint{k}" in head
    assert "[rad]" in head
    assert "[m]" in head
    assert main(["ik", "panda", "--pose", pose, "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["redundant"] is True
    assert len(out["solutions"]) == 1
    answer = np.array(out["solutions"][0]["q"])
    assert _fk_gap(robot, answer, np.array(out["target"])) <= 1e-9
    assert robot.within_limits(answer)
    home = robot.home_config()
    np.testing.assert_array_equal(out["q_ref"], home)
    assert out["solutions"][0]["distance_to_q_ref"] == pytest.approx(
        float(np.linalg.norm(answer - home)), rel=1e-12
    )
    # --list: every solution found, nearest to home first, each verified by FK.
    assert main(["ik", "panda", "--pose", pose, "--list", "--json"]) == 0
    listed = json.loads(capsys.readouterr().out)
    qs = np.array([s["q"] for s in listed["solutions"]])
    assert len(qs) == listed["found"] == out["found"] > 1
    dist = np.linalg.norm(qs - home, axis=1)
    assert np.all(np.diff(dist) >= 0)
    np.testing.assert_array_equal(qs[0], answer)
    for q in qs:
        assert _fk_gap(robot, q, np.array(out["target"])) <= 1e-9
    assert main(["ik", "panda", "--pose", pose, "--list"]) == 0
    assert len(capsys.readouterr().out.splitlines()) == 3 + len(qs)


def test_redundant_answer_from_a_solving_q_ref_is_that_configuration(
    capsys: pytest.CaptureFixture[str],
) -> None:
    robot = load_robot("panda")
    rng = np.random.default_rng(SEED + 1)
    for q0 in robot.random_q(8, rng):
        target = robot.fk(q0)
        ref = ",".join(repr(float(v)) for v in q0)
        assert main(["ik", "panda", "--pose", _pose_arg(target), "--q-ref", ref, "--json"]) == 0
        out = json.loads(capsys.readouterr().out)
        answer = np.array(out["solutions"][0]["q"])
        # The pose from its printed angles differs from fk(q0) by ~1e-16: the answer is q0.
        assert np.abs(answer - q0).max() <= 1e-6
    assert main(["ik", "panda", "--pose", _pose_arg(target), "--q-ref", ref]) == 0
    assert "nearest to --q-ref" in capsys.readouterr().out


def test_degrees_label_the_columns_and_the_distance_stays_si(
    capsys: pytest.CaptureFixture[str],
) -> None:
    robot = load_robot("panda")
    q0 = robot.random_q(1, np.random.default_rng(SEED + 2))[0]
    t = robot.fk(q0)
    rpy = np.degrees(Rotation.from_matrix(t[:3, :3]).as_euler("xyz"))
    pose = ",".join(repr(float(v)) for v in [*t[:3, 3], *rpy])
    ref = ",".join(repr(float(v)) for v in np.degrees(q0))
    assert main(["ik", "panda", "--pose", pose, "--deg", "--q-ref", ref]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert "joint1 [deg]" in lines[2]
    assert "|q-q_ref| [rad,m]" in lines[2]
    values = lines[3].split()
    np.testing.assert_allclose([float(v) for v in values[1:8]], np.degrees(q0), atol=1e-4)
    assert float(values[-1]) <= 1e-6


def test_a_six_joint_arm_is_not_called_redundant(capsys: pytest.CaptureFixture[str]) -> None:
    robot = load_robot("puma560")
    pose = _pose_arg(robot.fk(np.radians([10, -40, 20, 30, 40, 50])))
    assert main(["ik", "puma560", "--pose", pose]) == 0
    out = capsys.readouterr().out
    assert "redundant" not in out
    assert "joint6 [rad]" in out
    assert main(["ik", "puma560", "--pose", pose, "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["redundant"] is False


def test_unreachable_redundant_target_is_one_line_exit_1(
    capsys: pytest.CaptureFixture[str],
) -> None:
    assert main(["ik", "panda", "--pose", "3,0,0,0,0,0"]) == 1
    out = capsys.readouterr().out.strip().splitlines()
    assert len(out) == 1
    assert "unreachable" in out[0]


def test_bad_q_ref_is_one_line_exit_2(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["ik", "panda", "--pose", "0.4,0,0.5,3.14,0,0", "--q-ref", "1,2"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1
    assert "--q-ref" in err[0]
