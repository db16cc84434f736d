"""``kinsim.testing``: regression tests against physics in your own test suite (a pytest
plugin, loaded by pytest through kinsim's ``pytest11`` entry point).

Fixtures:

* ``kinsim_robot``: a :class:`kinsim.Robot`; which one: the ``kinsim_robot`` marker
  (``@pytest.mark.kinsim_robot("ur5e")``, a built-in name or a model ``.toml`` path), else
  the ``kinsim_robot`` ini option, else ``puma560``;
* ``kinsim_simulation``: a :class:`kinsim.Simulation` of that robot (MuJoCo).

Assertions (each raises ``AssertionError`` naming every failed check and its worst case,
and returns what it measured when all pass):

* :func:`assert_fk_matches` ``(fk, robot)``: your ``fk(robot, q) -> 4x4`` against kinsim's
  FK and MuJoCo (``kinsim grade fk``);
* :func:`assert_ik_valid` ``(ik, robot)``: your ``ik(robot, target, q_ref) -> q | None``
  (``kinsim grade ik``);
* :func:`assert_tracks` ``(scenario)``: a scenario file runs in physics with the verdict it
  expects, optionally with your IK solving its path.

``fk`` and ``ik`` are callables (called in this process) or ``"module:function"`` names
(called in a child process with a time limit). Importing this module is light: MuJoCo
loads when a fixture or an assertion first needs it.

A callable is called on copies of its arguments: one that changes them in place (a ``q``,
a ``target`` or a ``q_ref``) fails the check, named, whatever its answers; so does one
that ends the process or interrupts the check instead of returning (``sys.exit``,
``os._exit``, ``os.abort``, ``SystemExit``, ``KeyboardInterrupt``: the check stops at the
first such call). A callable that kills its process by other means (a signal, a crash in
C) cannot be caught in it: name it ``"module:function"`` to have it called in a child.
"""

from __future__ import annotations

import copy
import os
import signal
import threading
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from types import FrameType
from typing import TYPE_CHECKING, Any, NoReturn

import pytest

if TYPE_CHECKING:
    from kinsim.ik.robot import Robot
    from kinsim.jobs.grade_report import GradeReport
    from kinsim.physics.harness import Simulation
    from kinsim.scenario.result import ScenarioResult
    from kinsim.scenario.spec import Scenario

DEFAULT_ROBOT = "puma560"
"""The robot of the ``kinsim_robot`` fixture when neither marker nor ini option names one."""

UserCode = Callable[..., Any] | str


def pytest_addoption(parser: pytest.Parser) -> None:
    """The ``kinsim_robot`` ini option."""
    parser.addini("kinsim_robot", "robot of the kinsim_robot fixture", default=DEFAULT_ROBOT)


def pytest_configure(config: pytest.Config) -> None:
    """The ``kinsim_robot`` marker."""
    config.addinivalue_line(
        "markers", "kinsim_robot(name): the robot the kinsim_robot fixture loads"
    )


def _robot(robot: Robot | str | Path) -> Robot:
    from kinsim.ik.robot import load_robot  # kinsim loads when first asked for

    return load_robot(robot) if isinstance(robot, str | Path) else robot


@pytest.fixture
def kinsim_robot(request: pytest.FixtureRequest) -> Robot:
    """The robot under test (see the module)."""
    marker = request.node.get_closest_marker("kinsim_robot")
    name = marker.args[0] if marker and marker.args else request.config.getini("kinsim_robot")
    return _robot(str(name))


@pytest.fixture
def kinsim_simulation(kinsim_robot: Robot) -> Simulation:
    """A MuJoCo simulation of ``kinsim_robot`` (its generated model, default settings)."""
    from kinsim.physics.harness import Simulation  # MuJoCo loads here, not at plugin load

    return Simulation(kinsim_robot)


_ARGUMENTS = {"fk": ("q",), "ik": ("target", "q_ref")}
"""The names of the arguments a checked function gets after the robot, by kind."""


