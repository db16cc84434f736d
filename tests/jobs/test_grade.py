"""``kinsim grade``: a student's FK (the lecture's table written out by hand, no kinsim
code) passes; each classic mistake fails the checks it should and is named; functions
that raise, hang or return garbage are graded, not crashed on."""

from __future__ import annotations

import importlib.util
import json
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

from kinsim.cli import main
from kinsim.ik.robot import load_robot
from kinsim.ik.user_solvers.sandbox import InProcess
from kinsim.jobs.grade import grade_fk, grade_ik

USER = Path(__file__).resolve().parents[1] / "data" / "user"


def mistake(name: str) -> Callable[..., object]:
    """A function of ``tests/data/user/mistakes.py``, imported here."""
    spec = importlib.util.spec_from_file_location("mistakes", USER / "mistakes.py")
    assert spec is not None
    assert spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return getattr(module, name)  # type: ignore[no-any-return]


def graded(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, dict]:  # type: ignore[type-arg]
    code = main(["grade", *argv, "--json"])
    out, err = capsys.readouterr()
    assert err == ""
    return code, json.loads(out)


def checks(report: dict) -> dict[str, bool]:  # type: ignore[type-arg]
    return {c["name"].split(" (")[0]: c["passed"] for c in report["checks"]}


@pytest.mark.slow
def test_the_lectures_fk_passes_every_check(capsys: pytest.CaptureFixture[str]) -> None:
    code, report = graded(capsys, "fk", str(USER / "lecture_fk.py:fk"), "--robot", "puma560")
    assert code == 0
    assert report["passed"] is True
    assert all(checks(report).values())
    assert len(report["checks"]) == 7
    assert report["calls"] == 1000 + 14 + 64 + 100
    assert report["speed_us"]["median"] > 0
    names = " ".join(c["name"] for c in report["checks"])
    for words in ("kinsim FK", "MuJoCo", "joint limits", "singular", "degrees", "rigid"):
        assert words in names


@pytest.mark.slow
def test_text_report_lists_each_check(capsys: pytest.CaptureFixture[str]) -> None:
    spec = str(USER / "lecture_fk.py:fk_degrees")
    assert main(["grade", "fk", spec, "--robot", "puma560", "--samples", "50"]) == 1
    out = capsys.readouterr().out.splitlines()
    assert out[0].startswith(f"kinsim grade fk {spec} --robot puma560: 178 calls")
    assert sum(line.startswith("  FAIL") for line in out) == 5
    assert sum(line.startswith("  PASS") for line in out) == 2
    worst = [line for line in out if line.startswith("        worst:")]
    assert len(worst) == 5
    assert "reads the joint values as degrees" in worst[0]
    assert out[-1] == "verdict: FAIL (5 of 7 checks)"


@pytest.mark.slow
def test_a_forgotten_tool_transform_is_named(capsys: pytest.CaptureFixture[str]) -> None:
    code, report = graded(
        capsys,
        "fk",
        str(USER / "mistakes.py:fk_without_tool"),
        "--robot",
        "panda",
        "--samples",
        "50",
    )
    assert code == 1
    first = report["checks"][0]
    assert not first["passed"]
    assert first["worst"]["hint"] == "it leaves out the tool transform ([tool] of the model)"
    assert first["worst"]["error_m"] == pytest.approx(0.107, abs=1e-12)


@pytest.mark.slow
@pytest.mark.parametrize(
    ("name", "problem"),
    [
        ("fk_raises", "raised ZeroDivisionError: division by zero (mistakes.py line"),
        ("fk_text", "returned garbage: returned str, not numbers"),
        ("fk_nan", "returned garbage: returned NaN or inf"),
        ("fk_hangs", "hung: did not return within 0.2 s on 3 of"),
    ],
)
def test_bad_functions_fail_every_check_with_one_clear_line(
    capsys: pytest.CaptureFixture[str], name: str, problem: str
) -> None:
    spec = str(USER / f"mistakes.py:{name}")
    # 0.2 s cuts the hang short; the others answer at once and get 10 s: a loaded machine
    # can hold a process off the CPU for a fifth of a second, which is no hang of theirs.
    limit = "0.2" if name == "fk_hangs" else "10"
    code, report = graded(
        capsys, "fk", spec, "--robot", "puma560", "--samples", "20", "--timeout", limit
    )
    assert code == 1
    assert not any(checks(report).values())
    assert problem in report["problems"][0]
    assert "Traceback" not in json.dumps(report)


@pytest.mark.slow
def test_kinsims_own_ik_passes_and_the_hard_cases_are_there(
    capsys: pytest.CaptureFixture[str],
) -> None:
    code, report = graded(
        capsys,
        "ik",
        str(USER / "mistakes.py:ik_kinsim"),
        "--robot",
        "puma560",
        "--samples",
        "200",
    )
    assert code == 0, [c for c in report["checks"] if not c["passed"]]
    assert len(report["checks"]) == 10
    names = " ".join(c["name"] for c in report["checks"])
    for words in (
        "reachable",
        "kinsim FK",
        "MuJoCo",
        "limits",
        "singular",
        "outside",
        "degrees",
        "branch flips",
        "no errors",
    ):
        assert words in names


@pytest.mark.parametrize(
    ("name", "failing", "hint"),
    [
        (
            "ik_degrees",
            {"every answer against kinsim FK", "answers within the joint limits"},
            "its answers are in degrees",
        ),
        (
            "ik_always_zero",
            {"every answer against kinsim FK", "targets outside the workspace: None"},
            "",
        ),
        ("ik_wrapped_out", {"answers within the joint limits"}, ""),
    ],
)
def test_ik_mistakes_fail_their_checks(name: str, failing: set[str], hint: str) -> None:
    robot = load_robot("puma560")
    report = grade_ik(InProcess(mistake(name), robot.table, name), robot, samples=50)
    failed = {c.name.split(" (")[0] for c in report.checks if not c.passed}
    assert failing <= failed
    if hint:
        worst = next(c.worst for c in report.checks if c.name == "every answer against kinsim FK")
        assert worst is not None
        assert worst["hint"].startswith(hint)


def test_an_in_process_fk_grades_like_the_sandboxed_one() -> None:
    robot = load_robot("stanford")
    report = grade_fk(InProcess(lambda r, q: robot.fk(q), robot.table), robot, samples=100)
    assert report.passed
    bad = grade_fk(
        InProcess(lambda r, q: robot.fk(np.asarray(q) * 1.01), robot.table), robot, samples=100
    )
    assert not bad.passed


@pytest.mark.parametrize(
    ("argv", "fragment"),
    [
        (["fk", "nowhere.py:fk", "--robot", "puma560"], "no such Python file"),
        (
            ["fk", str(USER / "broken_import.py") + ":fk", "--robot", "puma560"],
            "cannot load the function: RuntimeError",
        ),
        (
            ["ik", str(USER / "mistakes.py") + ":NOT_A_FUNCTION", "--robot", "puma560"],
            "not a function",
        ),
        (["fk", str(USER / "lecture_fk.py") + ":fk", "--robot", "fivebar"], "kind"),
        (
            ["fk", str(USER / "lecture_fk.py") + ":fk", "--robot", "puma560", "--min-solved", "1"],
            "--min-solved",
        ),
    ],
)
def test_usage_mistakes_are_one_line_exit_2(
    capsys: pytest.CaptureFixture[str], argv: list[str], fragment: str
) -> None:
    assert main(["grade", *argv]) == 2
    out, err = capsys.readouterr()
    assert out == ""
    assert err.count("\n") == 1
    assert fragment in err
