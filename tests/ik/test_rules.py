"""IK's rules (kinsim.ik.rules): declared once, and the compiled and numpy forms agree.

The scalar tests are checked against plain math (a whole-turn difference is no
difference for a revolute joint, any difference counts for a prismatic one), and the
numpy twin against the scalar one on many seeded samples around the bound."""

from __future__ import annotations

import ast
import math
from pathlib import Path

import numpy as np
import pytest

from kinsim.ik import rules

IK = Path(__file__).resolve().parents[2] / "kinsim" / "ik"
RULE_VALUES = {rules.POSITION_TOL, rules.ROTATION_TOL, rules.POLISH, rules.DUPLICATE}


def test_no_other_ik_module_declares_a_rule_of_its_own() -> None:
    """A module-level verification, polish, duplicate or singular bound of the same value
    outside rules.py would be a second declaration of a rule: every IK module imports
    them (a geometry test's own 1e-9, e.g. poe.py's ANGLE_TOL, is another rule)."""
    found = []
    for path in sorted(IK.rglob("*.py")):
        if path.name == "rules.py":
            continue
        for node in ast.parse(path.read_text(encoding="utf-8")).body:
            if isinstance(node, ast.Assign) and isinstance(node.value, ast.Constant):
                name = node.targets[0]
                value = node.value.value
                if (
                    isinstance(name, ast.Name)
                    and isinstance(value, float)
                    and (
                        name.id in ("TOL", "POSITION_TOL", "ROTATION_TOL", "VERIFY_TOL")
                        or any(w in name.id for w in ("POLISH", "DUPLICATE", "SINGULAR"))
                    )
                    and value in RULE_VALUES | {rules.SINGULAR_CONDITION}
                ):
                    found.append(f"{path.name}:{node.lineno} {name.id} = {value}")
    assert found == []


def test_wrapped_is_the_remainder_by_whole_turns() -> None:
    rng = np.random.default_rng(7)
    for x in rng.uniform(-50.0, 50.0, 2000):
        w = rules.wrapped(float(x))
        assert -math.pi <= w < math.pi
        turns = (x - w) / (2.0 * math.pi)
        assert abs(turns - round(turns)) < 1e-12
        assert abs(w - math.remainder(x, 2.0 * math.pi)) < 1e-12 or abs(abs(w) - math.pi) < 1e-12


@pytest.mark.parametrize("prismatic", [False, True])
def test_same_joint_by_hand(prismatic: bool) -> None:
    d = rules.DUPLICATE
    assert rules.same_joint(0.0, prismatic)
    assert rules.same_joint(0.5 * d, prismatic)
    assert rules.same_joint(-0.9 * d, prismatic)
    assert not rules.same_joint(2.0 * d, prismatic)
    assert not rules.same_joint(0.3, prismatic)
    # A whole turn apart: one configuration for a revolute joint, not for a prismatic one.
    for turns in (1, -1, 3):
        diff = turns * 2.0 * math.pi + 0.5 * d
        assert rules.same_joint(diff, prismatic) is (not prismatic)
        assert not rules.same_joint(turns * 2.0 * math.pi + 3.0 * d, prismatic)


def test_the_numpy_gap_and_the_compiled_test_agree() -> None:
    """Seeded differences near 0 and near whole turns, in units of the bound: the array
    form's verdict (gap within DUPLICATE) equals the scalar one, joint by joint."""
    rng = np.random.default_rng(11)
    d = rules.DUPLICATE
    turns = rng.integers(-3, 4, size=(4000, 6)) * (2.0 * math.pi)
    diff = turns + rng.uniform(-3.0, 3.0, size=(4000, 6)) * d
    revolute = np.array([True, True, False, True, False, True])
    gap = rules.joint_gap(diff, revolute)
    same = gap <= d
    for i in range(len(diff)):
        for j in range(6):
            assert bool(same[i, j]) == rules.same_joint(float(diff[i, j]), not revolute[j])
    assert same.any()
    assert (~same).any()
