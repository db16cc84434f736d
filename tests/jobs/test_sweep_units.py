"""`kinsim sweep` prints in the sweep file's units (issue 23): its dh.* offsets and the
figures in its length_unit and angle_unit, each labelled; scenario fields as the scenario
file has them, saying so; the table and summary.json keep SI and say so."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest
from circle_scenario import puma_circle

from kinsim.cli import main
from kinsim.cli.sweeps import summary_text
from kinsim.jobs.sweep import FIGURES, SweepRun, summarize
from kinsim.jobs.sweep_file import Sweep, load_sweep

BASE = puma_circle(0.4, 0.05, tables="[tolerances]\nsettle = 0.1\n")
GRID = """mode = "grid"
[[parameters]]
field = "path.radius"
values = [0.03, 0.06]
[[parameters]]
field = "dh.joints[2].a"
range = [-1.0, 1.0]
steps = 3
[[parameters]]
field = "dh.joints[1].alpha"
values = [0.5]
"""


def _sweep(folder: Path, angle: str = "deg", length: str = "mm", body: str = GRID) -> Sweep:
    (folder / "base.toml").write_text(BASE)
    path = folder / "s.toml"
    head = f'scenario = "base.toml"\nangle_unit = "{angle}"\nlength_unit = "{length}"\n'
    path.write_text(head + body)
    return load_sweep(path)


def _rows(sweep: Sweep) -> list[dict[str, object]]:
    rows: list[dict[str, object]] = []
    for i, values in enumerate(sweep.variants()):
        row: dict[str, object] = {"variant": i, **values, "verdict": "pass", "ok": True}
        for k, fig in enumerate(FIGURES):
            row[fig] = (i + 1) * (k + 1) * 1e-4  # SI: m, or rad for max_tracking_rot
        rows.append(row)
    return rows


def _run(sweep: Sweep, tmp_path: Path) -> SweepRun:
    return SweepRun(sweep, tmp_path / "out", _rows(sweep), ran=6, resumed=0, seconds=2.0)


def test_the_sweep_keeps_its_files_units(tmp_path: Path) -> None:
    sw = _sweep(tmp_path)
    assert (sw.angle_unit, sw.length_unit) == ("deg", "mm")
    assert sw.scenario_units == ("deg", "m")
    # Offsets are kept in SI (the table's), shown in the file's units.
    assert sw.variants()[0]["dh.joints[2].a"] == pytest.approx(-1e-3)
    assert sw.shown("dh.joints[2].a", -1e-3) == "-1 mm"
    assert sw.shown("dh.joints[1].alpha", math.radians(0.5)) == "0.5 deg"
    assert sw.shown("path.radius", 0.03) == "0.03"


def test_summary_prints_figures_and_offsets_in_mm_and_degrees(tmp_path: Path) -> None:
    sw = _sweep(tmp_path)
    text = summary_text(_run(sw, tmp_path))
    lines = text.splitlines()
    assert "path.radius: in the scenario file's units (length_unit = 'm'" in text
    head = next(line for line in lines if line.split()[:2] == ["figure", "unit"])
    assert head.split() == ["figure", "unit", "min", "max", "worst", "variant"]
    figures = {line.split()[0]: line.split() for line in lines if line.split()[0] in FIGURES}
    assert set(figures) == set(FIGURES)
    # max_task is FIGURES[4]: 5e-4 m per variant index + 1; 6 variants: 0.5 .. 3 mm.
    task = figures["max_task"]
    assert task[1] == "mm"
    assert (float(task[2]), float(task[3])) == pytest.approx((0.5, 3.0))
    # max_tracking_rot is FIGURES[3]: 4e-4 rad .. 2.4e-3 rad, in degrees.
    rot = figures["max_tracking_rot"]
    assert rot[1] == "deg"
    assert float(rot[2]) == pytest.approx(math.degrees(4e-4), rel=1e-3)
    assert float(rot[3]) == pytest.approx(math.degrees(2.4e-3), rel=1e-3)
    # The worst variant is the last: radius 0.06, a offset +1 mm, alpha offset 0.5 deg.
    worst = " ".join(task[4:])
    assert worst == ("#5 (path.radius = 0.06, dh.joints[2].a = 1 mm, dh.joints[1].alpha = 0.5 deg)")
    assert "SI units: m, rad, s" in lines[-2]


def test_a_sweep_file_in_metres_and_radians_prints_in_them(tmp_path: Path) -> None:
    body = GRID.replace("range = [-1.0, 1.0]", "range = [-0.001, 0.001]").replace(
        "values = [0.5]", "values = [0.01]"
    )
    sw = _sweep(tmp_path, "rad", "m", body)
    lines = summary_text(_run(sw, tmp_path)).splitlines()
    task = next(line.split() for line in lines if line.startswith("  max_task"))
    assert task[1] == "m"
    assert (float(task[2]), float(task[3])) == pytest.approx((5e-4, 3e-3))
    assert "dh.joints[2].a = 0.001 m" in " ".join(task)
    assert "dh.joints[1].alpha = 0.01 rad" in " ".join(task)


def test_summary_json_says_its_units(tmp_path: Path) -> None:
    sw = _sweep(tmp_path)
    units = summarize(sw, _rows(sw))["units"]
    assert units["table"]["dh.joints[2].a"] == "m"
    assert units["table"]["dh.joints[1].alpha"] == "rad"
    assert units["table"]["max_task"] == "m"
    assert units["table"]["max_tracking_rot"] == "rad"
    assert units["shown"]["max_task"] == "mm"
    assert units["shown"]["max_tracking_rot"] == "deg"
    assert units["shown"]["dh.joints[2].a"] == "mm"
    assert "scenario file" in units["table"]["path.radius"]


@pytest.mark.slow
def test_kinsim_sweep_prints_its_results_in_mm(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    body = """mode = "grid"
[[parameters]]
field = "dh.joints[2].a"
values = [-1.0, 0.5]
"""
    (tmp_path / "base.toml").write_text(BASE)
    path = tmp_path / "s.toml"
    path.write_text('scenario = "base.toml"\nangle_unit = "deg"\nlength_unit = "mm"\n' + body)
    out = tmp_path / "out"
    main(["sweep", str(path), "--out", str(out), "-j", "1"])
    text = capsys.readouterr().out
    summary = json.loads((out / "summary.json").read_text())
    worst = summary["figures"]["max_task"]  # SI, m
    line = next(x for x in text.splitlines() if x.startswith("  max_task"))
    parts = line.split()
    assert parts[1] == "mm"
    assert float(parts[3]) == pytest.approx(worst["max"] * 1e3, rel=1e-3)
    assert f"dh.joints[2].a = {'-1' if worst['worst_variant'] == 0 else '0.5'} mm" in line
