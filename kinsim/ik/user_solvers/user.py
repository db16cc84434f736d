"""Bring your own IK: a serial robot whose paths a user's function solves.

:class:`UserIK` is a :class:`~kinsim.ik.robot.Robot` (the same table, FK, Jacobian and
MuJoCo model) whose :meth:`~UserIK.solve_path` asks the user's function
(:mod:`kinsim.ik.user_solvers.sandbox`) for each target of a path in turn, passing the previous
answer as the reference configuration. An answer counts when it is ``dof`` finite
numbers within the joint limits (:data:`LIMIT_SLACK`); anything else (None, an exception,
a hang, garbage, a configuration outside the limits) is a failure of that sample, which
the run treats like an unreachable one. The run reports, as notes: calls, failures by
kind, limit violations, branch flips (a joint moving more than
:data:`~kinsim.ik.track.JUMP` between samples), the largest FK error of the answers
against their targets, and the time per call.

A path is asked of the function whole, at its first piece (:class:`UserPath`, the run's
path solver of a :class:`UserIK`), and handed out piece by piece.

A failed sample is not taken at the function's word: :func:`check_solver` asks kinsim's
own solver (the closed form, the complete 6R elimination or numeric IK of the same table,
:func:`kinsim_reaches`) whether the target has a solution within the limits. One that has
is a failure of the function, not of the workspace (:class:`SolverCheck`, which the
verdict reads).

:func:`ik_answers` and :func:`problem_lines` judge outcomes; the grader uses them too.
"""

from __future__ import annotations

import math
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from kinsim.errors import ParameterError
from kinsim.ik.robot import Robot
from kinsim.ik.solve import solve_batch
from kinsim.ik.track import JUMP
from kinsim.ik.user_solvers.sandbox import CALL_TIMEOUT, Outcome, Sandbox, UserFunction
from kinsim.model.bounds import MAX_JOINT_VALUE
from kinsim.model.dh import DHTable
from kinsim.model.mechanism import PathSolutions, PathSolver, WholePath
from kinsim.model.transforms import FloatArray, pose_error

LIMIT_SLACK = 1e-9
"""An answer may lie this far outside a joint limit [rad or m] (round-off)."""

_WORDS = {
    "none": "returned None",
    "raised": "raised",
    "garbage": "returned garbage",
    "timeout": "hung",
    "crashed": "crashed",
    "skipped": "was not run",
}


@dataclass(frozen=True)
class Answers:
    """Validated answers of a batch of calls.

    Attributes:
        q: ``(N, dof)`` the answers (0.0 where there is none).
        status: ``N`` statuses: those of :class:`~kinsim.ik.user_solvers.sandbox.Outcome`, with a
            wrong shape or a non-finite number turned into ``"garbage"``.
        detail: ``N`` lines saying what went wrong (``""`` for ``"ok"``).
        seconds: ``(N,)`` time of each call [s].
    """

    q: FloatArray
    status: tuple[str, ...]
    detail: tuple[str, ...]
    seconds: FloatArray

    @property
    def ok(self) -> np.ndarray:
        """``(N,)`` bool: the call returned ``dof`` finite numbers."""
        return np.array([s == "ok" for s in self.status], dtype=bool)


def numbers_of(outcomes: list[Outcome], shape: tuple[int, ...]) -> Answers:
    """Answers of the expected ``shape`` (one ``(N, *shape)`` array); others are garbage."""
    n = len(outcomes)
    q = np.zeros((n, *shape))
    status, detail = [], []
    for k, o in enumerate(outcomes):
        s, d = o.status, o.detail
        if s == "ok":
            assert o.value is not None
            if o.value.shape != shape:
                s, d = "garbage", f"returned shape {o.value.shape}, expected {shape}"
            elif not np.all(np.isfinite(o.value)):
                s, d = "garbage", "returned NaN or inf"
            else:
                q[k] = o.value
        status.append(s)
        detail.append(d)
    seconds = np.array([o.seconds for o in outcomes], dtype=float)
    return Answers(q, tuple(status), tuple(detail), seconds)


def ik_answers(outcomes: list[Outcome], dof: int) -> Answers:
    """IK answers: ``dof`` finite numbers each (see :func:`numbers_of`), within
    ``MAX_JOINT_VALUE``: a joint value kinsim's FK refuses is garbage, not a wrong answer."""
    answers = numbers_of(outcomes, (dof,))
    beyond = np.abs(answers.q).max(axis=1, initial=0.0) > MAX_JOINT_VALUE
    if not beyond.any():
        return answers
    status, detail = list(answers.status), list(answers.detail)
    for k in np.flatnonzero(beyond):
        big = float(answers.q[k, np.argmax(np.abs(answers.q[k]))])
        status[k] = "garbage"
        detail[k] = f"returned {big:g}, beyond +-{MAX_JOINT_VALUE:g} (MAX_JOINT_VALUE)"
    q = np.where(beyond[:, None], 0.0, answers.q)
    return Answers(q, tuple(status), tuple(detail), answers.seconds)


