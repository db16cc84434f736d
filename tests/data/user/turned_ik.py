"""An IK function that reaches every target's point with the tool turned about its own z
axis: right position, wrong orientation (kinsim's own IK of the turned target)."""

from __future__ import annotations

import math

import numpy as np

TURN = math.radians(10.0)


def ik_turned(robot, target, q_ref):
    turn = np.eye(4)
    c, s = math.cos(TURN), math.sin(TURN)
    turn[:2, :2] = [[c, -s], [s, c]]
    sol = robot.ik(target @ turn, q_ref=q_ref)
    return sol.q[0] if sol.reachable else None
