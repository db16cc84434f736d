"""The samples of a streamed run that its baseline keeps (:mod:`.baseline`), gathered
as the run goes: a sink of :func:`kinsim.scenario.stream.stream_run`."""

from __future__ import annotations

from typing import Any

import numpy as np

from kinsim.recording.entities import baseline_indices
from kinsim.scenario.pieces import RunChunk, RunHeader, run_data
from kinsim.scenario.result import RunData, ScenarioResult


class BaselineTap:
    """Keeps the samples of a streamed run that a baseline holds
    (:func:`~kinsim.recording.entities.baseline_indices`), as :class:`RunData` with
    ``samples`` set: :attr:`data`, once the run ended."""

    def __init__(self) -> None:
        self.data: RunData | None = None

    def begin(self, header: RunHeader) -> None:
        self._header = header
        self._keep = baseline_indices(header.steps)
        self._parts: list[dict[str, Any]] = []

    def add(self, chunk: RunChunk) -> None:
        lo = np.searchsorted(self._keep, chunk.start)
        hi = np.searchsorted(self._keep, chunk.start + len(chunk.time))
        k = self._keep[lo:hi] - chunk.start
        part: dict[str, Any] = {
            name: getattr(chunk, name)[k]
            for name in ("time", "q_cmd", "q_sim", "body_poses", "tool_cmd", "tool_sim")
        }
        if chunk.target_path is not None:
            part["target_path"] = chunk.target_path[k]
        part["errors"] = {n: v[k] for n, v in chunk.errors.items()}
        part["manipulability"] = chunk.singularity(k)
        self._parts.append(part)

    def end(self, result: ScenarioResult) -> None:
        parts, h = self._parts, self._header

        def cat(name: str) -> Any:
            return np.concatenate([p[name] for p in parts])

        self.data = run_data(
            h,
            result,
            cat,
            {n: np.concatenate([p["errors"][n] for p in parts]) for n in parts[0]["errors"]},
            cat("manipulability"),
            samples=h.steps,
        )
        self._parts = []

    def abort(self) -> None:
        self._parts = []