class _Stopped(BaseException):
    """The checked function ended the process or interrupted the check: the check stops
    (a BaseException, so that nothing between the call and :func:`_report` catches it)."""


class _Guard:
    """A user's callable, called on copies of its arguments: what it changes in place, or
    an exit or interrupt instead of a return, becomes a problem (:attr:`problems`)."""

    def __init__(self, function: Callable[..., Any], kind: str) -> None:
        self.function = function
        self.name = getattr(function, "__qualname__", None) or repr(function)
        self.names = _ARGUMENTS[kind]
        self.calls = 0
        self.mutated: dict[str, list[int]] = {}
        self.stopped = ""
        self.interrupted = False  # a real Ctrl-C during the check (not the function's)

    def __call__(self, robot: Any, *args: Any) -> Any:
        self.calls += 1
        given = [_copy(a) for a in args]
        kept = [_copy(a) for a in given]
        with _no_exits(self):
            try:
                value = self.function(robot, *given)
            except (SystemExit, KeyboardInterrupt) as exc:
                if isinstance(exc, KeyboardInterrupt) and self.interrupted:
                    raise
                code = _code(exc) if isinstance(exc, SystemExit) else ""
                self._stop(f"raised {type(exc).__name__}{code}")
        for k, (after, before) in enumerate(zip(given, kept, strict=True)):
            if not _same(after, before):
                name = self.names[k] if k < len(self.names) else f"argument {k + 2}"
                self.mutated.setdefault(name, []).append(self.calls)
        return value

    def _stop(self, what: str) -> NoReturn:
        if not self.stopped:
            self.stopped = (
                f"{self.name} {what} on call {self.calls}: a checked function must return, "
                "not end the process or interrupt the check (the check stopped there)"
            )
        raise _Stopped(self.stopped)

    def problems(self) -> list[str]:
        """One line per problem: an exit or interrupt, each argument changed in place."""
        lines = [self.stopped] if self.stopped else []
        for name, calls in self.mutated.items():
            lines.append(
                f"{self.name} changed its argument {name} in place on {len(calls)} of "
                f"{self.calls} calls (first: call {calls[0]}): a checked function must not "
                "change its inputs"
            )
        return lines


def _copy(value: Any) -> Any:
    import numpy as np  # here: the plugin's import stays light

    if isinstance(value, np.ndarray):
        return value.copy()
    try:
        return copy.deepcopy(value)
    except Exception:  # something that cannot be copied is passed as it is
        return value


def _same(after: Any, before: Any) -> bool:
    import numpy as np

    if isinstance(before, np.ndarray):
        return (
            isinstance(after, np.ndarray)
            and after.shape == before.shape
            and after.dtype == before.dtype
            and after.tobytes() == before.tobytes()
        )
    try:
        return bool(after == before)
    except Exception:  # a comparison that does not give one truth value: not checked
        return True


def _code(exc: SystemExit) -> str:
    return "" if exc.code is None else f"({exc.code!r})"


@contextmanager
def _no_exits(guard: _Guard) -> Iterator[None]:
    """``os._exit`` and ``os.abort`` stop the check instead of the process while the
    guarded function runs."""
    saved = os._exit, os.abort

    def _exit(code: int) -> NoReturn:
        guard._stop(f"called os._exit({code!r})")

    def _abort() -> NoReturn:
        guard._stop("called os.abort()")

    os._exit, os.abort = _exit, _abort  # type: ignore[assignment]
    try:
        yield
    finally:
        os._exit, os.abort = saved


