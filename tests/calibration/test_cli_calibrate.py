"""`kinsim calibrate`: a measurements file to a calibrated model, --plan, --json; every
bad input one line naming the file, the line and what was expected, exit 2, nothing
written."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
import tomllib
from pathlib import Path

import numpy as np
import pytest

import kinsim
from kinsim.calibration.measurements import read_measurements
from kinsim.cli import main
from kinsim.model.modelfile import parse_model

DATA = Path(__file__).parents[1] / "data" / "calibration"
GOOD = DATA / "puma560_positions.csv"


def test_calibrates_and_writes_a_model(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "puma_cal.toml"
    assert main(["calibrate", "puma560", str(GOOD), "-o", str(out), "--name", "puma_cal"]) == 0
    text = capsys.readouterr().out
    assert "before" in text
    assert "after" in text
    assert "sigma" in text
    assert "joint1.d: indistinguishable from base.z" in text
    assert "tool.rx: no effect on what is measured" in text
    assert "condition number" in text
    assert "observability O1" in text
    table = parse_model(tomllib.loads(out.read_text()), out)
    nominal = kinsim.load_robot("puma560")
    assert table.name == "puma_cal"
    assert table.convention is nominal.table.convention
    assert table.joint_names == nominal.joint_names
    meas = read_measurements(GOOD, nominal)
    calibrated = kinsim.Robot(table).fk(meas.q)[:, :3, 3]
    err = np.linalg.norm(calibrated - meas.position, axis=1)
    before = np.linalg.norm(nominal.fk(meas.q)[:, :3, 3] - meas.position, axis=1)
    assert err.max() < 0.25e-3 < before.max()
    # The written model is a robot kinsim loads by path.
    assert kinsim.load_robot(out).dof == 6


def test_json(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["calibrate", "puma560", str(GOOD), "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["measurements"] == 40
    assert doc["model"] is None
    assert doc["after"]["position_rms_mm"] < doc["before"]["position_rms_mm"] / 10
    names = {p["name"]: p for p in doc["parameters"]}
    assert names["joint3.a"]["unit"] == "mm"
    assert names["joint3.a"]["sigma"] > 0
    assert {"name": "tool.rz", "reason": "no effect on what is measured"} in doc["unidentifiable"]


def test_units_of_the_file_are_honoured(tmp_path: Path) -> None:
    """The same measurements in rad and m read to the same numbers."""
    robot = kinsim.load_robot("puma560")
    meas = read_measurements(GOOD, robot)
    lines = ['# angle_unit = "rad", length_unit = "m"']
    for q, p in zip(meas.q, meas.position, strict=True):
        lines.append(",".join(repr(float(v)) for v in [*q, *p]))
    path = tmp_path / "si.csv"
    path.write_text("\n".join(lines) + "\n")
    again = read_measurements(path, robot)
    np.testing.assert_allclose(again.q, meas.q, atol=1e-13)
    np.testing.assert_allclose(again.position, meas.position, atol=1e-15)


BAD = [
    ("wrong_columns.csv", r"line 8: expected 9 columns \(q1\.\.q6, x, y, z\) or 13 .*got 8"),
    ("not_finite.csv", r"line 10: expected finite numbers"),
    ("outside_limits.csv", r"line 6: joint2 reads 60 deg, outside its limits \[-225, 45\] deg"),
    ("too_few.csv", r"expected at least 8 measurements for 21 identifiable parameters"),
    ("one_configuration.csv", r"all 30 measurements are at one configuration"),
    ("no_units.csv", r"line 1: expected a header comment naming the units"),
]


@pytest.mark.parametrize(("name", "pattern"), BAD, ids=[b[0] for b in BAD])
def test_bad_input_is_one_line_exit_2_nothing_written(
    name: str, pattern: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    src = tmp_path / name
    shutil.copy(DATA / name, src)
    out = tmp_path / "model.toml"
    assert (
        main(["calibrate", "puma560", str(src), "-o", str(out), "--rrd", str(tmp_path / "r.rrd")])
        == 2
    )
    err = capsys.readouterr().err
    assert err.count("\n") == 1
    assert "Traceback" not in err
    assert err.startswith(f"kinsim: error: {src}: ")
    import re

    assert re.search(pattern, err), err
    assert sorted(p.name for p in tmp_path.iterdir()) == [name]


def test_bad_header_and_quaternion(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    rows = GOOD.read_text().splitlines()
    bad = tmp_path / "header.csv"
    bad.write_text("\n".join([rows[0], "q1,q2,q3,q4,q5,q6,x,y,w", *rows[3:]]) + "\n")
    assert main(["calibrate", "puma560", str(bad)]) == 2
    assert (
        "line 2: expected numbers or the header q1,q2,q3,q4,q5,q6,x,y,z" in capsys.readouterr().err
    )
    quat = tmp_path / "quat.csv"
    quat.write_text("\n".join([rows[0], *(r + ",1,0,0,0.5" for r in rows[3:])]) + "\n")
    assert main(["calibrate", "puma560", str(quat)]) == 2
    assert "line 2: expected a unit quaternion" in capsys.readouterr().err
    assert main(["calibrate", "puma560", str(tmp_path / "missing.csv")]) == 2
    assert "missing.csv: file not found" in capsys.readouterr().err


def test_usage_mistakes(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["calibrate", "puma560"]) == 2
    assert "give a measurements file" in capsys.readouterr().err
    assert main(["calibrate", "puma560", "--simulate", "10", "--errors", "0.5mmm"]) == 2
    assert "--errors: expected non-negative numbers with units" in capsys.readouterr().err
    assert main(["calibrate", "puma560", "--plan", "3"]) == 2
    assert "expected at least 8 configurations" in capsys.readouterr().err


def test_plan_writes_joint_readings_within_limits_clear_of_collisions(tmp_path: Path) -> None:
    out = tmp_path / "plan.csv"
    assert main(["calibrate", "ur5e", "--plan", "30", "-o", str(out)]) == 0
    text = out.read_text()
    assert text.startswith('# angle_unit = "deg", length_unit = "mm"\n')
    header = [line for line in text.splitlines() if not line.startswith("#")]
    assert header[0] == "q1,q2,q3,q4,q5,q6"
    assert len(header) == 31
    q = np.radians(np.array([[float(v) for v in row.split(",")] for row in header[1:]]))
    robot = kinsim.load_robot("ur5e")
    assert robot.within_limits(q).all()
    world = kinsim.Simulation(robot).world()
    assert world is not None
    assert world.distances(q).min() >= 0.01


def test_a_run_of_the_installed_command_prints_no_traceback(tmp_path: Path) -> None:
    bad = DATA / "outside_limits.csv"
    res = subprocess.run(
        [sys.executable, "-m", "kinsim", "calibrate", "puma560", str(bad)],
        capture_output=True,
        text=True,
        check=False,
    )
    assert res.returncode == 2
    assert res.stdout == ""
    assert res.stderr.count("\n") == 1
    assert "joint2 reads 60 deg" in res.stderr
