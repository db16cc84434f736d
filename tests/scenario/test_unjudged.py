"""Nothing judged" is never a pass: a user's IK function that fails targets kinsim's own
IK reaches, or a path none of whose samples was reached, fails the run whatever the
scenario expects (:func:`kinsim.scenario.verdict.decide`)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest

from kinsim.ik.robot import Robot, load_robot
from kinsim.ik.user_solvers.sandbox import Outcome, UserFunction
from kinsim.ik.user_solvers.sandbox_worker import to_numbers
from kinsim.ik.user_solvers.user import SolverCheck, UserIK, check_solver
from kinsim.model.mechanism import Task
from kinsim.model.transforms import FloatArray
from kinsim.scenario.spec import Tolerances
from kinsim.scenario.verdict import Findings, Measured, Tally, decide, judge

T: FloatArray = np.arange(201) * 1e-2


class Box:
    """An in-process stand-in for :class:`kinsim.ik.user_solvers.sandbox.Sandbox`: each call
    gives what
    ``answer(k, target, q_ref)`` returns (or raises), read as the child reads it."""

    def __init__(self, answer: Any) -> None:
        self.answer, self.k = answer, 0

    def __enter__(self) -> Box:
        return self

    def __exit__(self, *exc: object) -> None:
        pass

    def call(self, args: list[tuple[FloatArray, FloatArray]]) -> list[Outcome]:
        out = []
        for target, q_ref in args:
            try:
                value = self.answer(self.k, target, q_ref)
            except Exception as exc:
                out.append(Outcome("raised", detail=type(exc).__name__))
            else:
                status, numbers, detail = to_numbers(value)
                out.append(Outcome(status, numbers, 0.0, detail))
            self.k += 1
        return out


class InProcessIK(UserIK):
    """A :class:`UserIK` whose function is ``answer``, called in this process."""

    def __init__(self, robot: Robot, answer: Any) -> None:
        function = UserFunction("answers.py:ik", "", None, "ik", ())
        super().__init__(robot.table, robot.source, function)
        self.answer = answer

    def _sandbox(self) -> Box:  # type: ignore[override]
        return Box(self.answer)


def path_of(robot: Robot, n: int, outside: np.ndarray, seed: int = 0) -> tuple[FloatArray, ...]:
    """``n`` targets: FK of random configurations within the limits (reachable by
    construction), except where ``outside``, moved 10 m away (beyond any reach of the
    robot: the sum of its link lengths, offsets and tool is under 2 m)."""
    rows = robot.table.rows
    tool = float(
        np.linalg.norm(robot.table.tool.translation) + np.linalg.norm(robot.table.base.translation)
    )
    assert sum(abs(r.a) + abs(r.d) for r in rows) + tool < 2.0
    q = robot.random_q(n, np.random.default_rng(seed))
    targets = np.array(robot.fk(q))
    targets[outside, 0, 3] += 10.0
    return q, targets


@pytest.fixture(scope="module")
def puma() -> Robot:
    return load_robot("puma560")


@pytest.mark.parametrize(
    ("unreachable", "reached", "missed", "want"),
    [
        (0, 201, 0, "pass"),
        (3, 198, 0, "unreachable"),
        (3, 198, 1, "fail"),  # the user's solver failed a target kinsim reaches
        (201, 0, 0, "fail"),  # no sample reached: nothing of the path was judged
        (201, 0, 201, "fail"),
    ],
)
def test_decide_never_calls_a_silent_solver_the_workspace(
    unreachable: int, reached: int, missed: int, want: str
) -> None:
    assert decide((), (), (), (), unreachable, reached=reached, missed=missed) == want


def test_a_solver_answering_none_misses_every_target_kinsim_reaches(puma: Robot) -> None:
    outside = np.zeros(40, bool)
    outside[25:] = True
    _, targets = path_of(puma, 40, outside)
    mech = InProcessIK(puma, lambda k, t, r: None)
    sol = mech.solve_path(targets, puma.home_config())
    check = check_solver(mech, targets, sol, T[:40])
    assert check.silent
    assert (check.samples, check.answered, check.missed) == (40, 0, 25)
    assert check.first_missed == T[0]
    np.testing.assert_array_equal(check.missed_mask, ~outside)


def test_a_solver_failing_only_outside_the_workspace_misses_nothing(puma: Robot) -> None:
    outside = np.zeros(40, bool)
    outside[::3] = True
    q, targets = path_of(puma, 40, outside)
    mech = InProcessIK(puma, lambda k, t, r: None if outside[k] else q[k])
    sol = mech.solve_path(targets, puma.home_config())
    check = check_solver(mech, targets, sol, T[:40])
    assert not check.silent
    assert (check.answered, check.missed) == (int((~outside).sum()), 0)
    assert math.isnan(check.first_missed)


def test_an_answer_outside_the_limits_is_a_miss_where_kinsim_has_one_inside(puma: Robot) -> None:
    outside = np.zeros(10, bool)
    q, targets = path_of(puma, 10, outside)
    mech = InProcessIK(puma, lambda k, t, r: q[k] + 4 * np.pi * (k == 7))
    sol = mech.solve_path(targets, puma.home_config())
    check = check_solver(mech, targets, sol, T[:10])
    assert (check.answered, check.missed, check.first_missed) == (9, 1, T[7])


def _measured() -> Measured:
    n = len(T)
    zero = np.zeros(n)
    return Measured(zero, zero, zero, zero, T >= 0.2, T >= 0.2, zero)


def _verdict(unreachable: np.ndarray, solver: SolverCheck | None, expect: str) -> Any:
    tally = Tally()
    tally.add(_measured(), unreachable, T)
    return judge(tally, Tolerances(), expect, (), Findings(solver=solver), task=Task.POSE)


@pytest.mark.parametrize("expect", ["pass", "unreachable"])
def test_a_silent_solver_fails_the_run_in_one_line_naming_it(expect: str) -> None:
    every = np.ones(len(T), bool)
    check = SolverCheck("answers.py:ik", len(T), 0, 150)
    v = _verdict(every, check, expect)
    assert v.verdict == "fail"
    assert v.reasons[0].startswith("IK by answers.py:ik answered none of its 201 targets")
    assert "kinsim's own IK reaches 150 of them" in v.reasons[0]
    assert all("\n" not in r for r in v.reasons)


def test_a_solver_missing_reachable_targets_fails_an_expected_unreachable_run() -> None:
    unreachable = T >= 1.5
    check = SolverCheck("answers.py:ik", len(T), 150, 2, 1.5)
    v = _verdict(unreachable, check, "unreachable")
    assert v.verdict == "fail"
    assert v.reasons == (
        "IK by answers.py:ik failed 2 of 201 targets that kinsim's own IK reaches within the "
        "joint limits (first at t = 1.5 s): a failure of the solver, not the workspace",
    )


def test_an_expected_unreachable_run_kinsim_confirms_is_unreachable() -> None:
    unreachable = T >= 1.5
    v = _verdict(unreachable, SolverCheck("answers.py:ik", len(T), 150, 0), "unreachable")
    assert (v.verdict, v.reasons) == ("unreachable", ())
    assert _verdict(unreachable, None, "unreachable").verdict == "unreachable"


@pytest.mark.parametrize("expect", ["pass", "unreachable"])
def test_a_path_none_of_whose_samples_was_reached_fails(expect: str) -> None:
    v = _verdict(np.ones(len(T), bool), None, expect)
    assert v.verdict == "fail"
    assert v.reasons[0] == (
        "every one of the 201 samples was unreachable: nothing of the path was judged"
    )
