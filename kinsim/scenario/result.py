"""The result of a run: its figures and verdict (:class:`ScenarioResult`, the one summary
that feeds the run table, ``--json``, the recording and the baseline) and its finished
arrays (:class:`RunData`, what a recording holds)."""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any, Generic, TypeVar, overload

import numpy as np

from kinsim.errors import ParameterError, ShapeError
from kinsim.model.transforms import FloatArray
from kinsim.physics.geoms import Geom
from kinsim.scenario.events import EVENT_KINDS, Event
from kinsim.scenario.verdict import Verdict

T = TypeVar("T")


def _readonly(a: Any, dtype: type = np.float64) -> FloatArray:
    view: FloatArray = np.asarray(a, dtype=dtype).view()
    view.flags.writeable = False
    return view


@dataclass(frozen=True, eq=False)
class RunData:
    """The finished arrays of one run, SI units; arrays are stored as read-only views.

    Attributes:
        scenario: Scenario name.
        robot: Robot name.
        scenario_source: TOML text of the scenario (metadata).
        time: ``(T,)`` simulation time [s], non-decreasing.
        joint_names: ``n`` joint names.
        q_cmd: ``(T, n)`` commanded joint values [rad | m].
        q_sim: ``(T, n)`` simulated joint values [rad | m].
        body_names: ``nb`` body names.
        body_poses: ``(T, nb, 4, 4)`` world_T_body from the simulation.
        geoms: Static geometry attached to bodies.
        target_path: ``(T, 3)`` Cartesian targets [m]; ``None`` for joint-space paths.
        tool_cmd: ``(T, 3)`` FK of the commands [m].
        tool_sim: ``(T, 3)`` simulated tool site [m].
        errors: ``(T,)`` series by name: ``consistency`` [m], ``tracking`` [m],
            ``tracking_rot`` [rad], ``task`` [m] (optional).
        manipulability: ``(T,)`` manipulability measure.
        events: Branch switches and unreachable samples.
        summary: The reported figures (max errors, verdict, ...).
        samples: The number of samples of the run when the arrays hold only some of them
            (a baseline's); None when they hold every sample.
    """

    scenario: str
    robot: str
    scenario_source: str
    time: FloatArray
    joint_names: tuple[str, ...]
    q_cmd: FloatArray
    q_sim: FloatArray
    body_names: tuple[str, ...]
    body_poses: FloatArray
    geoms: tuple[Geom, ...]
    target_path: FloatArray | None
    tool_cmd: FloatArray
    tool_sim: FloatArray
    errors: Mapping[str, FloatArray]
    manipulability: FloatArray
    events: tuple[Event, ...] = ()
    summary: Mapping[str, float | int | str] = field(default_factory=dict)
    samples: int | None = None

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        time = _readonly(self.time)
        n_t, n, nb = time.shape[0], len(self.joint_names), len(self.body_names)
        _check("RunData.time", "(T,)", time, (n_t,))
        set_(self, "time", time)
        if n_t > 1 and np.any(np.diff(time) < 0):
            raise ParameterError("RunData.time", "expected non-decreasing times")
        for name, shape in (
            ("q_cmd", (n_t, n)),
            ("q_sim", (n_t, n)),
            ("body_poses", (n_t, nb, 4, 4)),
            ("tool_cmd", (n_t, 3)),
            ("tool_sim", (n_t, 3)),
            ("manipulability", (n_t,)),
        ):
            arr = _readonly(getattr(self, name))
            _check(f"RunData.{name}", str(shape), arr, shape)
            set_(self, name, arr)
        if self.target_path is not None:
            target = _readonly(self.target_path)
            _check("RunData.target_path", f"({n_t}, 3)", target, (n_t, 3))
            set_(self, "target_path", target)
        errors = {}
        for key, series in self.errors.items():
            arr = _readonly(series)
            _check(f"RunData.errors[{key!r}]", f"({n_t},)", arr, (n_t,))
            errors[key] = arr
        set_(self, "errors", MappingProxyType(errors))
        set_(self, "summary", MappingProxyType(dict(self.summary)))
        set_(self, "joint_names", tuple(self.joint_names))
        set_(self, "body_names", tuple(self.body_names))
        known = {*self.body_names, ""}
        for g in self.geoms:
            if g.body not in known:
                raise ParameterError("RunData.geoms", f"geom on unknown body {g.body!r}")
        for e in self.events:
            if e.kind not in EVENT_KINDS:
                raise ParameterError(
                    "RunData.events", f"expected kind in {EVENT_KINDS}, got {e.kind!r}"
                )

    def __getstate__(self) -> dict[str, Any]:
        # Read-only mappings do not pickle: a run crosses processes (parallel runs) as dicts.
        state = dict(self.__dict__)
        state["errors"], state["summary"] = dict(self.errors), dict(self.summary)
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        for key, value in state.items():
            object.__setattr__(self, key, value)
        object.__setattr__(self, "errors", MappingProxyType(dict(state["errors"])))
        object.__setattr__(self, "summary", MappingProxyType(dict(state["summary"])))


