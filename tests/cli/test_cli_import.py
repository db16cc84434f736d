"""``kinsim import`` and ``kinsim export`` on the command line: what they print, where they
write (``--models``, else ``./models`` of the current folder), and that the result is then
found by its name like any other robot."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from kinsim.cli import main
from kinsim.ik.robot import load_robot
from kinsim.model.catalog import MODELS_ENV, models_root
from kinsim.model.transforms import pose_error

URDF = Path(__file__).resolve().parents[1] / "data" / "urdf"


@pytest.mark.slow
def test_import_prints_the_table_and_its_certificate(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(tmp_path)
    monkeypatch.delenv(MODELS_ENV, raising=False)
    assert main(["import", str(URDF / "ur5_robot.urdf"), "--tip", "tool0"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert out[0] == ("ur5: ur5_robot.urdf (URDF), world -> tool0: 6 joints RRRRRR, modified DH")
    assert out[2].split() == [
        "shoulder_pan_joint",
        "R",
        "0.000000",
        "0.000000",
        "0.089159",
        "0.000000",
    ]
    assert "certificate: 10000 random configurations" in out[8]
    assert out[11].strip().startswith("verdict (<= 1e-09): PASS")
    assert out[-1] == "  wrote models/ur5/ur5.toml, models/ur5/ur5.xml, models/ur5/scene.xml"
    assert (tmp_path / "models" / "ur5" / "ur5.toml").is_file()
    assert not (models_root() / "ur5").exists()  # never into kinsim's own models
    # In ./models it is found by name: check and ik take it like a built-in robot.
    assert main(["check", "ur5", "--samples", "2000"]) == 0
    assert main(["build", "--check"]) == 0
    capsys.readouterr()
    assert main(["import", str(URDF / "ur5_robot.urdf"), "--tip", "tool0"]) == 2
    assert "--force" in capsys.readouterr().err
    assert main(["import", str(URDF / "ur5_robot.urdf"), "--tip", "tool0", "--force"]) == 0


def test_import_json_and_the_standard_convention(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    argv = ["import", str(URDF / "xarm7.urdf"), "--name", "xarm", "--models", str(tmp_path)]
    assert main([*argv, "--convention", "standard", "--json", "--samples", "20000"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["robot"] == "xarm"
    assert out["convention"] == "standard"
    assert out["tip"] == "link_eef"
    assert out["certificate"]["samples"] == 20_000
    assert [j["file_joint"] for j in out["joints"]] == [f"joint{k}" for k in range(1, 8)]
    modified = tmp_path / "m"
    assert (
        main(["import", str(URDF / "xarm7.urdf"), "--name", "xarm", "--models", str(modified)]) == 0
    )
    capsys.readouterr()
    a = load_robot(tmp_path / "xarm" / "xarm.toml")
    b = load_robot(modified / "xarm" / "xarm.toml")
    q = a.random_q(500, np.random.default_rng(1))
    err = pose_error(a.fk(q), b.fk(q))
    assert err.position.max() <= 1e-14
    assert err.rotation.max() <= 1e-14


def test_export_writes_a_urdf_that_imports_back(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["export", "stanford", "--urdf", "-o", str(tmp_path)]) == 0
    out = capsys.readouterr().out.splitlines()
    assert out[0] == "stanford: URDF, 6 joints RRPRRR"
    assert out[-1] == f"  wrote {tmp_path / 'stanford.urdf'}"
    assert main(["export", "stanford", "--urdf", "-o", str(tmp_path / "s.urdf"), "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["certificate"]["passed"] is True
    assert data["urdf"] == str(tmp_path / "s.urdf")
    argv = [
        "import",
        str(tmp_path / "s.urdf"),
        "--tip",
        "stanford_tool",
        "--models",
        str(tmp_path / "models"),
        "--json",
    ]
    assert main(argv) == 0
    back = json.loads(capsys.readouterr().out)
    assert back["joint_types"] == "RRPRRR"
    assert back["certificate"]["position_error_m"] <= 1e-12
