"""`kinsim ik`: table, JSON, --all, unreachable exit 1, bad input exit 2."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from kinsim.cli import main
from kinsim.ik.robot import load_robot
from kinsim.model.transforms import matrix_to_rpy


def _pose_arg(robot_name: str, q: np.ndarray) -> str:
    t = load_robot(robot_name).fk(q)
    rpy = matrix_to_rpy(t[:3, :3])
    return ",".join(repr(float(v)) for v in [*t[:3, 3], *rpy])


def test_ik_json_solutions_reproduce_the_pose(capsys: pytest.CaptureFixture[str]) -> None:
    q = np.array([0.2, -0.9, 0.4, 0.3, 0.7, -0.5])
    assert main(["ik", "puma560", "--pose", _pose_arg("puma560", q), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["method"] == "closed-form:spherical_wrist_parallel"
    assert out["reachable"] is True
    assert out["units"]["q"] == ["rad"] * 6
    assert (out["units"]["position_error"], out["units"]["rotation_error"]) == ("m", "rad")
    robot = load_robot("puma560")
    qs = np.array([s["q"] for s in out["solutions"]])
    assert all(s["within_limits"] for s in out["solutions"])
    assert np.abs(qs - q).max(axis=1).min() < 1e-9
    target = np.array(out["target"])
    np.testing.assert_allclose(robot.fk(qs), np.broadcast_to(target, (len(qs), 4, 4)), atol=1e-9)


def test_ik_table_and_all(capsys: pytest.CaptureFixture[str]) -> None:
    q = np.radians([10, -40, 20, 30, 40, 50])
    pose = _pose_arg("puma560", q)
    assert main(["ik", "puma560", "--pose", pose]) == 0
    plain = capsys.readouterr().out
    assert "left/" in plain or "right/" in plain
    assert "OUTSIDE" not in plain
    assert main(["ik", "puma560", "--pose", pose, "--all"]) == 0
    everything = capsys.readouterr().out
    assert len(everything.splitlines()) == 2 + 8
    assert "OUTSIDE" in everything


def test_ik_degrees_and_matrix(capsys: pytest.CaptureFixture[str]) -> None:
    t = load_robot("planar_3r").fk(np.radians([30.0, 45.0, -20.0]))
    assert (
        main(
            [
                "ik",
                "planar_3r",
                "--matrix",
                ",".join(repr(float(v)) for v in t.ravel()),
                "--deg",
                "--json",
            ]
        )
        == 0
    )
    out = json.loads(capsys.readouterr().out)
    qs = np.array([s["q"] for s in out["solutions"]])
    assert np.abs(qs - [30.0, 45.0, -20.0]).max(axis=1).min() < 1e-7


def test_ik_unreachable_exit_1_one_line(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["ik", "puma560", "--pose", "3,0,0,0,0,0"]) == 1
    out = capsys.readouterr().out.strip().splitlines()
    assert len(out) == 1
    assert "unreachable" in out[0]


@pytest.mark.parametrize(
    "argv",
    [
        ["ik", "puma560", "--pose", "1,2,3"],
        ["ik", "puma560", "--matrix", ",".join(["1"] * 16)],
        ["ik", "puma560", "--pose", "0.5,0,0,0,0,0", "--q-ref", "1,2"],
        ["ik", "no_such_robot", "--pose", "0.5,0,0,0,0,0"],
    ],
)
def test_ik_bad_input_exit_2(argv: list[str], capsys: pytest.CaptureFixture[str]) -> None:
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1
    assert err[0].startswith("kinsim: error:")


def test_ik_of_a_general_6r_model_file_lists_all_sixteen(
    capsys: pytest.CaptureFixture[str],
) -> None:
    """A user's model file of a general 6R arm: `kinsim ik` answers with the complete
    method and every one of the pose's 16 solutions, each reproducing the pose."""
    path = str(Path(__file__).resolve().parents[1] / "data" / "models" / "general_6r_sixteen.toml")
    q = np.array([0.148821, -2.433645, 1.946803, -0.689171, -1.87561, -0.131757])
    robot = load_robot(path)
    t = robot.fk(q)
    pose = ",".join(repr(float(v)) for v in [*t[:3, 3], *matrix_to_rpy(t[:3, :3])])
    assert main(["ik", path, "--pose", pose, "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["method"] == "algebraic:general_6r"
    qs = np.array([s["q"] for s in out["solutions"]])
    assert len(qs) == 16
    np.testing.assert_allclose(robot.fk(qs), np.broadcast_to(robot.fk(q), (16, 4, 4)), atol=1e-9)
    assert np.abs(np.remainder(qs - q + np.pi, 2 * np.pi) - np.pi).max(axis=1).min() < 1e-6