def _check(argument: str, expected: str, arr: FloatArray, shape: tuple[int, ...]) -> None:
    if arr.shape != shape:
        raise ShapeError(argument, expected, arr.shape)


class _FromVerdict(Generic[T]):
    """A read-only attribute of a :class:`ScenarioResult` that is its verdict's."""

    def __set_name__(self, _owner: type, name: str) -> None:
        self.name = name

    @overload
    def __get__(self, result: None, _owner: type) -> _FromVerdict[T]: ...
    @overload
    def __get__(self, result: ScenarioResult, _owner: type | None = None) -> T: ...
    def __get__(
        self, result: ScenarioResult | None, _owner: type | None = None
    ) -> T | _FromVerdict[T]:
        if result is None:  # read on the class: the attribute itself
            return self
        value: T = getattr(result.outcome, self.name)
        return value


@dataclass(frozen=True)
class ScenarioResult:
    """The figures of one run; lengths [m], angles [rad].

    The one summary of a run: :meth:`record` is what a recording and a baseline store,
    :meth:`as_dict` what ``--json`` prints, and the run table shows the same figures. The
    verdict and its figures are the :class:`~kinsim.scenario.verdict.Verdict`'s
    (:attr:`outcome`), read here under the same names (``verdict``, ``ok``,
    ``max_tracking``, ...); the rest are the run's facts.
    """

    name: str
    robot: str
    steps: int
    outcome: Verdict
    """The verdict of the run and its judged figures, as
    :func:`~kinsim.scenario.verdict.judge` decided them."""
    wall_time: float = 0.0
    """[s], the whole run including recording."""
    record_time: float = 0.0
    """[s] spent writing the recording."""
    recording: str = ""
    notes: tuple[str, ...] = ()
    """What IK decided, in words (e.g. which branches a collision ruled out)."""
    start_branch: str = ""
    """IK branch of the first command."""
    workspace: tuple[str, ...] = ()
    """Where the path crosses the workspace boundary, against the mechanism's workspace
    map (:func:`kinsim.workspace.crossing.crossing_notes`); empty when every sample is
    reached."""
    motion: Mapping[str, float] = field(default_factory=dict)
    """The tool's largest commanded and simulated speed, acceleration and jerk [m/s,
    m/s^2, m/s^3], and with ``[limits]`` the largest fraction of each limit the commands
    use (:data:`kinsim.scenario.rates.FIGURES`); empty for closed chains."""
    events: tuple[Event, ...] = field(default=(), repr=False)
    data: RunData | None = field(default=None, repr=False, compare=False)
    """The finished arrays of the run (for recordings and baselines), None if not kept."""

    # The verdict's, by name (:class:`~kinsim.scenario.verdict.Verdict` says what each is).
    verdict = _FromVerdict[str]()
    expected = _FromVerdict[str]()
    ok = _FromVerdict[bool]()
    reasons = _FromVerdict[tuple[str, ...]]()
    max_consistency = _FromVerdict[float]()
    max_tracking = _FromVerdict[float]()
    rms_tracking = _FromVerdict[float]()
    max_tracking_rot = _FromVerdict[float]()
    rms_tracking_rot = _FromVerdict[float]()
    max_task = _FromVerdict[float]()
    max_task_rot = _FromVerdict[float]()
    ik_failures = _FromVerdict[int]()
    branch_switches = _FromVerdict[int]()
    physical = _FromVerdict[Mapping[str, float | str]]()
    limits = _FromVerdict[Mapping[str, float]]()

    def record(self) -> dict[str, float | int | str]:
        """The summary a recording (and a baseline) stores; SI units."""
        return {
            "scenario": self.name,
            "robot": self.robot,
            "steps": self.steps,
            "verdict": self.verdict,
            "expected": self.expected,
            "max_consistency": self.max_consistency,
            "max_tracking": self.max_tracking,
            "rms_tracking": self.rms_tracking,
            "max_tracking_rot": self.max_tracking_rot,
            "rms_tracking_rot": self.rms_tracking_rot,
            "max_task": self.max_task,
            "max_task_rot": self.max_task_rot,
            "ik_failures": self.ik_failures,
            "branch_switches": self.branch_switches,
            "notes": " | ".join(self.notes),
            "workspace": " | ".join(self.workspace),
            **dict(self.motion),
            **dict(self.physical),
            "reasons": " | ".join(self.reasons),
            **{f"limit_{k}": v for k, v in self.limits.items()},
        }

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready figures (lengths in mm, angles in deg, as printed)."""
        mm, deg = 1e3, 180.0 / math.pi
        return {
            "scenario": self.name,
            "robot": self.robot,
            "steps": self.steps,
            "expected": self.expected,
            "verdict": self.verdict,
            "ok": self.ok,
            "max_consistency_m": self.max_consistency,
            "max_tracking_mm": self.max_tracking * mm,
            "rms_tracking_mm": self.rms_tracking * mm,
            "max_tracking_deg": self.max_tracking_rot * deg,
            "rms_tracking_deg": self.rms_tracking_rot * deg,
            "max_task_mm": None if math.isnan(self.max_task) else self.max_task * mm,
            "max_task_deg": None if math.isnan(self.max_task_rot) else self.max_task_rot * deg,
            "ik_failures": self.ik_failures,
            "branch_switches": self.branch_switches,
            "wall_time_s": self.wall_time,
            "record_time_s": self.record_time,
            "recording": self.recording,
            "reasons": list(self.reasons),
            "notes": list(self.notes),
            "workspace": list(self.workspace),
            "start_branch": self.start_branch,
            "events": [{"time": e.time, "kind": e.kind, "text": e.text} for e in self.events],
            "motion": {
                _unit_key(k): (v if math.isfinite(v) else None) for k, v in self.motion.items()
            },
            "physical": {_physical_key(k): _json_figure(k, v) for k, v in self.physical.items()},
        }


def _physical_key(key: str) -> str:
    """``min_clearance`` -> ``min_clearance_mm``; times in s; ratios and names as they are."""
    if key.startswith("min_clearance") and not key.endswith(("_time", "_pair")):
        return f"{key}_mm"
    return f"{key}_s" if key.endswith("_time") else key


def _json_figure(key: str, value: float | str) -> float | str | None:
    if isinstance(value, str):
        return value
    if not math.isfinite(value):
        return None
    return value * 1e3 if key in ("min_clearance", "min_clearance_proven") else value


_UNIT_SUFFIX = {"speed": "_m_s", "acc": "_m_s2", "jerk": "_m_s3"}


def _unit_key(key: str) -> str:
    """``max_tool_speed_cmd`` -> ``max_tool_speed_cmd_m_s``; fractions have no unit."""
    for word, suffix in _UNIT_SUFFIX.items():
        if key.startswith(f"max_tool_{word}_"):
            return key + suffix
    return key
