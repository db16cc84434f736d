"""No false pass (issue 25), case by case: a user's IK function that hands back anything
(:mod:`corpus_verdict`) meets a run's expectation only where the truth of the targets and
the documented contract say it may; a run whose function never answers fails in one line
naming it, end to end (MuJoCo, the sandbox's child), for the built-in scenarios the issue
names, a ``self_motion`` run and a sweep; an export certificate refuses a sample count
that says nothing."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from corpus_verdict import (
    ANSWERS,
    CERTIFICATE_SAMPLES,
    INSIDE,
    RUNS,
    SELF_MOTION,
    SHAPES,
    SOLVERS,
    Answer,
    FuzzedIK,
    cases,
    expected_ok,
    path_of,
    run_text,
)
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from kinsim.cli import main
from kinsim.errors import ParameterError
from kinsim.ik.robot import Robot, load_robot
from kinsim.ik.user_solvers.user import check_solver
from kinsim.model.bounds import MIN_JUDGED_SAMPLES
from kinsim.model.mechanism import Task
from kinsim.model.transforms import pose_error
from kinsim.scenario.follow import follow
from kinsim.scenario.spec import Tolerances
from kinsim.scenario.verdict import Findings, Measured, Tally, Verdict, judge

REPO = Path(__file__).resolve().parents[2]
DT = 0.01
CASES = cases()


@pytest.fixture(scope="module")
def puma() -> Robot:
    return load_robot("puma560")


def judged(robot: Robot, answer: Answer, outside: np.ndarray, expect: str) -> tuple[Verdict, bool]:
    """The verdict of a path solved by ``answer`` (planned, followed and judged as a run
    is, with a servo that follows its commands exactly), and whether it may meet
    ``expect`` (:func:`corpus_verdict.expected_ok`)."""
    q, targets = path_of(robot, outside)
    mech = FuzzedIK(robot, answer, q)
    home = robot.home_config()
    time = np.arange(len(outside)) * DT
    sol = mech.solve_path(targets, home)
    check = check_solver(mech, targets, sol, time)
    config, unreachable, _, events = follow(time, sol.q, sol.valid, sol.labels, home)
    task = np.where(unreachable, np.nan, pose_error(robot.fk(config), targets).position)
    zero = np.zeros(len(time))
    every = np.ones(len(time), bool)
    measured = Measured(zero, zero, zero, task, every, ~unreachable, zero)
    tally = Tally()
    tally.add(measured, unreachable, time)
    found = Findings(solver=check)
    verdict = judge(tally, Tolerances(), expect, tuple(events), found, task=Task.POSE)
    return verdict, expected_ok(robot, expect, outside, targets, mech.box.values)


def test_corpus_size() -> None:
    assert len(CASES) >= 100
    assert len({c[0] for c in CASES}) == len(CASES), "case ids are unique"


@pytest.mark.parametrize(("case", "answer", "shape"), CASES, ids=[c[0] for c in CASES])
def test_an_answer_meets_the_expectation_only_where_the_truth_allows(
    puma: Robot, case: str, answer: str, shape: str
) -> None:
    # The verdict's name does not depend on the expectation (only a reason does): one run
    # of the path answers for both.
    for expect in ("unreachable", "pass"):
        verdict, may = judged(puma, ANSWERS[answer], SHAPES[shape], expect)
        assert (verdict.verdict == expect) == may, (expect, verdict.verdict, verdict.reasons)
        assert all("\n" not in r for r in verdict.reasons)
        if verdict.verdict == "fail":
            assert verdict.reasons, "a failed run says why"


_EXCEPTIONS = st.sampled_from([ValueError, ZeroDivisionError, SystemExit, KeyboardInterrupt])
_ARRAYS = hnp.arrays(
    dtype=st.sampled_from([np.float64, np.float32, np.int64, np.bool_, np.complex128]),
    shape=hnp.array_shapes(min_dims=0, max_dims=2, min_side=0, max_side=8),
    elements={"allow_nan": True, "allow_infinity": True} | {},
)
_RECIPES = st.one_of(
    st.just(("none",)),
    st.just(("right",)),
    st.tuples(st.just("noise"), st.floats(-1.0, 1.0)),
    st.tuples(st.just("turns"), st.integers(-3, 3)),
    st.tuples(st.just("raise"), _EXCEPTIONS),
    st.tuples(st.just("value"), _ARRAYS),
    st.tuples(st.just("list"), st.lists(st.floats(allow_nan=True), max_size=8)),
)


def _cooked(recipes: list[tuple[Any, ...]]) -> Answer:
    def answer(k: int, t: Any, r: Any, q: Any) -> Any:
        kind, *arg = recipes[k]
        if kind == "none":
            return None
        if kind == "right":
            return q
        if kind == "noise":
            return q + arg[0]
        if kind == "turns":
            return q + 2 * np.pi * arg[0]
        if kind == "raise":
            raise arg[0]()
        return arg[0]

    return answer


@settings(max_examples=120, deadline=None, database=None)
@given(
    st.integers(MIN_JUDGED_SAMPLES, 16).flatmap(
        lambda n: st.tuples(
            st.lists(_RECIPES, min_size=n, max_size=n),
            st.lists(st.booleans(), min_size=n, max_size=n),
        )
    ),
    st.sampled_from(["unreachable", "pass"]),
)
def test_fuzzed_answers_never_pass_where_the_truth_does_not_allow(
    puma: Robot, drawn: tuple[list[tuple[Any, ...]], list[bool]], expect: str
) -> None:
    recipes, outside = drawn
    verdict, may = judged(puma, _cooked(recipes), np.array(outside), expect)
    assert (verdict.verdict == expect) == may, (verdict.verdict, verdict.reasons)


def run_json(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, dict[str, Any]]:
    code = main(["run", *argv, "--no-record", "--json"])
    out, err = capsys.readouterr()
    assert err == "", err
    return code, json.loads(out)["results"][0]


@pytest.mark.slow
@pytest.mark.parametrize(
    ("case", "answer", "end", "expect", "timeout", "code", "fragment"),
    RUNS,
    ids=[r[0] for r in RUNS],
)
def test_a_run_whose_solver_never_answers_fails_naming_it(
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
    case: str,
    answer: str,
    end: str,
    expect: str,
    timeout: float,
    code: int,
    fragment: str,
) -> None:
    path = tmp_path / "hostile.toml"
    path.write_text(run_text(answer, end, expect, timeout, str(SOLVERS)))
    got, result = run_json(capsys, str(path))
    assert got == code, result["reasons"]
    if not code:
        assert result["verdict"] == expect == "unreachable"
        assert result["reasons"] == []
        return
    assert result["verdict"] == "fail"
    first = result["reasons"][0]
    assert first.startswith(f"IK by {SOLVERS}:{answer} "), first
    assert fragment in first
    if end == INSIDE:
        assert result["workspace"] == [], "nothing was outside the workspace"


@pytest.mark.slow
@pytest.mark.parametrize("name", ["puma_leaves_workspace", "planar_rpr_stroke"])
def test_the_built_in_expected_unreachable_runs_fail_under_a_silent_solver(
    capsys: pytest.CaptureFixture[str], name: str
) -> None:
    scenario = REPO / "scenarios" / f"{name}.toml"
    code, result = run_json(capsys, str(scenario), "--ik", f"{SOLVERS}:ik_none")
    assert code == 1
    assert result["verdict"] == "fail"
    assert result["reasons"][0].startswith(f"IK by {SOLVERS}:ik_none answered none of its ")


@pytest.mark.slow
def test_a_self_motion_run_with_every_sample_unreachable_fails(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = tmp_path / "far.toml"
    path.write_text(SELF_MOTION)
    code, result = run_json(capsys, str(path))
    assert code == 1
    assert result["verdict"] == "fail"
    n = result["steps"]
    assert result["ik_failures"] == n
    assert result["reasons"][0] == (
        f"every one of the {n} samples was unreachable: nothing of the path was judged"
    )


@pytest.mark.slow
def test_a_sweep_variant_whose_solver_never_answered_is_not_ok(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    (tmp_path / "base.toml").write_text(
        run_text("ik_none", "0.95, 0.35", "unreachable", 1.0, str(SOLVERS))
    )
    (tmp_path / "s.toml").write_text(
        'scenario = "base.toml"\nangle_unit = "deg"\nlength_unit = "m"\nmode = "grid"\n'
        '[[parameters]]\nfield = "sim.bandwidth"\nvalues = [40, 60]\n'
    )
    out = tmp_path / "out"
    code = main(["sweep", str(tmp_path / "s.toml"), "--out", str(out), "-j", "1"])
    capsys.readouterr()
    assert code == 1
    rows = (out / "variants.csv").read_text().splitlines()
    assert len(rows) == 3
    header = rows[0].split(",")
    for row in rows[1:]:
        cells = dict(zip(header, row.split(","), strict=False))
        assert cells["verdict"] == "fail"
        assert cells["ok"] in ("False", "false", "0")


@pytest.mark.parametrize("samples", CERTIFICATE_SAMPLES, ids=repr)
def test_an_export_certificate_refuses_a_sample_count_that_says_nothing(samples: Any) -> None:
    from kinsim.physics.certificate import Certificate, check_samples

    with pytest.raises(ParameterError, match=r"expected an integer in \[10000, 10000000\]") as e:
        check_samples(samples)
    assert e.value.field == "--samples"
    if isinstance(samples, int) and not math.isnan(float(samples)):
        assert not Certificate(max(samples, 0), 0.0, 0.0).passed or samples >= 10_000


@pytest.mark.parametrize("samples", ["0", "1", "9999", "10000001", "ten"])
def test_export_refuses_the_sample_count_in_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], samples: str
) -> None:
    target = tmp_path / "puma.urdf"
    assert main(["export", "puma560", "--urdf", "--samples", samples, "-o", str(target)]) == 2
    out, err = capsys.readouterr()
    assert out == ""
    (line,) = err.strip().splitlines()
    assert "argument --samples: expected an integer" in line
    assert not target.exists()


def test_the_python_export_refuses_one_sample(puma: Robot) -> None:
    from kinsim.physics.urdf_export import export_urdf

    for samples in (0, 1):
        with pytest.raises(ParameterError, match="configurations of a certificate"):
            export_urdf(puma, samples)
