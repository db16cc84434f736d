"""The consistency check: analytic FK/Jacobian/twist against MuJoCo, and `kinsim check`."""

from __future__ import annotations

import json

import numpy as np
import pytest

from kinsim.cli import main
from kinsim.ik.robot import load_robot
from kinsim.model.catalog import builtin_robot_names
from kinsim.physics import check as checks
from kinsim.physics.rig import CheckResult
from kinsim.physics.rig_serial import mujoco_kinematics

ROBOTS = builtin_robot_names()


@pytest.mark.parametrize("name", ROBOTS)
def test_builtin_robots_consistent_over_10000_samples(name: str) -> None:
    result = checks.check(load_robot(name), samples=10_000, seed=1)
    assert result.samples == 10_000
    figures = result.figures
    assert figures["position_error"] <= 1e-9
    assert figures["rotation_error"] <= 1e-9
    assert figures["jacobian_error"] <= 1e-9
    assert figures["twist_error"] <= 1e-9
    assert set(result.judged) == set(figures)
    assert result.passed


def test_mujoco_twist_is_independent_of_the_jacobian() -> None:
    # MuJoCo's site velocity sensor against a finite difference of MuJoCo's own poses.
    robot = load_robot("stanford")
    rng = np.random.default_rng(9)
    q = robot.random_q(50, rng)
    qd = rng.uniform(-1, 1, q.shape)
    h = 1e-6
    poses, _, twist = mujoco_kinematics(robot, q, qd)
    ahead, _, _ = mujoco_kinematics(robot, q + h * qd, qd)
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
    # Every figure carries its unit (from the label the text output prints).
    assert data["units"]["position_error"] == "m"
    assert data["units"]["rotation_error"] == "rad"
    assert set(data["units"]) == {*data["judged"], "seconds"}


def test_cli_check_fails_with_exit_1(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    import kinsim.cli.models as cli_models

    real = checks.check
    monkeypatch.setattr(
        cli_models, "check", lambda mech, samples, seed: _failing(real(mech, samples, seed))
    )
    assert main(["check", "planar_3r", "--samples", "100"]) == 1
    assert "FAIL" in capsys.readouterr().out


def _failing(r: CheckResult) -> CheckResult:
    from dataclasses import replace

    return replace(r, figures={**r.figures, "position_error": 1e-6})


@pytest.mark.parametrize("bad", [float("nan"), float("inf")])
def test_a_non_finite_figure_never_passes(bad: float) -> None:
    from dataclasses import replace

    ok = checks.check(load_robot("planar_3r"), samples=50, seed=0)
    assert ok.passed
    assert not replace(ok, figures={**ok.figures, "twist_error": bad}).passed
    assert not replace(ok, judged=()).passed


def test_cli_check_bad_input(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["check", "puma560", "--samples", "0"]) == 2
    assert "--samples" in capsys.readouterr().err
    assert main(["check", "no_such_robot"]) == 2
    assert "no_such_robot" in capsys.readouterr().err
