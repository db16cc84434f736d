"""Grade your own IK function against kinsim's FK and MuJoCo, as ``kinsim grade ik`` does.

An IK function takes kinsim's ``Robot``, a 4x4 target ``world_T_tool`` and a reference
configuration ``q_ref`` (SI units: rad, m) and returns one configuration, or None when
the target cannot be reached. ``my_ik`` below stands in for yours (it asks kinsim's own
IK for the answer nearest ``q_ref``); ``my_ik_in_degrees`` makes a classic mistake, and
the grade names it.

Run: ``python examples/grade_my_ik.py`` (exit 0 when ``my_ik`` passes every check and the
mistake is caught). The same grade from the command line, in a child process:
``kinsim grade ik examples/grade_my_ik.py:my_ik --robot puma560``.
"""

from __future__ import annotations

import sys

import numpy as np

from kinsim import Robot
from kinsim.testing import assert_ik_valid


def my_ik(robot: Robot, target: np.ndarray, q_ref: np.ndarray) -> np.ndarray | None:
    """One answer nearest ``q_ref`` within the joint limits, or None."""
    sol = robot.ik(target, q_ref=q_ref)
    return sol.q[0] if sol.reachable and len(sol.q) else None


def my_ik_in_degrees(robot: Robot, target: np.ndarray, q_ref: np.ndarray) -> np.ndarray | None:
    """The same answer, returned in degrees by mistake."""
    q = my_ik(robot, target, q_ref)
    return None if q is None else np.degrees(q)


def main() -> int:
    report = assert_ik_valid(my_ik, "puma560", samples=100)
    print("\n".join(report.lines()))
    try:
        assert_ik_valid(my_ik_in_degrees, "puma560", samples=100)
    except AssertionError as failed:
        text = str(failed)
        first = next(line.strip() for line in text.splitlines() if "FAIL" in line)
        hint = text[text.index("hint = ") + 7 :].splitlines()[0] if "hint = " in text else ""
        print(f"my_ik_in_degrees: {text.splitlines()[-1]}")
        print(f"  first failed check: {first}")
        print(f"  named mistake: {hint}")
        if hint:
            print("grade: my_ik passes, the mistake is caught and named")
            return 0
    print("grade: the mistake was NOT caught")
    return 1


if __name__ == "__main__":
    sys.exit(main())
