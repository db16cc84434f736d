"""A user's function in a child process: every way it can go wrong is one clear outcome."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from kinsim.errors import ParameterError
from kinsim.ik.robot import load_robot
from kinsim.ik.user_solvers.sandbox import MAX_HANGS, InProcess, Sandbox, UserFunction
from kinsim.ik.user_solvers.user import ik_answers, numbers_of, problem_lines

USER = Path(__file__).resolve().parents[1] / "data" / "user"
PUMA = load_robot("puma560")


def run(spec: str, args: list[tuple[object, ...]], timeout: float = 2.0) -> list:  # type: ignore[type-arg]
    with Sandbox(UserFunction.parse(spec, USER), PUMA.table, timeout) as box:
        return box.call(args)


@pytest.mark.slow
def test_a_good_function_answers_every_call_in_order() -> None:
    rng = np.random.default_rng(0)
    q = PUMA.random_q(150, rng)  # more than one chunk of calls
    out = run("lecture_fk.py:fk", [(x,) for x in q])
    assert [o.status for o in out] == ["ok"] * 150
    got = np.array([o.value for o in out])
    # The student's FK is the lecture's table written out by hand: kinsim's FK is the reference.
    np.testing.assert_allclose(got, PUMA.fk(q), rtol=0, atol=1e-15)
    assert all(o.seconds > 0 for o in out)


@pytest.mark.slow
@pytest.mark.parametrize(
    ("name", "status", "fragment"),
    [
        ("fk_raises", "raised", "ZeroDivisionError: division by zero (mistakes.py line"),
        ("fk_exits", "raised", "SystemExit: 3"),
        ("fk_text", "garbage", "returned str, not numbers"),
    ],
)
def test_raising_exiting_and_garbage_are_outcomes(name: str, status: str, fragment: str) -> None:
    out = run(f"mistakes.py:{name}", [(np.zeros(6),)] * 3)
    assert [o.status for o in out] == [status] * 3
    assert fragment in out[0].detail
    assert "\n" not in out[0].detail


@pytest.mark.slow
def test_wrong_shapes_and_nan_are_garbage() -> None:
    out = run("mistakes.py:fk_3x4", [(np.zeros(6),)]) + run("mistakes.py:fk_nan", [(np.zeros(6),)])
    ans = numbers_of(out, (4, 4))
    assert ans.status == ("garbage", "garbage")
    assert ans.detail == ("returned shape (3, 4), expected (4, 4)", "returned NaN or inf")
    short = ik_answers(run("mistakes.py:ik_wrong_length", [(np.eye(4), np.zeros(6))]), 6)
    assert short.detail == ("returned shape (2,), expected (6,)",)


@pytest.mark.slow
def test_a_hang_is_cut_off_and_the_rest_not_run_after_three() -> None:
    out = run("mistakes.py:fk_hangs", [(np.zeros(6),)] * 5, timeout=0.2)
    assert [o.status for o in out] == ["timeout"] * MAX_HANGS + ["skipped"] * 2
    assert out[0].detail == "did not return within 0.2 s"
    lines = problem_lines("mistakes.py:fk_hangs", ik_answers(out, 6))
    assert lines == [
        "mistakes.py:fk_hangs hung: did not return within 0.2 s on 3 of 5 calls (first: call 1)",
        "mistakes.py:fk_hangs was not run: the function hung or crashed 3 times on 2 of 5 calls "
        "(first: call 4)",
    ]


@pytest.mark.slow
def test_a_crash_of_the_interpreter_is_an_outcome(tmp_path: Path) -> None:
    (tmp_path / "dies.py").write_text("import os\ndef fk(robot, q):\n    os._exit(7)\n")
    with Sandbox(UserFunction.parse("dies.py:fk", tmp_path), PUMA.table) as box:
        out = box.call([(np.zeros(6),)] * 2)
    assert [o.status for o in out] == ["crashed", "crashed"]
    assert out[0].detail == "its process exited with status 7"


@pytest.mark.parametrize(
    ("spec", "fragment"),
    [
        ("broken_import.py:fk", "RuntimeError: this module cannot be imported"),
        ("mistakes.py:no_such_function", "has no 'no_such_function'"),
        ("mistakes.py:NOT_A_FUNCTION", "is a int, not a function"),
        ("no_such_module_anywhere:fk", "ModuleNotFoundError"),
    ],
)
def test_a_function_that_does_not_load_is_one_line(spec: str, fragment: str) -> None:
    with pytest.raises(ParameterError, match="cannot load the function") as info:
        run(spec, [])
    assert fragment in str(info.value)
    assert "\n" not in str(info.value)


@pytest.mark.parametrize(
    ("spec", "fragment"),
    [
        ("fk", "expected module:function"),
        ("mistakes.py:", "expected module:function"),
        (":fk", "expected module:function"),
        ("mistakes.py:1fk", "expected module:function"),
        ("missing.py:fk", "no such Python file"),
        ("a-b:fk", "is not a module name"),
        ("/dev/null/x.py:fk", "no such Python file"),
    ],
)
def test_bad_names_are_refused(spec: str, fragment: str) -> None:
    with pytest.raises(ParameterError, match=fragment):
        UserFunction.parse(spec, USER)


@pytest.mark.slow
def test_a_module_name_is_imported_from_the_base_folder() -> None:
    out = run("lecture_fk:fk", [(np.zeros(6),)])
    assert out[0].status == "ok"


def test_in_process_calls_catch_what_the_function_raises() -> None:
    calls = InProcess(lambda robot, q: robot.fk(q) if q[0] > 0 else math.sqrt(-1.0), PUMA.table)
    out = calls.call([(np.ones(6),), (-np.ones(6),)])
    assert [o.status for o in out] == ["ok", "raised"]
    assert out[1].detail.startswith("ValueError: math domain error")


def test_the_time_limit_is_bounded() -> None:
    with pytest.raises(ParameterError, match="--timeout"):
        Sandbox(UserFunction.parse("lecture_fk.py:fk", USER), PUMA.table, timeout=0.0)


def test_a_module_that_hangs_as_it_is_imported_is_cut_off(tmp_path: Path) -> None:
    (tmp_path / "slow.py").write_text("while True:\n    pass\n")
    box = Sandbox(UserFunction.parse("slow.py:fk", tmp_path), PUMA.table, import_timeout=0.5)
    with pytest.raises(ParameterError, match=r"importing it took over 0\.5 s"):
        box.start()
    assert box._proc is None  # the child was ended


def test_the_first_call_may_warm_up_later_calls_may_not(tmp_path: Path) -> None:
    # The first call sets itself up (3x the per-call limit): a warm-up, not a hang; the
    # same delay on a later call is a hang.
    (tmp_path / "lazy.py").write_text(
        "import time\nCALLS = []\ndef fk(robot, q):\n"
        "    CALLS.append(1)\n"
        "    if len(CALLS) in (1, 3):\n        time.sleep(0.9)\n"
        "    return robot.fk(q)\n"
    )
    with Sandbox(UserFunction.parse("lazy.py:fk", tmp_path), PUMA.table, timeout=0.3) as box:
        out = box.call([(np.zeros(6),)] * 3)
    assert [o.status for o in out] == ["ok", "ok", "timeout"]
    assert out[0].seconds >= 0.9
    assert out[2].detail == "did not return within 0.3 s"


def test_kinsims_kernels_are_loaded_before_the_first_timed_call() -> None:
    # A user's IK that calls robot.ik: loading kinsim's compiled kernels (seconds, from the
    # cache) happens before "ready", not inside the user's first timed call.
    target = PUMA.fk(np.array([0.1, -0.4, 0.3, 0.2, 0.5, -0.1]))
    out = run("mistakes.py:ik_kinsim", [(target, np.zeros(6))] * 2)
    assert [o.status for o in out] == ["ok", "ok"]
    assert out[0].seconds < 0.5, out[0].seconds
