"""The pieces of a streamed run and where they go: :class:`RunHeader` (what a sink knows
before the first piece), :class:`RunChunk` (one piece at full rate), the :class:`Sink`
protocol (a recording, a baseline, the arrays in memory) and :class:`Collect`, the sink
that keeps every piece (:mod:`kinsim.scenario.stream` makes the pieces).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from kinsim.model.mechanism import Mechanism
from kinsim.model.transforms import FloatArray
from kinsim.physics.geoms import Geom
from kinsim.scenario.events import Event
from kinsim.scenario.result import RunData, ScenarioResult
from kinsim.scenario.spec import Scenario


@dataclass(frozen=True)
class RunHeader:
    """What a sink knows before the first piece of a run.

    Attributes:
        scenario: The scenario.
        mechanism: The simulated mechanism (its singularity measure, its task frame).
        steps: Samples of the whole run.
        timestep: [s] between samples.
        joint_names: The actuated joints (columns of the joint series).
        body_names: Bodies whose poses are recorded.
        geoms: Static geometry.
        has_target: The path has Cartesian targets.
    """

    scenario: Scenario
    mechanism: Mechanism
    steps: int
    timestep: float
    joint_names: tuple[str, ...]
    body_names: tuple[str, ...]
    geoms: tuple[Geom, ...]
    has_target: bool


@dataclass(frozen=True, eq=False)
class RunChunk:
    """One piece of a run at full rate: samples ``start .. start + len(time) - 1``.

    The arrays are as :class:`~kinsim.scenario.result.RunData` documents them; ``config``
    ``(n, m)`` is the simulated configuration (for :meth:`singularity`), ``events`` every
    event planning found so far (some may lie in later pieces).
    """

    start: int
    time: FloatArray
    q_cmd: FloatArray
    q_sim: FloatArray
    body_poses: FloatArray
    target_path: FloatArray | None
    tool_cmd: FloatArray
    tool_sim: FloatArray
    errors: dict[str, FloatArray]
    config: FloatArray
    mechanism: Mechanism = field(repr=False)
    events: tuple[Event, ...] = ()
    rates: dict[str, FloatArray] = field(default_factory=dict)
    """``(n,)`` the tool's speed, acceleration and jerk, commanded and simulated, by
    :data:`kinsim.scenario.rates.FIGURES` name without ``max_`` (serial robots only)."""
    judged: dict[str, np.ndarray] = field(default_factory=dict)
    """``(n,)`` bool by error name: the samples the verdict judges by that series (the
    settled ones for tracking and task, the evaluated ones for the clearance); a series
    not named here is judged at every sample."""

    def singularity(self, index: np.ndarray | slice = slice(None)) -> FloatArray:
        """The singularity measure at some samples of the piece (local indices)."""
        return np.asarray(self.mechanism.singularity(self.config[index]), dtype=float)


class Sink(Protocol):
    """Takes a run piece by piece (a recording, a baseline, the arrays in memory)."""

    def begin(self, header: RunHeader) -> None:
        """Before the first piece."""

    def add(self, chunk: RunChunk) -> None:
        """One piece, in order."""

    def end(self, result: ScenarioResult) -> None:
        """After the last piece: the run's figures and verdict, its events."""

    def abort(self) -> None:
        """The run stopped (it diverged, or was interrupted): keep nothing of it."""


class Collect:
    """A sink that keeps every piece: the run's arrays in memory (:class:`RunData`).

    For tests and the Python API; its memory grows with the run.
    """

    def __init__(self) -> None:
        self.data: RunData | None = None
        self._header: RunHeader | None = None
        self._chunks: list[RunChunk] = []

    def begin(self, header: RunHeader) -> None:
        self._header, self._chunks = header, []

    def add(self, chunk: RunChunk) -> None:
        self._chunks.append(chunk)

    def abort(self) -> None:
        self._chunks = []

    def end(self, result: ScenarioResult) -> None:
        h, cs = self._header, self._chunks
        assert h is not None

        def cat(name: str) -> FloatArray:
            return np.concatenate([getattr(c, name) for c in cs])

        self.data = run_data(
            h,
            result,
            cat,
            {k: np.concatenate([c.errors[k] for c in cs]) for k in cs[0].errors},
            np.concatenate([c.singularity() for c in cs]),
        )
        self._chunks = []


def run_data(
    header: RunHeader,
    result: ScenarioResult,
    cat: Callable[[str], FloatArray],
    errors: dict[str, FloatArray],
    manipulability: FloatArray,
    samples: int | None = None,
) -> RunData:
    """A run's arrays gathered from its pieces (``cat(name)``: a series, joined) and the
    header's names, geometry and source (what :class:`Collect` and a baseline keep)."""
    sc = header.scenario
    return RunData(
        scenario=sc.name,
        robot=header.mechanism.name,
        scenario_source=sc.source,
        time=cat("time"),
        joint_names=header.joint_names,
        q_cmd=cat("q_cmd"),
        q_sim=cat("q_sim"),
        body_names=header.body_names,
        body_poses=cat("body_poses"),
        geoms=header.geoms,
        target_path=cat("target_path") if header.has_target else None,
        tool_cmd=cat("tool_cmd"),
        tool_sim=cat("tool_sim"),
        errors=errors,
        manipulability=manipulability,
        events=result.events,
        summary=result.record(),
        samples=samples,
    )
