"""The world and motor tallies and the one rule that names a verdict."""

from __future__ import annotations

import math

import numpy as np
import pytest

from kinsim.scenario.physical import TorqueTally, WorldTally
from kinsim.scenario.verdict import decide


@pytest.mark.parametrize(
    ("untrusted", "world", "torque", "other", "unreachable", "want"),
    [
        ((), (), (), (), 0, "pass"),
        ((), (), (), (), 3, "unreachable"),
        ((), (), (), ("tracking",), 3, "fail"),
        ((), (), ("torque",), ("tracking",), 0, "torque"),
        ((), ("collision",), ("torque",), ("tracking",), 3, "collision"),
        (("not finite",), ("collision",), (), (), 0, "fail"),
    ],
)
def test_decide_names_the_most_telling_cause(
    untrusted: tuple[str, ...],
    world: tuple[str, ...],
    torque: tuple[str, ...],
    other: tuple[str, ...],
    unreachable: int,
    want: str,
) -> None:
    assert decide(untrusted, world, torque, other, unreachable) == want


def test_world_tally_in_pieces_names_first_and_deepest() -> None:
    rng = np.random.default_rng(0)
    t = np.arange(300) * 1e-3
    dist = 0.05 - 0.2 * np.sin(np.pi * t / t[-1]) + rng.normal(0, 1e-4, t.size)
    pair = np.where(t > 0.1, 1, 0)
    names = ("floor / link2", "pedestal / link3")
    whole = WorldTally(names, 0.0)
    whole.add(t, dist, pair, dist)
    cut = WorldTally(names, 0.0)
    for a in range(0, 300, 37):
        cut.add(t[a : a + 37], dist[a : a + 37], pair[a : a + 37], dist[a : a + 37])
    assert whole.reasons() == cut.reasons()
    assert whole.figures == cut.figures
    k = int(np.argmin(dist))
    first = int(np.argmax(dist < 0))
    (reason,) = whole.reasons()
    assert reason.startswith(f"collision: {names[pair[first]]} from t = {t[first]:.6g} s;")
    assert f"{-dist[k] * 1e3:.1f} mm deep" in reason
    assert whole.figures["min_clearance"] == dist[k]


def test_world_tally_clear_run_has_no_reason_and_its_clearance() -> None:
    tally = WorldTally(("floor / link2",), 0.005)
    tally.add(
        np.array([0.0, 0.1]), np.array([0.02, 0.01]), np.array([0, 0]), np.array([0.02, 0.01])
    )
    assert tally.reasons() == ()
    assert tally.figures["min_clearance"] == 0.01
    tally.add(np.array([0.2]), np.array([0.004]), np.array([0]), np.array([0.004]))
    (reason,) = tally.reasons()
    assert reason.startswith("clearance 4.0 mm < 5.0 mm: floor / link2 at t = 0.2 s")


def test_torque_tally_names_joint_needed_and_available() -> None:
    tally = TorqueTally(("j1", "j2"), np.array([10.0, 5.0]), ("N m", "N"))
    t = np.arange(4) * 0.5
    tally.add(t[:2], np.array([[9.0, 1.0], [-9.9, 2.0]]))
    assert tally.reasons() == ()
    assert tally.figures["max_torque_ratio"] == pytest.approx(0.99)
    tally.add(t[2:], np.array([[1.0, -6.0], [13.0, 0.0]]))
    (reason,) = tally.reasons()
    assert reason.startswith("torque: j2 needs 6.0 N at t = 1 s; its motor has 5.0 N")
    assert math.isclose(float(tally.figures["max_torque_ratio"]), 1.3)
    assert tally.figures["max_torque_joint"] == "j1"
