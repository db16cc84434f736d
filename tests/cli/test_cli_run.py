"""``kinsim run NAME`` takes a built-in scenario's name as ``kinsim fk`` takes a robot's."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from kinsim.cli import main

ROOT = Path(__file__).resolve().parents[2]


def _run(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, str, str]:
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_a_builtin_name_runs_its_file(capsys: pytest.CaptureFixture[str]) -> None:
    code, by_name, _ = _run(capsys, "run", "planar3r_elbow_up", "--no-record", "--json")
    assert code == 0
    path = str(ROOT / "scenarios" / "planar3r_elbow_up.toml")
    code, by_path, _ = _run(capsys, "run", path, "--no-record", "--json")
    assert code == 0
    a, b = json.loads(by_name)["results"], json.loads(by_path)["results"]
    assert [r["scenario"] for r in a] == ["planar3r_elbow_up"]
    keep = ("steps", "verdict", "max_tracking_mm", "max_task_mm", "start_branch")
    assert [{k: r[k] for k in keep} for r in a] == [{k: r[k] for k in keep} for r in b]


def test_an_unknown_name_is_one_line_naming_the_choices(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    code, out, err = _run(capsys, "run", "no_such_scenario", "--logs", str(tmp_path))
    assert code == 2
    assert out == ""
    assert len(err.strip().splitlines()) == 1
    assert "no_such_scenario: expected a scenario .toml file or a built-in" in err
    assert "puma_circle" in err
    assert not any(tmp_path.iterdir())
