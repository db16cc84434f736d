"""The consistency check: analytic FK/Jacobian/twist against MuJoCo, and `kinsim check`."""

from __future__ import annotations

import json

import numpy as np
import pytest

from kinsim import compare
from kinsim.cli import main
from kinsim.dh import builtin_robot_names
from kinsim.robot import load_robot

ROBOTS = builtin_robot_names()


@pytest.mark.parametrize("name", ROBOTS)
def test_builtin_robots_consistent_over_10000_samples(name: str) -> None:
    result = compare.consistency(load_robot(name), samples=10_000, seed=1)
    assert result.samples == 10_000
    assert result.position_error <= 1e-9
    assert result.rotation_error <= 1e-9
    assert result.jacobian_error <= 1e-9
    assert result.twist_error <= 1e-9
    assert result.passed


def test_mujoco_twist_is_independent_of_the_jacobian() -> None:
    # MuJoCo's site velocity sensor against a finite difference of MuJoCo's own poses.
    robot = load_robot("stanford")
    rng = np.random.default_rng(9)
    q = robot.random_q(50, rng)
    qd = rng.uniform(-1, 1, q.shape)
    h = 1e-6
    poses, _, twist = compare.mujoco_kinematics(robot, q, qd)
    ahead, _, _ = compare.mujoco_kinematics(robot, q + h * qd, qd)
    v_fd = (ahead[:, -1, :3, 3] - poses[:, -1, :3, 3]) / h
    assert np.abs(v_fd - twist[:, :3]).max() <= 1e-5


def test_cli_check_text_and_json(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["check", "planar_rpr", "--samples", "500"]) == 0
    out = capsys.readouterr().out
    assert "max position error [m]" in out
    assert "PASS" in out
    assert main(["check", "puma560", "--samples", "300", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["passed"] is True
    assert data["samples"] == 300
    assert data["position_error"] <= 1e-9
    assert data["tolerance"] == 1e-9


def test_cli_check_fails_with_exit_1(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    real = compare.consistency
    monkeypatch.setattr(
        compare, "consistency", lambda robot, samples, seed: _failing(real(robot, samples, seed))
    )
    assert main(["check", "planar_3r", "--samples", "100"]) == 1
    assert "FAIL" in capsys.readouterr().out


def _failing(r: compare.CheckResult) -> compare.CheckResult:
    from dataclasses import replace

    return replace(r, position_error=1e-6)


def test_cli_check_bad_input(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["check", "puma560", "--samples", "0"]) == 2
    assert "--samples" in capsys.readouterr().err
    assert main(["check", "no_such_robot"]) == 2
    assert "no_such_robot" in capsys.readouterr().err
