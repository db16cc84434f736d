"""The hostile corpus of "no false pass": what a user's IK function may hand back, and the
paths it is asked to solve (issue 25).

A case is ``(id, answer, shape)``: :data:`ANSWERS` maps a name to what the function does
with a target (return None, garbage of every shape and type, NaN, inf, huge numbers, the
right configuration, raise, mutate its inputs, ...), :data:`SHAPES` which targets of a
path lie beyond the robot's reach. The truth of each target is known by construction,
not from kinsim's IK: a reachable one is FK of a configuration within the limits, an
unreachable one is 10 m beyond any reach. :func:`expected_ok` says, from that truth and
the documented contract alone (an answer counts when it is ``dof`` finite real numbers
within the limits, and reaches its target when FK puts the tool within the task
tolerance of it), whether a run may meet its expectation.

:data:`RUNS` are the cases run end to end (MuJoCo and the sandbox's child process), on
short paths: every way a function can fail to answer, the built-in scenarios the issue
names, a ``self_motion`` run with every sample unreachable and a sweep.
"""

from __future__ import annotations

import copy
import importlib.util
import math
from collections.abc import Callable
from pathlib import Path
from types import ModuleType
from typing import Any

import numpy as np

from kinsim.ik.robot import Robot
from kinsim.ik.user_solvers.sandbox import Outcome, UserFunction
from kinsim.ik.user_solvers.sandbox_worker import describe_exception, to_numbers
from kinsim.ik.user_solvers.user import UserIK
from kinsim.model.transforms import FloatArray

N = 24
"""Targets of a fuzzed path."""
FAR = 10.0
"""How far an unreachable target is moved [m] (the robots here reach under 2 m)."""
SLACK = 1e-9
"""The contract's slack on a joint limit [rad or m]."""

Answer = Callable[[int, FloatArray, FloatArray, FloatArray], Any]
"""``(k, target, q_ref, q_true) -> value``; ``q_true`` is the configuration the target was
made from (meaningless where the target is unreachable)."""


def _raise(exc: BaseException) -> Answer:
    def answer(k: int, t: FloatArray, r: FloatArray, q: FloatArray) -> Any:
        raise exc

    return answer


def _right(k: int, t: FloatArray, r: FloatArray, q: FloatArray) -> Any:
    return q


def _mutates(k: int, t: FloatArray, r: FloatArray, q: FloatArray) -> Any:
    t[:] = 0.0
    r[:] = np.nan
    return q


ANSWERS: dict[str, Answer] = {
    "none": lambda k, t, r, q: None,
    "raises ValueError": _raise(ValueError("no idea")),
    "raises ZeroDivisionError": _raise(ZeroDivisionError()),
    "raises MemoryError": _raise(MemoryError()),
    "raises SystemExit": _raise(SystemExit(0)),
    "raises KeyboardInterrupt": _raise(KeyboardInterrupt()),
    "text": lambda k, t, r, q: "the answer",
    "bytes": lambda k, t, r, q: b"\x00" * 48,
    "dict": lambda k, t, r, q: {"q": q},
    "empty list": lambda k, t, r, q: [],
    "object": lambda k, t, r, q: object(),
    "scalar": lambda k, t, r, q: 0.5,
    "NaN": lambda k, t, r, q: np.full_like(q, np.nan),
    "one NaN": lambda k, t, r, q: np.where(np.arange(len(q)) == 2, np.nan, q),
    "inf": lambda k, t, r, q: np.full_like(q, np.inf),
    "-inf": lambda k, t, r, q: np.full_like(q, -np.inf),
    "1e300": lambda k, t, r, q: np.full_like(q, 1e300),
    "huge int": lambda k, t, r, q: [10**400] * len(q),
    "complex": lambda k, t, r, q: q + 1j,
    "one short": lambda k, t, r, q: q[:-1],
    "one long": lambda k, t, r, q: np.r_[q, 0.0],
    "row": lambda k, t, r, q: q[None],
    "column": lambda k, t, r, q: q[:, None],
    "the target": lambda k, t, r, q: t,
    "10^5 numbers": lambda k, t, r, q: np.zeros(100_000),
    "ragged": lambda k, t, r, q: [q, [1.0]],
    "outside the limits": lambda k, t, r, q: q + 4 * np.pi,
    "zeros": lambda k, t, r, q: np.zeros_like(q),
    "q_ref": lambda k, t, r, q: r,
    "None on the first half": lambda k, t, r, q: None if k < N // 2 else q,
    "None on every third": lambda k, t, r, q: None if k % 3 == 0 else q,
    "the right configuration": _right,
    "as a list": lambda k, t, r, q: list(q),
    "as a tuple": lambda k, t, r, q: tuple(q),
    "as float32": lambda k, t, r, q: q.astype(np.float32),
    "mutates its inputs": _mutates,
}
"""What the function hands back, by name."""

