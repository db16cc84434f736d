"""Baseline recordings: a fresh run matches its baseline, and a perturbation is named."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest
from test_record import make_run

from kinsim.recording.baseline import Difference, Tolerance, compare_to_baseline
from kinsim.recording.entities import Q_CMD, Q_SIM
from kinsim.recording.read import read_recording
from kinsim.recording.write import write_recording
from kinsim.scenario.result import RunData

N = 1500


@pytest.fixture(scope="module")
def fresh() -> RunData:
    return make_run(N, seed=3, scenario="wave")


@pytest.fixture(scope="module")
def baseline(fresh: RunData, tmp_path_factory: pytest.TempPathFactory) -> Path:
    return write_recording(fresh, tmp_path_factory.mktemp("baselines") / "wave.rrd", baseline=True)


def perturbed_joint(run: RunData, joint: int, start: int, delta: float) -> RunData:
    q_sim = np.array(run.q_sim)
    q_sim[start:, joint] += delta
    return dataclasses.replace(run, q_sim=q_sim)


def baseline_times(baseline: Path) -> np.ndarray:
    return read_recording(baseline)[Q_SIM].time


@pytest.mark.slow
def test_a_fresh_run_matches_its_baseline(fresh: RunData, baseline: Path, tmp_path: Path) -> None:
    assert compare_to_baseline(fresh, baseline) == []
    # The same, through a full recording of the run read back from disk.
    full = write_recording(fresh, tmp_path / "wave.rrd")
    assert compare_to_baseline(full, baseline) == []
    assert compare_to_baseline(read_recording(full), read_recording(baseline)) == []


@pytest.mark.parametrize("seed", range(6))
def test_a_perturbed_joint_trajectory_is_named_with_its_time(
    fresh: RunData, baseline: Path, seed: int
) -> None:
    rng = np.random.default_rng(seed)
    joint = int(rng.integers(0, 3))
    start = int(rng.integers(1, N - 20))
    delta = float(rng.choice([-1, 1]) * rng.uniform(1e-5, 1e-1))
    diffs = compare_to_baseline(perturbed_joint(fresh, joint, start, delta), baseline)
    name = fresh.joint_names[joint]
    assert [d.series for d in diffs] == [f"joints/q_sim[{name}]"]
    (d,) = diffs
    # The first baseline sample at or after the perturbation, to the ns time stamp.
    times = baseline_times(baseline)
    first = times[np.searchsorted(times, fresh.time[start] - 1e-9)]
    assert d.time == pytest.approx(first, abs=1e-9)
    assert d.scenario == "wave"
    k = int(np.argmin(np.abs(fresh.time - first)))
    assert d.value == pytest.approx(fresh.q_sim[k, joint] + delta, abs=1e-12)
    assert d.expected == pytest.approx(fresh.q_sim[k, joint], abs=1e-12)
    text = str(d)
    assert "'wave'" in text
    assert f"joints/q_sim[{name}]" in text
    assert f"t = {d.time:.6g} s" in text
    assert "\n" not in text


def test_the_stated_tolerance_is_the_boundary(fresh: RunData, baseline: Path) -> None:
    tol = Tolerance()
    small = perturbed_joint(fresh, 1, 0, 0.5 * tol.joints)
    assert compare_to_baseline(small, baseline, tol) == []
    large = perturbed_joint(fresh, 1, 0, 3 * tol.joints + tol.relative)
    assert [d.series for d in compare_to_baseline(large, baseline, tol)] == ["joints/q_sim[j2]"]
    loose = Tolerance(joints=10.0)
    assert compare_to_baseline(large, baseline, loose) == []


def test_commanded_joints_and_errors_are_compared(fresh: RunData, baseline: Path) -> None:
    q_cmd = np.array(fresh.q_cmd)
    q_cmd[N // 2 :, 0] += 1e-3
    tracking = np.array(fresh.errors["tracking"])
    tracking[N // 4 :] *= 1.5
    run = dataclasses.replace(fresh, q_cmd=q_cmd, errors={**fresh.errors, "tracking": tracking})
    series = [d.series for d in compare_to_baseline(run, baseline)]
    assert series == ["joints/q_cmd[j1]", "errors/tracking"]


def test_summary_figures_are_compared(fresh: RunData, baseline: Path) -> None:
    summary = {**fresh.summary, "verdict": "fail", "max_tracking": 2.0}
    diffs = compare_to_baseline(dataclasses.replace(fresh, summary=summary), baseline)
    by_series = {d.series: d for d in diffs}
    assert set(by_series) == {"summary.verdict", "summary.max_tracking"}
    assert by_series["summary.verdict"].time is None
    assert "'fail' differs from baseline 'pass'" in str(by_series["summary.verdict"])
    assert by_series["summary.max_tracking"].value == 2.0
    ignored = compare_to_baseline(
        dataclasses.replace(fresh, summary=summary),
        baseline,
        ignore_summary=("verdict", "max_tracking"),
    )
    assert ignored == []


def test_a_shorter_or_incomplete_run_is_named(fresh: RunData, baseline: Path) -> None:
    short = make_run(N // 2, seed=3, scenario="wave")
    diffs = compare_to_baseline(short, baseline)
    assert Q_CMD in {d.series for d in diffs}
    assert all("fresh run covers" in d.note for d in diffs if not d.series.startswith("summary"))
    errors = {k: v for k, v in fresh.errors.items() if k != "task"}
    missing = compare_to_baseline(dataclasses.replace(fresh, errors=errors), baseline)
    assert [(d.series, d.note) for d in missing] == [("errors/task", "missing in the fresh run")]


def test_the_scenario_name_is_checked(fresh: RunData, baseline: Path) -> None:
    diffs = compare_to_baseline(dataclasses.replace(fresh, scenario="other"), baseline)
    assert [d.series for d in diffs] == ["scenario"]
    assert diffs[0].scenario == "wave"


def test_nan_samples_match_nan_and_nothing_else(fresh: RunData, tmp_path: Path) -> None:
    task = np.array(fresh.errors["task"])
    task[100:200] = np.nan  # unreachable samples have no task error
    run = dataclasses.replace(fresh, errors={**fresh.errors, "task": task})
    base = write_recording(run, tmp_path / "nan.rrd", baseline=True)
    assert compare_to_baseline(run, base) == []
    diffs = compare_to_baseline(fresh, base)
    assert [d.series for d in diffs] == ["errors/task"]
    assert isinstance(diffs[0], Difference)


def test_baselines_are_small(baseline: Path) -> None:
    # Budget: all built-in scenarios' baselines together <= 5 MB.
    assert baseline.stat().st_size < 200_000


def test_tolerance_rejects_nonsense() -> None:
    with pytest.raises(ValueError, match=r"Tolerance\.joints"):
        Tolerance(joints=-1.0)