@contextmanager
def _real_interrupts(guard: _Guard) -> Iterator[None]:
    """Ctrl-C during a check still interrupts pytest: the guard tells it from a
    KeyboardInterrupt the function raises itself (main thread only)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    before = signal.getsignal(signal.SIGINT)

    def interrupted(_signum: int, _frame: FrameType | None) -> None:
        guard.interrupted = True
        raise KeyboardInterrupt

    signal.signal(signal.SIGINT, interrupted)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, before)


def _report(kind: str, function: UserCode, robot: Robot, **options: Any) -> GradeReport:
    # Imported here, as every kinsim import of the plugin: loading it must cost a user's
    # pytest session nothing until a fixture or helper is used.
    from kinsim.ik.user_solvers.sandbox import InProcess, Sandbox, UserFunction
    from kinsim.jobs.grade import grade_fk, grade_ik

    run = grade_fk if kind == "fk" else grade_ik
    if isinstance(function, str):
        with Sandbox(UserFunction.parse(function, None, kind), robot.table) as box:
            return run(box, robot, **options)
    guard = _Guard(function, kind)
    try:
        with _real_interrupts(guard):
            report = run(InProcess(guard, robot.table, guard.name), robot, **options)
    except _Stopped:
        raise AssertionError("\n".join(guard.problems())) from None
    problems = guard.problems()
    if problems:
        failed = [line for line in report.lines() if not line.startswith("  PASS")]
        raise AssertionError("\n".join(problems + (failed if not report.passed else [])))
    return report


def _check(report: GradeReport) -> GradeReport:
    if not report.passed:
        failed = [line for line in report.lines() if not line.startswith("  PASS")]
        raise AssertionError("\n".join(failed))
    return report


def assert_fk_matches(
    fk: UserCode,
    robot: Robot | str | Path = DEFAULT_ROBOT,
    *,
    samples: int = 200,
    seed: int = 0,
    tol: float = 1e-9,
) -> GradeReport:
    """``fk(robot, q) -> (4, 4)`` equals kinsim's FK and MuJoCo's within ``tol`` [m, rad]
    at ``samples`` random configurations and the hard cases (``kinsim grade fk``)."""
    return _check(_report("fk", fk, _robot(robot), samples=samples, seed=seed, tol=tol))


def assert_ik_valid(
    ik: UserCode,
    robot: Robot | str | Path = DEFAULT_ROBOT,
    *,
    samples: int = 200,
    seed: int = 0,
    tol: float = 1e-6,
    min_solved: float = 0.99,
) -> GradeReport:
    """``ik(robot, target, q_ref) -> q | None`` passes every check of ``kinsim grade ik``:
    answers within the limits reach their targets within ``tol`` [m, rad] (kinsim's FK and
    MuJoCo's), at least ``min_solved`` of the reachable targets are solved, unreachable
    ones get None, nothing raises or hangs."""
    report = _report(
        "ik", ik, _robot(robot), samples=samples, seed=seed, tol=tol, min_solved=min_solved
    )
    return _check(report)


def assert_tracks(scenario: Scenario | str | Path, *, ik: str | None = None) -> ScenarioResult:
    """The scenario runs in MuJoCo with the verdict it expects (no recording is written).

    Args:
        scenario: A scenario file (or a loaded :class:`kinsim.Scenario`).
        ik: Your IK function as ``"module:function"`` or ``"file.py:function"`` (from the
            current folder), solving the path instead of kinsim's IK.
    """
    # Imported here: MuJoCo and Rerun load when a scenario runs, not at plugin load.
    from kinsim.jobs.run import run_scenario
    from kinsim.scenario.load import load_scenario
    from kinsim.scenario.spec import Scenario
    from kinsim.scenario.tables import with_solver

    sc = scenario if isinstance(scenario, Scenario) else load_scenario(scenario)
    if ik is not None:
        sc = with_solver(sc, ik)
    result = run_scenario(sc, None)
    if not result.ok:
        figures = (
            f"max tracking {result.max_tracking * 1e3:.3f} mm, task {result.max_task * 1e3:.3f} "
            f"mm, consistency {result.max_consistency:.3g} m, {result.ik_failures} IK failures"
        )
        lines = [f"{sc.name}: verdict {result.verdict}, expected {result.expected} ({figures})"]
        raise AssertionError(
            "\n".join(lines + [f"  {r}" for r in (*result.reasons, *result.notes)])
        )
    return result
