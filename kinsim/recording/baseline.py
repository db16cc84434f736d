"""Replays as regression baselines: compare a fresh run with a committed baseline recording.

A baseline is a compact recording (``write_recording(..., baseline=True)``): joint
trajectories, error series and manipulability at a reduced rate, plus the summary. A fresh
run (a :class:`~kinsim.scenario.result.RunData` or a recording of it) is sampled at the baseline's
times (linear interpolation; exact where the times coincide) and every value must satisfy
``|fresh - baseline| <= abs + rel * |baseline|``. Each series that breaks its tolerance gives
one :class:`Difference` at the first time it does.

A streamed run keeps its baseline's samples as it goes (:class:`BaselineTap`, a sink of
:func:`kinsim.scenario.stream.stream_run`): what a baseline holds is decided here, once.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from kinsim.errors import ParameterError
from kinsim.recording.entities import ERRORS, MANIPULABILITY, Q_CMD, Q_SIM, baseline_indices
from kinsim.recording.read import Recording, Series, read_recording, run_series
from kinsim.scenario.pieces import RunChunk, RunHeader, run_data
from kinsim.scenario.result import RunData, ScenarioResult

_TIME_SLACK = 1e-6  # [s] a fresh run may end this much before the baseline (ns time stamps)


@dataclass(frozen=True)
class Tolerance:
    """How far a fresh run may differ from its baseline.

    Attributes:
        joints: Absolute tolerance on joint values [rad for revolute, m for prismatic].
        errors: Absolute tolerance on error series [m or rad] and manipulability.
        relative: Relative tolerance added to either (fraction of the baseline value).
    """

    joints: float = 1e-6
    errors: float = 1e-7
    relative: float = 1e-4

    def __post_init__(self) -> None:
        for name in ("joints", "errors", "relative"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0):
                raise ParameterError(
                    f"Tolerance.{name}", f"expected a finite number >= 0, got {value}"
                )


@dataclass(frozen=True)
class Difference:
    """A fresh run differs from its baseline.

    Attributes:
        scenario: Scenario name.
        series: What differs, e.g. ``joints/q_sim[j2]``, ``errors/tracking``,
            ``summary.max_tracking``, ``time`` (the run is shorter), or a missing series.
        time: Simulation time [s] of the first difference; ``None`` for summary figures.
        value: The fresh value (NaN if the series is missing).
        expected: The baseline value.
        tolerance: The allowed absolute difference at that point.
        note: Extra words (e.g. ``missing in the fresh run``); ``""`` for a plain mismatch.
    """

    scenario: str
    series: str
    time: float | None
    value: float | str
    expected: float | str
    tolerance: float
    note: str = ""

    def __str__(self) -> str:
        when = "" if self.time is None else f" at t = {self.time:.6g} s"
        if self.note:
            return f"scenario {self.scenario!r}: {self.series}{when}: {self.note}"
        return (
            f"scenario {self.scenario!r}: {self.series}{when}: {_fmt(self.value)} "
            f"differs from baseline {_fmt(self.expected)} by more than {self.tolerance:.3g}"
        )


def _fmt(v: float | str) -> str:
    return repr(v) if isinstance(v, str) else f"{v:.9g}"


def _compared_entities(names: Any) -> list[str]:
    return [e for e in names if e in (Q_CMD, Q_SIM, MANIPULABILITY) or e.startswith(ERRORS + "/")]


def compare_to_baseline(
    fresh: Path | str | RunData | Recording,
    baseline: Path | str | Recording,
    tol: Tolerance | None = None,
    *,
    ignore_summary: Iterable[str] = (),
) -> list[Difference]:
    """Differences between a fresh run and its baseline; empty when they match.

    Args:
        fresh: The fresh run: its data, a recording of it, or the recording's path.
        baseline: The baseline recording or its path.
        tol: Tolerances; :class:`Tolerance` defaults if ``None``.
        ignore_summary: Summary keys not to compare (e.g. wall-clock timings).

    Returns:
        One :class:`Difference` per series (joint column, error series, summary figure)
        that breaks its tolerance, at the first time it does, in baseline entity order.

    Raises:
        RecordingError: A file is missing or is not a kinsim recording.
    """
    tol = tol or Tolerance()
    base = baseline if isinstance(baseline, Recording) else read_recording(baseline)
    if isinstance(fresh, RunData):
        scenario, summary, series = fresh.scenario, dict(fresh.summary), run_series(fresh)
        joint_names = fresh.joint_names
    else:
        rec = fresh if isinstance(fresh, Recording) else read_recording(fresh)
        scenario, summary, series, joint_names = (
            rec.scenario,
            rec.summary,
            rec.series,
            rec.joint_names,
        )

    out: list[Difference] = []
    if scenario != base.scenario:
        out.append(Difference(base.scenario, "scenario", None, scenario, base.scenario, 0.0))
    if tuple(joint_names) != base.joint_names:
        note = f"joint names {list(joint_names)} differ from baseline {list(base.joint_names)}"
        return [*out, Difference(base.scenario, "joint_names", None, "", "", 0.0, note)]

    for entity in _compared_entities(base.series):
        atol = tol.joints if entity in (Q_CMD, Q_SIM) else tol.errors
        ref = base.series[entity]
        if entity not in series:
            out.append(
                Difference(
                    base.scenario,
                    entity,
                    None,
                    math.nan,
                    math.nan,
                    atol,
                    "missing in the fresh run",
                )
            )
            continue
        got = series[entity]
        if not len(ref.time):
            continue  # an empty baseline series holds nothing to compare
        if (
            not len(got.time)
            or got.time[-1] < ref.time[-1] - _TIME_SLACK
            or got.time[0] > ref.time[0] + _TIME_SLACK
        ):
            start = float(got.time[0]) if len(got.time) else math.nan
            end = float(got.time[-1]) if len(got.time) else math.nan
            note = (
                f"fresh run covers [{start:.6g}, {end:.6g}] s, "
                f"baseline [{ref.time[0]:.6g}, {ref.time[-1]:.6g}] s"
                if len(got.time)
                else "fresh run has no samples"
            )
            out.append(
                Difference(
                    base.scenario, entity, float(ref.time[-1]), end, float(ref.time[-1]), 0.0, note
                )
            )
            continue
        labels = [f"{entity}[{j}]" for j in joint_names] if entity in (Q_CMD, Q_SIM) else [entity]
        out += _series_differences(base.scenario, labels, got, ref, atol, tol.relative)

    skip = set(ignore_summary)
    wanted = {k: v for k, v in base.summary.items() if k not in skip}
    out += _summary_differences(base.scenario, summary, wanted, tol)
    return out


def _series_differences(
    scenario: str, labels: list[str], got: Series, ref: Series, atol: float, rtol: float
) -> list[Difference]:
    """First out-of-tolerance sample of each column of ``ref`` (``(T,)`` or ``(T, k)``)."""
    ref_v = np.asarray(ref.values, dtype=float).reshape(len(ref.time), -1)
    got_v = np.asarray(got.values, dtype=float).reshape(len(got.time), -1)
    if got_v.shape[1] != ref_v.shape[1]:
        note = f"{got_v.shape[1]} columns, baseline has {ref_v.shape[1]}"
        return [Difference(scenario, labels[0], None, math.nan, math.nan, atol, note)]
    at = _sample(got.time, got_v, ref.time)
    allowed = atol + rtol * np.abs(ref_v)
    both_nan = np.isnan(at) & np.isnan(ref_v)
    bad = ~((np.abs(at - ref_v) <= allowed) | both_nan)
    out = []
    for col in np.flatnonzero(bad.any(axis=0)):
        k = int(np.argmax(bad[:, col]))
        out.append(
            Difference(
                scenario,
                labels[col] if len(labels) > 1 else labels[0],
                float(ref.time[k]),
                float(at[k, col]),
                float(ref_v[k, col]),
                float(allowed[k, col]),
            )
        )
    return out


def _sample(t: npt.NDArray[Any], v: npt.NDArray[Any], at: npt.NDArray[Any]) -> npt.NDArray[Any]:
    """``v(t)`` at the times ``at``: exact at coinciding times, linear in between."""
    idx = np.clip(np.searchsorted(t, at), 0, len(t) - 1)
    prev = np.clip(idx - 1, 0, len(t) - 1)
    nearest = np.where(np.abs(t[prev] - at) < np.abs(t[idx] - at), prev, idx)
    exact = np.abs(t[nearest] - at) <= 1e-9  # recordings store ns time stamps
    out = np.empty((len(at), v.shape[1]))
    for c in range(v.shape[1]):
        out[:, c] = np.interp(at, t, v[:, c])
    # Interpolating would smear NaNs and float noise where the sample itself exists.
    return np.where(exact[:, None], v[nearest], out)


def _summary_differences(
    scenario: str, fresh: dict[str, Any], base: dict[str, Any], tol: Tolerance
) -> list[Difference]:
    out = []
    for key, expected in base.items():
        name = f"summary.{key}"
        if key not in fresh:
            out.append(
                Difference(
                    scenario, name, None, math.nan, math.nan, 0.0, "missing in the fresh run"
                )
            )
            continue
        got = fresh[key]
        if isinstance(expected, bool | str) or isinstance(got, bool | str):
            if got != expected:
                out.append(Difference(scenario, name, None, str(got), str(expected), 0.0))
            continue
        g, e = float(got), float(expected)
        allowed = tol.errors + tol.relative * abs(e) if isinstance(expected, float) else 0.0
        if not ((math.isnan(g) and math.isnan(e)) or abs(g - e) <= allowed):
            out.append(Difference(scenario, name, None, g, e, allowed))
    return out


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
