"""Property-based fuzzing of ``kinsim import``: random hostile numbers (huge, tiny, NaN,
infinite, negative, zero) and random edits in real URDF and MJCF files. kinsim either
imports (exit 0, a finite certificate within 1e-9, three files written), refuses the
table its certificate fails (exit 1, nothing written), or refuses the file in one line
(exit 2); it never raises."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from test_fuzz_cli import edited

from kinsim.cli import main

pytestmark = pytest.mark.slow  # each example compiles a file with MuJoCo

REPO = Path(__file__).resolve().parents[2]
URDF = REPO / "tests" / "data" / "urdf"
SOURCES = {
    "ur5": (URDF / "ur5_robot.urdf").read_text(),
    "so100": (URDF / "so100.urdf").read_text(),
    "puma": (REPO / "models" / "puma560" / "puma560.xml").read_text(),
}
TIPS = {"ur5": "tool0", "so100": "gripper", "puma": "tool"}


@settings(
    max_examples=60,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture],
)
@given(text=edited(SOURCES))
def test_fuzzed_descriptions(text: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    source = (
        next(k for k, v in SOURCES.items() if v[:200] == text[:200])
        if any(v[:200] == text[:200] for v in SOURCES.values())
        else "puma"
    )
    path = tmp_path / ("fuzz.xml" if source == "puma" else "fuzz.urdf")
    path.write_text(text)
    models = tmp_path / "models"
    argv = [
        "import",
        str(path),
        "--tip",
        TIPS[source],
        "--name",
        "fuzz",
        "--models",
        str(models),
        "--force",
        "--json",
    ]
    before = sorted(models.rglob("*")) if models.exists() else []
    code = main(argv)
    out, err = capsys.readouterr()
    if code == 2:
        assert out == ""
        assert err.endswith("\n")
        assert err.count("\n") == 1
        assert "Traceback" not in err
        assert (sorted(models.rglob("*")) if models.exists() else []) == before
        return
    assert code in (0, 1), err
    report = json.loads(out)
    cert = report["certificate"]
    figures = (cert["position_error_m"], cert["rotation_error_rad"])
    if code == 0:
        assert cert["passed"] is True
        assert all(v is not None and math.isfinite(v) and v <= 1e-9 for v in figures)
        assert len(report["written"]) == 3
    else:
        assert cert["passed"] is False
        assert report["written"] == []