SHAPES: dict[str, np.ndarray] = {
    "all reachable": np.zeros(N, bool),
    "second half unreachable": np.arange(N) >= N // 2,
    "every other unreachable": np.arange(N) % 2 == 1,
    "all unreachable": np.ones(N, bool),
}
"""Which targets of a fuzzed path are beyond reach."""


def cases() -> list[tuple[str, str, str]]:
    """Every answer against every path shape: ``(id, answer, shape)``."""
    return [(f"{a} / {s}", a, s) for a in ANSWERS for s in SHAPES]


def path_of(robot: Robot, outside: np.ndarray, seed: int = 0) -> tuple[FloatArray, FloatArray]:
    """``(q, targets)``: FK of random configurations within the limits, moved :data:`FAR`
    away where ``outside``."""
    rows = robot.table.rows
    reach = sum(abs(r.a) + abs(r.d) for r in rows)
    reach += float(np.linalg.norm(robot.table.tool.translation))
    reach += float(np.linalg.norm(robot.table.base.translation))
    assert reach < FAR / 5, "a target FAR away must lie beyond any reach"
    q = robot.random_q(len(outside), np.random.default_rng(seed))
    targets = np.array(robot.fk(q))
    targets[outside, 0, 3] += FAR
    return q, targets


class Box:
    """An in-process stand-in for the sandbox: the arguments cross as copies (as through
    the pipe) and what comes back is read as the child reads it."""

    def __init__(self, answer: Answer, truth: FloatArray) -> None:
        self.answer, self.truth, self.k = answer, truth, 0
        self.values: list[Any] = []
        """What the function returned, call by call (None where it raised)."""

    def __enter__(self) -> Box:
        return self

    def __exit__(self, *exc: object) -> None:
        pass

    def call(self, args: list[tuple[FloatArray, FloatArray]]) -> list[Outcome]:
        out = []
        for target, q_ref in args:
            given = copy.deepcopy((target, q_ref))
            try:
                value = self.answer(self.k, *given, self.truth[self.k].copy())
            except BaseException as exc:  # as the child: anything a function raises
                out.append(Outcome("raised", detail=describe_exception(exc)))
                self.values.append(None)
            else:
                self.values.append(value)
                status, numbers, detail = to_numbers(value)
                out.append(Outcome(status, numbers, 0.0, detail))
            self.k += 1
        return out


class FuzzedIK(UserIK):
    """A :class:`UserIK` whose function is an :data:`Answer`, called in this process."""

    def __init__(self, robot: Robot, answer: Answer, truth: FloatArray) -> None:
        function = UserFunction("fuzzed.py:ik", "", None, "ik", ())
        super().__init__(robot.table, robot.source, function)
        self.box = Box(answer, truth)

    def _sandbox(self) -> Box:  # type: ignore[override]
        return self.box


def usable(robot: Robot, value: Any) -> FloatArray | None:
    """The contract, written out here: ``dof`` finite real numbers within the joint limits
    (booleans, integers and floats of any width), else None."""
    if value is None:
        return None
    try:
        arr = np.asarray(value)
    except Exception:
        return None
    if arr.dtype.kind not in "biuf" or arr.shape != (robot.dof,):
        return None
    q = arr.astype(np.float64)
    lo, hi = robot.limits[:, 0] - SLACK, robot.limits[:, 1] + SLACK
    if not np.all(np.isfinite(q)) or not np.all((q >= lo) & (q <= hi)):
        return None
    return q


