"""`kinsim workspace`: the printed summary, --json, the files it writes."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

from kinsim.cli import main


def test_text_summary_of_the_planar_arm(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["workspace", "planar_3r", "--samples", "200000", "--voxel", "0.02"]) == 0
    out = capsys.readouterr().out
    assert out.startswith("planar_3r: workspace map by joint-space sampling, 200,000 samples")
    assert "reachable area" in out
    assert "max reach               : 1.1000 m" in out
    assert "IK branches (closed-form:planar_3r, 2)" in out
    assert "section z = 0 m" in out


def test_json_summary_and_files(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    png, rrd = tmp_path / "puma.png", tmp_path / "puma.rrd"
    argv = ["workspace", "puma560", "--samples", "100000", "--voxel", "0.1", "--json"]
    assert main([*argv, "--png", str(png), "--rrd", str(rrd), "--plane", "z=0.2"]) == 0
    s = json.loads(capsys.readouterr().out)
    assert s["robot"] == "puma560"
    assert s["dimension"] == 3
    assert s["samples"] == 100_000
    assert s["volume_m3"] == pytest.approx(s["reachable_voxels"] * 0.1**3)
    assert s["max_reach_m"] <= 0.8731
    assert set(s["branch_fractions"]) >= {"1", "2", "4", "8"}
    assert s["section"]["plane"] == "z = 0.2 m"
    assert s["png"] == str(png)
    assert png.read_bytes()[:4] == b"\x89PNG"
    assert rrd.stat().st_size > 1000


def test_orientation_in_degrees_and_dexterity(capsys: pytest.CaptureFixture[str]) -> None:
    base = ["workspace", "planar_3r", "--samples", "100000", "--voxel", "0.04", "--json"]
    assert main([*base, "--orientation", "0,0,30", "--deg"]) == 0
    given = json.loads(capsys.readouterr().out)["oriented"]
    assert given["mode"] == "given"
    assert given["orientations"] == 1
    assert set(given["branch_fractions"]) == {"1", "2"}
    assert main([*base, "--orientations", "12"]) == 0
    dex = json.loads(capsys.readouterr().out)["oriented"]
    assert dex["mode"] == "dexterous"
    assert 0.0 < dex["fraction_of_reachable"] < 0.5
    assert math.isclose(dex["area_m2"], dex["voxels"] * 0.04**2)


def test_linkages(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["workspace", "fivebar", "--voxel", "0.01", "--json"]) == 0
    s = json.loads(capsys.readouterr().out)
    assert s["method"] == "IK at every voxel centre"
    assert s["branch_labels"] == ["+/+", "+/-", "-/+", "-/-"]
    assert main(["workspace", "doggy", "--voxel", "0.02", "--orientation", "0"]) == 0
    out = capsys.readouterr().out
    assert "reachable with the given orientation" in out


@pytest.mark.slow
def test_run_reports_the_crossing_and_overlays_the_section(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from kinsim.recording.read import read_recording

    scenario = Path(__file__).resolve().parents[2] / "scenarios" / "planar_rpr_stroke.toml"
    assert main(["run", str(scenario), "--workspace", "--logs", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "planar_rpr_stroke: workspace map of planar_rpr" in out
    assert "leaves the workspace at t = " in out
    rec = read_recording(tmp_path / "planar_rpr_stroke.rrd")
    assert "world/workspace/section" in rec.entities
