"""The verdict never passes what it did not judge: non-finite figures and runs with
(almost) nothing judged fail, with the reason and the time."""

from __future__ import annotations

import math

import numpy as np
import pytest

from kinsim.model.bounds import MIN_JUDGED_SAMPLES
from kinsim.model.mechanism import Task
from kinsim.scenario.events import Event
from kinsim.scenario.spec import Tolerances
from kinsim.scenario.verdict import Measured, Tally, Verdict, judge, settled_mask

T = np.arange(1001) * 1e-3


def _measured(**changes: object) -> Measured:
    n = len(T)
    base: dict[str, object] = {
        "consistency": np.full(n, 1e-16),
        "tracking": np.full(n, 1e-5),
        "tracking_rot": np.full(n, 1e-4),
        "task": np.full(n, 1e-5),
        "judged": T >= 0.2,
        "task_judged": T >= 0.2,
        "consistency_rot": np.full(n, 1e-16),
    }
    base.update(changes)
    return Measured(**base)  # type: ignore[arg-type]


def _judge(m: Measured, expect: str, unreachable: np.ndarray) -> Verdict:
    """The verdict of a run of one piece."""
    tally = Tally()
    tally.add(m, unreachable, T)
    return judge(tally, Tolerances(), expect, task=Task.POSE)


def _verdict(m: Measured, expect: str = "pass") -> tuple[str, tuple[str, ...]]:
    v = _judge(m, expect, np.zeros(len(T), bool))
    return v.verdict, v.reasons


def test_a_clean_run_passes() -> None:
    assert _verdict(_measured()) == ("pass", ())


@pytest.mark.parametrize(
    "series", ["consistency", "tracking", "tracking_rot", "task", "consistency_rot"]
)
@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_a_non_finite_judged_figure_fails_with_its_time(series: str, bad: float) -> None:
    values = np.array(getattr(_measured(), series), dtype=float)
    values[700] = bad
    verdict, reasons = _verdict(_measured(**{series: values}))
    assert verdict == "fail"
    assert any("not finite" in r and "t = 0.7 s" in r for r in reasons), reasons


def test_a_non_finite_figure_outside_the_judged_samples_does_not_count() -> None:
    tracking = np.full(len(T), 1e-5)
    tracking[50] = math.nan  # during the settle time: not judged
    assert _verdict(_measured(tracking=tracking)) == ("pass", ())


def test_a_run_that_judges_too_few_samples_fails() -> None:
    judged = np.zeros(len(T), bool)
    judged[-(MIN_JUDGED_SAMPLES - 1) :] = True
    verdict, reasons = _verdict(_measured(judged=judged))
    assert verdict == "fail"
    assert any("samples were judged" in r for r in reasons)
    judged[-MIN_JUDGED_SAMPLES:] = True
    assert _verdict(_measured(judged=judged)) == ("pass", ())


def test_an_expected_unreachable_run_is_still_judged() -> None:
    tracking = np.full(len(T), math.nan)
    unreachable = np.zeros(len(T), bool)
    unreachable[500:] = True
    v = _judge(_measured(tracking=tracking), "unreachable", unreachable)
    assert v.verdict == "fail"


def test_settle_windows_follow_every_event() -> None:
    events = (Event(0.5, "branch_switch", "a -> b"),)
    mask = settled_mask(T, events, 0.2)
    assert not mask[T < 0.2].any()
    assert not mask[(T >= 0.5) & (T < 0.7)].any()
    assert mask[(T >= 0.2) & (T < 0.5)].all()
    assert mask[T >= 0.7].all()