def problem_lines(name: str, answers: Answers, where: list[str] | None = None) -> list[str]:
    """One line per kind of failure: how often, and the first occurrence."""
    lines = []
    counts = Counter(s for s in answers.status if s not in ("ok", "none"))
    for status, count in counts.items():
        k = answers.status.index(status)
        at = f" (first at {where[k]})" if where else f" (first: call {k + 1})"
        detail = answers.detail[k]
        sep = " " if status == "raised" else ": "
        lines.append(
            f"{name} {_WORDS[status]}{sep + detail if detail else ''} on {count} of "
            f"{len(answers.status)} calls{at}"
        )
    return lines


def within(robot: Robot, q: FloatArray) -> np.ndarray:
    """``(N,)`` bool: inside the joint limits, with :data:`LIMIT_SLACK`."""
    return robot.within_limits(q, tol=LIMIT_SLACK)


class UserIK(Robot):
    """A robot whose paths a user's IK function solves (see the module).

    Args:
        table: The robot's table.
        source: Its model file.
        function: The user's function.
        field: Where the function was named (``ik.solver`` or ``--ik``), for messages.
        timeout: Time limit of one call [s].
    """

    def __init__(
        self,
        table: DHTable,
        source: Path | None,
        function: UserFunction,
        field: str = "ik.solver",
        timeout: float = CALL_TIMEOUT,
    ) -> None:
        super().__init__(table, source)
        self.function = function
        self.field = field
        self.timeout = timeout

    @classmethod
    def wrap(
        cls, robot: Robot, function: UserFunction, field: str, timeout: float = CALL_TIMEOUT
    ) -> UserIK:
        """``robot`` solved by ``function``."""
        return cls(robot.table, robot.source, function, field, timeout)

    @property
    def branch_labels(self) -> tuple[str, ...]:
        """None: the function gives one answer per target."""
        return ()

    @property
    def model_text(self) -> str | None:
        """None: the user's function is more than the model (nothing caches on it)."""
        return None

    def _sandbox(self) -> Sandbox:
        """The function's child process, started; a problem names :attr:`field`."""
        box = Sandbox(self.function, self.table, self.timeout)
        try:
            box.start()
        except ParameterError as exc:
            raise ParameterError(self.field, f"{self.function.spec}: {exc.reason}") from None
        return box

    def preflight(self) -> None:
        """Import the function once before any run (raises its one-line problem)."""
        self._sandbox().close()

    def solve_path(self, targets: FloatArray, ref: FloatArray) -> PathSolutions:
        """The function's answer to each target, the previous answer its reference."""
        n = targets.shape[0]
        outcomes: list[Outcome] = []
        prev = np.asarray(ref, dtype=float)
        with self._sandbox() as box:
            for k in range(n):
                (o,) = box.call([(targets[k], prev.copy())])
                outcomes.append(o)
                a = ik_answers([o], self.dof)
                if a.ok[0] and within(self, a.q)[0]:
                    prev = a.q[0]
        answers = ik_answers(outcomes, self.dof)
        inside = answers.ok & within(self, answers.q)
        notes = self._notes(targets, answers, inside)
        # 0.0 where there is no admissible answer, as for kinsim's own solvers: a huge
        # number outside the limits must not reach path following's distances.
        q = np.where(inside[:, None], answers.q, 0.0)
        return PathSolutions(q[:, None], inside[:, None], ("user",), False, notes)

    def path_solver(self, ref: FloatArray, path: WholePath) -> PathSolver:
        """The whole path asked of the function at the first piece (:class:`UserPath`)."""
        return UserPath(self, ref, path)

    def every_solution(
        self, target: FloatArray, ref: FloatArray
    ) -> tuple[FloatArray, tuple[str, ...]]:
        """The function's one answer (none if it fails or leaves the limits)."""
        with self._sandbox() as box:
            a = ik_answers(box.call([(target, np.asarray(ref, dtype=float))]), self.dof)
        if a.ok[0] and within(self, a.q)[0]:
            return a.q[:1], ("user",)
        return np.zeros((0, self.dof)), ()

    def _notes(self, targets: FloatArray, answers: Answers, inside: np.ndarray) -> tuple[str, ...]:
        name = self.function.spec
        n = len(answers.status)
        ok = answers.ok
        violations = int((ok & ~inside).sum())
        q = answers.q[inside]
        flips = int((np.abs(np.diff(q, axis=0)).max(axis=1) > JUMP).sum()) if len(q) > 1 else 0
        if inside.any():
            err = pose_error(self.fk(q), targets[inside])
            accuracy = f"{err.position.max():.3g} m / {err.rotation.max():.3g} rad"
        else:
            accuracy = "- (no answer within the limits)"
        counts = Counter(s for s in answers.status if s != "ok")
        failed = ", ".join(f"{_WORDS[s]} {c}" for s, c in sorted(counts.items()))
        timed = answers.seconds[[s in ("ok", "none", "raised", "garbage") for s in answers.status]]
        speed = (
            f"{np.median(timed) * 1e6:.0f} us median, {timed.max() * 1e6:.0f} us max a call"
            if timed.size
            else "no call finished"
        )
        lines = [
            f"IK by {name}: {n} calls, {n - int(ok.sum())} failures"
            f"{' (' + failed + ')' if failed else ''}, {violations} outside the joint limits, "
            f"{flips} branch flips, max FK error {accuracy}, {speed}"
        ]
        return tuple(lines + problem_lines(name, answers))


