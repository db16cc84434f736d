"""FK and IK functions with the mistakes ``kinsim grade`` must name, and worse."""

from __future__ import annotations

import time

import numpy as np


def fk_without_tool(robot, q):
    """The DH frame n, not the tool (the tool transform is forgotten)."""
    return robot.fk_all(q)[-1]


def fk_raises(robot, q):
    return 1 / 0


def fk_hangs(robot, q):
    while True:
        time.sleep(0.01)


def fk_text(robot, q):
    print("not a pose")
    return "a pose, honestly"


def fk_3x4(robot, q):
    return robot.fk(q)[:3]


def fk_nan(robot, q):
    return np.full((4, 4), np.nan)


def fk_exits(robot, q):
    raise SystemExit(3)


def ik_kinsim(robot, target, q_ref):
    """kinsim's own IK: the nearest solution within the limits, None if there is none."""
    sol = robot.ik(target, q_ref=q_ref)
    return sol.q[0] if sol.reachable else None


def ik_degrees(robot, target, q_ref):
    """Right solutions, handed back in degrees."""
    q = ik_kinsim(robot, target, q_ref)
    return None if q is None else np.degrees(q)


def ik_always_zero(robot, target, q_ref):
    """Claims the zero configuration for every target, reachable or not."""
    return np.zeros(robot.dof)


def ik_wrapped_out(robot, target, q_ref):
    """Right poses, but the first joint moved a turn outside its limits."""
    q = ik_kinsim(robot, target, q_ref)
    if q is None:
        return None
    q = np.array(q)
    q[0] += 2 * np.pi if q[0] < 0 else -2 * np.pi
    return q


def ik_wrong_length(robot, target, q_ref):
    return [0.0, 1.0]


NOT_A_FUNCTION = 42