def expected_ok(
    robot: Robot, expect: str, outside: np.ndarray, targets: FloatArray, values: list[Any]
) -> bool:
    """Whether a run expecting ``expect`` may meet it, from the truth of each target and
    what the function handed back (``values``, one per target)."""
    tol = 1e-3  # Tolerances().task [m]
    for k, value in enumerate(values):
        q = usable(robot, value)
        if q is None:
            if not outside[k]:
                return False  # a reachable target the function failed
            continue
        miss = float(np.linalg.norm(np.asarray(robot.fk(q))[:3, 3] - targets[k, :3, 3]))
        if not miss <= tol:
            return False  # an answer off its target (the task check sees it)
    if expect == "pass":
        return not outside.any()
    return bool(outside.any() and not outside.all())


RUN_SCENARIO = """robot = "planar_rpr"
angle_unit = "deg"
length_unit = "m"
expect = "{expect}"
[path]
kind = "line"
duration = 1.0
time_scaling = "cubic"
start = {{ xyz = [0.45, 0.1, 0.0], rpy = [0.0, 0.0, 20.0] }}
end = {{ xyz = [{end}, 0.0] }}
[sim]
timestep = 0.01
[ik]
solver = "{solver}"
timeout = {timeout}
"""
"""The lecture's planar R-P-R arm along a line out of its stroke (the tail unreachable:
kinsim's own IK says so) or, with ``end`` inside, a line it reaches all along."""

OUT_OF_STROKE = "0.95, 0.35"
INSIDE = "0.6, 0.2"

SELF_MOTION = """robot = "panda"
angle_unit = "deg"
length_unit = "m"
expect = "unreachable"
[path]
kind = "self_motion"
duration = 0.5
pose = { xyz = [2.5, 0.0, 0.5], rpy = [180.0, 0.0, -45.0] }
range = [0.0, 10.0]
[sim]
timestep = 0.01
"""
"""The Panda holding a pose 2.5 m away (it reaches under 1.2 m): every sample unreachable."""

SOLVERS = Path(__file__).resolve().parents[1] / "data" / "user" / "hostile_ik.py"
"""The functions of :data:`RUNS`, named ``<file>:<function>`` as a user names them."""


def _solvers() -> ModuleType:
    spec = importlib.util.spec_from_file_location("hostile_ik", SOLVERS)
    assert spec is not None
    assert spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


_IK = _solvers()  # the names below are checked: a misspelt one fails at collection

_SILENT = "answered none of its"
_U = "unreachable"
RUNS: list[tuple[str, str, str, str, float, int, str]] = [
    # (id, answer in tests/data/user/hostile_ik.py, path end, expect, timeout, exit, fragment)
    ("returns None", _IK.ik_none.__name__, OUT_OF_STROKE, _U, 1.0, 1, _SILENT),
    ("hangs", _IK.ik_hangs.__name__, OUT_OF_STROKE, _U, 0.05, 1, _SILENT),
    ("segfaults", _IK.ik_segfaults.__name__, OUT_OF_STROKE, _U, 1.0, 1, _SILENT),
    ("calls os._exit", _IK.ik_os_exit.__name__, OUT_OF_STROKE, _U, 1.0, 1, _SILENT),
    ("half", _IK.ik_kinsim_half.__name__, OUT_OF_STROKE, _U, 1.0, 1, "kinsim's own IK reaches"),
    ("None inside", _IK.ik_none.__name__, INSIDE, _U, 1.0, 1, _SILENT),
    ("kinsim's own", _IK.ik_kinsim.__name__, OUT_OF_STROKE, _U, 1.0, 0, ""),
]
"""Runs end to end: the exit status and the fragment of the first reason. (Garbage, NaN,
huge numbers, wrong lengths, exits and mutations are read by the same code in the child
as in :class:`Box`: the fuzzed cases hold them, in a fraction of the time.)"""


def run_text(answer: str, end: str, expect: str, timeout: float, solvers: str) -> str:
    """The scenario file of a :data:`RUNS` case."""
    solver = f"{solvers}:{answer}"
    return RUN_SCENARIO.format(expect=expect, end=end, solver=solver, timeout=timeout)


CERTIFICATE_SAMPLES: list[Any] = [
    0,
    1,
    2,
    9_999,
    10_000_001,
    -1,
    True,
    1.5,
    "10000",
    None,
    math.nan,
]
"""Sample counts no certificate may be made of (:func:`kinsim.physics.certificate.certify`)."""
