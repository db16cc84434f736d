"""IK functions that never give a usable answer, each in its own way (those a child
process is needed for: hangs, crashes, exits), and two that do (:func:`ik_kinsim`, and
:func:`ik_kinsim_half`, which fails the first half of a path).

Used by ``tests/hostile/corpus_verdict.py``: a scenario that expects ``unreachable`` must
not pass on the word of any of them."""

from __future__ import annotations

import ctypes
import os
import time


def ik_kinsim(robot, target, q_ref):
    """kinsim's own IK: the nearest solution within the limits, None if there is none."""
    sol = robot.ik(target, q_ref=q_ref)
    return sol.q[0] if sol.reachable else None


def ik_kinsim_half(robot, target, q_ref):
    """kinsim's answer for targets beyond x = 0.7 m, None for the others."""
    return ik_kinsim(robot, target, q_ref) if target[0, 3] > 0.7 else None


def ik_none(robot, target, q_ref):
    return None


def ik_hangs(robot, target, q_ref):
    time.sleep(300)


def ik_segfaults(robot, target, q_ref):
    ctypes.string_at(0)


def ik_os_exit(robot, target, q_ref):
    os._exit(0)