@dataclass(frozen=True)
class SolverCheck:
    """A user's IK function's failures along a path against kinsim's own reachability
    check of the same targets (:func:`check_solver`).

    Attributes:
        solver: The function, as the user named it.
        samples: Targets of the path.
        answered: Targets it gave a configuration within the joint limits for.
        missed: Targets it failed (no answer, garbage, outside the limits, ...) although
            kinsim's own solver finds a solution within the limits.
        first_missed: Time of the first missed target [s] (NaN when none).
        missed_mask: ``(samples,)`` bool, read-only: the missed targets.
    """

    solver: str
    samples: int
    answered: int
    missed: int
    first_missed: float = math.nan
    missed_mask: np.ndarray = field(
        default_factory=lambda: np.zeros(0, dtype=bool), repr=False, compare=False
    )

    @property
    def silent(self) -> bool:
        """True when the function answered none of the targets."""
        return self.samples > 0 and self.answered == 0


def kinsim_reaches(robot: Robot, targets: FloatArray) -> np.ndarray:
    """``(N,)`` bool: kinsim's own IK (not a user's function) finds a solution of each
    target ``world_T_tool`` ``(N, 4, 4)`` within the joint limits."""
    if not len(targets):
        return np.zeros(0, dtype=bool)
    own = Robot(robot.table, robot.source)
    return np.asarray(solve_batch(own, targets).reachable, dtype=bool)


def check_solver(
    robot: UserIK, targets: FloatArray, sol: PathSolutions, time: FloatArray
) -> SolverCheck:
    """:class:`SolverCheck` of the function's solutions ``sol`` of ``targets`` ``(N, 4, 4)``
    at ``time`` ``(N,)`` [s]: every target it failed is solved again by kinsim."""
    answered = np.asarray(np.asarray(sol.valid, dtype=bool).any(axis=-1), dtype=bool)
    n = answered.shape[0]
    failed = np.flatnonzero(~answered)
    reached = kinsim_reaches(robot, np.asarray(targets)[failed])
    missed = failed[reached]
    mask = np.zeros(n, dtype=np.bool_)
    mask[missed] = True
    mask.flags.writeable = False
    return SolverCheck(
        robot.function.spec,
        n,
        int(answered.sum()),
        len(missed),
        float(time[missed[0]]) if len(missed) else math.nan,
        mask,
    )


class UserPath:
    """A user's IK function's path: the whole path at the first call (its notes sum up
    every call, and each call follows the previous answer), then handed out piece by
    piece. Its memory grows with the path (a user's function runs ~100 us a call anyway).
    :attr:`check` holds its failures against kinsim's own IK, for the verdict."""

    def __init__(self, robot: UserIK, ref: FloatArray, path: WholePath) -> None:
        self.robot, self.ref, self.path = robot, ref, path
        self._sol: PathSolutions | None = None
        self.check: SolverCheck | None = None

    def __call__(self, goal: FloatArray, start: int) -> PathSolutions:
        if self._sol is None:
            keys = np.arange(self.path.samples)
            whole = self.path.targets(keys)
            self._sol = self.robot.solve_path(whole, self.ref)
            self.check = check_solver(self.robot, whole, self._sol, self.path.time(keys))
        sol, part = self._sol, slice(start, start + len(goal))
        notes = sol.notes if start == 0 else ()
        return PathSolutions(sol.q[part], sol.valid[part], sol.labels, sol.ordered, notes)
