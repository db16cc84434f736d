"""The task error judges a tool pose's orientation too: an IK answer at the right point
with the wrong orientation fails the run (it passed on position alone)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from kinsim.jobs.run import run_scenario
from kinsim.scenario.load import load_scenario
from kinsim.scenario.tables import with_solver

ROOT = Path(__file__).resolve().parents[2]
USER = ROOT / "tests" / "data" / "user" / "turned_ik.py"


def _scenario(name: str):  # type: ignore[no-untyped-def]
    return load_scenario(ROOT / "scenarios" / f"{name}.toml")


@pytest.mark.slow
def test_a_turned_tool_fails_on_its_orientation_and_names_it() -> None:
    sc = with_solver(_scenario("puma_circle"), f"{USER}:ik_turned")
    r = run_scenario(sc, None, keep="none")
    assert r.verdict == "fail"
    # The point is reached (position within its bound); the orientation is 10 deg off.
    assert r.max_task < sc.tolerances.task
    assert math.degrees(r.max_task_rot) == pytest.approx(10.0, abs=0.05)
    (reason,) = [x for x in r.reasons if x.startswith("task error")]
    assert reason.endswith("deg > 0.5000 deg")


def test_kinsims_own_ik_keeps_the_orientation_within_its_bound() -> None:
    r = run_scenario(_scenario("puma_circle"), None, keep="none")
    assert r.verdict == "pass"
    assert 0.0 < r.max_task_rot < math.radians(0.05)
    assert r.limits["max_task_rot"] == pytest.approx(math.radians(0.5))


def test_a_point_target_has_no_orientation_to_judge() -> None:
    r = run_scenario(_scenario("fivebar_figure_eight"), None, keep="none")
    assert np.isnan(r.max_task_rot)
    assert "max_task_rot" not in r.limits
