"""Property-based fuzzing of model and scenario files through the command line.

Random numbers (huge, tiny, NaN, infinite, negative, zero) in random places of real
files, and random edits of their text: kinsim either answers (exit 0 or 1, with finite
figures, and never a pass on a non-finite one) or refuses the file in one line (exit 2);
it never raises.
"""

from __future__ import annotations

import json
import math
import re
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from kinsim.cli import main

pytestmark = pytest.mark.slow  # each example loads a model and may run physics

REPO = Path(__file__).resolve().parents[2]
HOSTILE = [
    "1e308",
    "-1e308",
    "nan",
    "inf",
    "-inf",
    "0",
    "-0.0",
    "1e-320",
    "-1",
    "1e9",
    "3.5",
    "1e300",
    "0.001",
    "170",
    "-170",
]
NUMBER = re.compile(r"(?<![\w.])-?\d+(?:\.\d+)?(?:e[-+]?\d+)?(?![\w.])")

SCENARIOS = {
    "circle": (REPO / "scenarios" / "puma_circle.toml")
    .read_text()
    .replace("duration = 4.0", "duration = 0.5"),
    "line": (REPO / "scenarios" / "planar3r_elbow_down.toml")
    .read_text()
    .replace("duration = 2.0", "duration = 0.5"),
    "fivebar": (REPO / "scenarios" / "fivebar_figure_eight.toml")
    .read_text()
    .replace("duration = 4.0", "duration = 0.5"),
    "joint": (REPO / "scenarios" / "stanford_joint_waypoints.toml")
    .read_text()
    .replace("duration = 3.0", "duration = 0.5"),
}
MODELS = {
    name: (REPO / "models" / name / f"{name}.toml").read_text()
    for name in ("puma560", "planar_rpr", "fivebar")
}


@st.composite
def edited(draw: st.DrawFn, texts: dict[str, str]) -> str:
    """A real file's text with random numbers replaced and a few random edits."""
    text = texts[draw(st.sampled_from(sorted(texts)))]
    spans = [m.span() for m in NUMBER.finditer(text)]
    for _ in range(draw(st.integers(1, 3))):
        if spans and draw(st.booleans()):
            a, b = spans[draw(st.integers(0, len(spans) - 1))]
            text = text[:a] + draw(st.sampled_from(HOSTILE)) + text[b:]
            spans = [m.span() for m in NUMBER.finditer(text)]
        else:
            i = draw(st.integers(0, len(text)))
            j = draw(st.integers(i, min(len(text), i + 6)))
            text = (
                text[:i]
                + draw(st.sampled_from(["", "=", "[", '"', "\n", "x", "-", "9"]))
                + text[j:]
            )
    return text


def _call(argv: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str, str]:
    code = main(argv)
    out, err = capsys.readouterr()
    return code, out, err


def _one_line(err: str) -> None:
    assert err.endswith("\n")
    assert err.count("\n") == 1
    assert "Traceback" not in err


@settings(
    max_examples=40,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture],
)
@given(text=edited(MODELS))
def test_fuzzed_model_files(text: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = tmp_path / "fuzz.toml"
    path.write_text(text)
    code, out, err = _call(["check", str(path), "--samples", "16", "--json"], capsys)
    if code == 2:
        _one_line(err)
        return
    assert code in (0, 1), err
    report = json.loads(out)
    values = [report[k] for k in report["judged"]]
    if report["passed"]:
        assert all(math.isfinite(v) for v in values)
    code, out, err = _call(["fk", str(path), "--q", ",".join(["0"] * 6)], capsys)
    assert code in (0, 2)
    if code == 2:
        _one_line(err)


@settings(
    max_examples=40,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture],
)
@given(text=edited(SCENARIOS))
def test_fuzzed_scenario_files(
    text: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = tmp_path / "fuzz.toml"
    path.write_text(text)
    code, out, err = _call(["run", str(path), "--no-record", "--json"], capsys)
    if code == 2:
        _one_line(err)
        return
    assert code in (0, 1), err
    assert err == "" or "Traceback" not in err
    for result in json.loads(out)["results"]:
        figures = [
            result[k]
            for k in ("max_consistency_m", "max_tracking_mm", "rms_tracking_mm", "max_task_mm")
            if result[k] is not None
        ]
        if result["verdict"] == "pass":
            assert all(math.isfinite(v) for v in figures), result
        if not all(math.isfinite(v) for v in figures):
            assert result["verdict"] == "fail", result
