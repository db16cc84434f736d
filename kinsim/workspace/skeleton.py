"""A mechanism at home as line strips in the world: what a workspace picture draws it as."""

from __future__ import annotations

import numpy as np

from kinsim.ik.robot import Robot
from kinsim.model.fivebar import FiveBar, fivebar_points
from kinsim.model.mechanism import Mechanism
from kinsim.model.quadruped import Quadruped, quadruped_ik
from kinsim.model.transforms import FloatArray


def _world(mech: Mechanism, xy: FloatArray) -> FloatArray:
    """World points ``(k, 3)`` of task-plane points ``(k, 2)``."""
    frame = mech.task_frame
    p = np.column_stack([xy, np.zeros(len(xy))])
    out: FloatArray = p @ frame[:3, :3].T + frame[:3, 3]
    return out


def home_skeleton(mech: Mechanism) -> list[FloatArray]:
    """Line strips ``(k, 3)`` [m] through the joints of ``mech`` at its home configuration:
    a serial arm's DH frame origins and tool point; a linkage's bars."""
    if isinstance(mech, FiveBar):
        pts = fivebar_points(mech, mech.home_angles())
        return [
            _world(mech, np.array([pts["O"], pts["B"], pts["E"]])),
            _world(mech, np.array([pts["D"], pts["C"], pts["A"]])),
        ]
    if isinstance(mech, Quadruped):
        sol = quadruped_ik(mech, np.array([mech.home]))
        k = sol.branches.index(f"{mech.rear.knee}/{mech.front.knee}")
        hips, knees = sol.hips[0], sol.knees[0, k]
        feet = np.array([mech.rear.foot, mech.front.foot])
        return [_world(mech, hips)] + [
            _world(mech, np.array([hips[i], knees[i], feet[i]])) for i in range(2)
        ]
    if isinstance(mech, Robot):
        home = mech.home_config()
        frames = mech.fk_all(home)[:, :3, 3]
        return [np.vstack([frames, mech.fk(home)[:3, 3]])]
    raise TypeError(f"no skeleton for {type(mech).__name__}")
