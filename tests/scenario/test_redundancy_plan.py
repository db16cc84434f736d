"""Plans over a 7-joint arm's self-motion: ``[ik] redundancy`` and ``kind = "self_motion"``
with ``policy = "branch"`` hold the six joints' branch at whatever value of q7 is taken."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from kinsim.errors import ScenarioError
from kinsim.ik.robot import load_robot
from kinsim.scenario.load import load_scenario
from kinsim.scenario.plan import plan
from kinsim.scenario.trajectory import sample_times

ROOT = Path(__file__).resolve().parents[2]


def _variant(tmp_path: Path, name: str, old: str, new: str) -> Path:
    text = (ROOT / "scenarios" / f"{name}.toml").read_text()
    assert old in text
    out = tmp_path / f"{name}_variant.toml"
    out.write_text(text.replace(old, new))
    return out


@pytest.mark.parametrize("branch", ["left/up/flip", "left/up/noflip"])
def test_branch_policy_over_redundancy_holds_the_branch(tmp_path: Path, branch: str) -> None:
    path = _variant(
        tmp_path,
        "panda_redundant_obstacle",
        'policy = "collision_free"\nredundancy = 37',
        f'policy = "branch"\nbranch = "{branch}"\nredundancy = 9',
    )
    sc = load_scenario(path)
    time = sample_times(sc.motion.duration, sc.sim.timestep)[::50]
    p = plan(sc, time)
    assert not p.unreachable.any()
    assert all(b.endswith(f"deg/{branch}") for b in p.branch)
    # Independent of the planner: the configurations reach the targets (DH FK).
    robot = load_robot("panda")
    assert p.targets is not None
    assert np.abs(robot.fk(p.config) - p.targets).max() <= 1e-9


def test_branch_policy_over_the_self_motion(tmp_path: Path) -> None:
    path = _variant(
        tmp_path,
        "panda_self_motion",
        "range = [0.0, 100.0]\n",
        'range = [0.0, 100.0]\n\n[ik]\npolicy = "branch"\nbranch = "left/up/flip"\n',
    )
    sc = load_scenario(path)
    p = plan(sc, sample_times(sc.motion.duration, sc.sim.timestep)[::100])
    assert set(p.branch) == {"left/up/flip"}


def test_a_branch_the_family_does_not_have_is_refused(tmp_path: Path) -> None:
    path = _variant(
        tmp_path,
        "panda_redundant_obstacle",
        'policy = "collision_free"\nredundancy = 37',
        'policy = "branch"\nbranch = "left/up"\nredundancy = 9',
    )
    with pytest.raises(ScenarioError) as err:
        load_scenario(path)
    assert "ik.branch" in str(err.value)
    assert "left/up/flip" in str(err.value)
