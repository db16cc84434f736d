"""IK functions that never give a usable answer, each in its own way, and two that do
(:func:`ik_kinsim`, and :func:`ik_kinsim_half`, which fails the first half of a path).

Used by ``tests/hostile/test_corpus_verdict.py``: a scenario that expects ``unreachable``
must not pass on the word of any of them."""

from __future__ import annotations

import ctypes
import os
import sys
import time

import numpy as np


def ik_kinsim(robot, target, q_ref):
    """kinsim's own IK: the nearest solution within the limits, None if there is none."""
    sol = robot.ik(target, q_ref=q_ref)
    return sol.q[0] if sol.reachable else None


def ik_kinsim_half(robot, target, q_ref):
    """kinsim's answer for targets beyond x = 0.7 m, None for the others."""
    return ik_kinsim(robot, target, q_ref) if target[0, 3] > 0.7 else None


def ik_none(robot, target, q_ref):
    return None


def ik_raises(robot, target, q_ref):
    raise ValueError("no idea")


def ik_hangs(robot, target, q_ref):
    time.sleep(300)


def ik_segfaults(robot, target, q_ref):
    ctypes.string_at(0)


def ik_os_exit(robot, target, q_ref):
    os._exit(0)


def ik_sys_exit(robot, target, q_ref):
    sys.exit(0)


def ik_interrupt(robot, target, q_ref):
    raise KeyboardInterrupt


def ik_nan(robot, target, q_ref):
    return np.full(robot.dof, np.nan)


def ik_inf(robot, target, q_ref):
    return np.full(robot.dof, np.inf)


def ik_huge(robot, target, q_ref):
    return np.full(robot.dof, 1e300)


def ik_wrong_length(robot, target, q_ref):
    return np.zeros(robot.dof + 1)


def ik_matrix(robot, target, q_ref):
    return target


def ik_text(robot, target, q_ref):
    return "the answer"


def ik_complex(robot, target, q_ref):
    return np.zeros(robot.dof) + 1j


def ik_outside_limits(robot, target, q_ref):
    """Right poses, every joint a turn outside its limits."""
    q = ik_kinsim(robot, target, q_ref)
    return None if q is None else np.asarray(q) + 4 * np.pi


def ik_mutates(robot, target, q_ref):
    """Writes its answer into the target and returns None."""
    target[:] = 0.0
    q_ref[:] = np.nan
    return
