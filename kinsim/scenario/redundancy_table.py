"""A scenario's use of a 7-joint arm's redundancy (:mod:`kinsim.ik.redundancy.redundant`).

* ``[ik] redundancy = N``: each target is solved at ``N`` values of the redundant joint
  spread over its range, every branch at every value a column
  (:class:`~kinsim.ik.redundant_path.RedundantRobot`): the IK policy chooses among the
  whole solution set (``collision_free``: the nearest solution clear of the obstacles).
* ``[path] kind = "self_motion"``: the tool held at ``pose`` while the redundant joint
  moves from ``range[0]`` to ``range[1]`` (the file's angle unit) with the path's time
  scaling, the other six joints solved in closed form at every sample.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from kinsim.ik.redundancy.redundant import redundancy
from kinsim.ik.redundant_path import RedundantRobot
from kinsim.model.bounds import MAX_REDUNDANCY_VALUES
from kinsim.model.chain import SerialChain
from kinsim.model.mechanism import Mechanism
from kinsim.scenario.context import Context


def _needs(ctx: Context, field: str) -> SerialChain:
    mech = ctx.mechanism
    chain = mech.chain
    if chain is None or redundancy(chain) is None:
        raise ctx.f.fail(
            field,
            f"needs a 7-joint arm whose first or last joint, held, leaves a closed form (the "
            f"Panda's q7); {mech.name} has none",
        )
    return chain


def self_motion_branches(ctx: Context) -> tuple[str, ...]:
    """The branches of the six joints solved at each value of the redundant one."""
    red = redundancy(_needs(ctx, "ik.branch"))
    assert red is not None
    return tuple(red.binding.labels)


def parse_redundancy(ctx: Context, ik: dict[str, Any]) -> Mechanism:
    """The mechanism, solved over its self-motion with ``ik.redundancy``."""
    if "redundancy" not in ik:
        return ctx.mechanism
    robot = _needs(ctx, "ik.redundancy")
    n = ctx.f.number(
        ik["redundancy"], "ik.redundancy", integer=True, within=(2, MAX_REDUNDANCY_VALUES)
    )
    red = redundancy(robot)
    assert red is not None
    lo, hi = robot.limits[red.joint]
    return RedundantRobot(robot.table, np.linspace(lo, hi, int(n)), robot.source)


def parse_self_motion(ctx: Context, p: dict[str, Any]) -> dict[str, Any]:
    """``[path] kind = "self_motion"``: the pose and the redundant joint's range."""
    robot = _needs(ctx, "path.kind")
    red = redundancy(robot)
    assert red is not None
    f = ctx.f
    a, b = f.vector(p["range"], "path.range", 2)
    lo, hi = robot.limits[red.joint]
    values = []
    for i, v in enumerate((a, b)):
        x = f.angle(v, f"path.range[{i}]")
        if not lo <= x <= hi:
            raise f.fail(
                f"path.range[{i}]",
                f"expected a value of {red.name} within its limits "
                f"[{lo / f.angle_factor:.6g}, {hi / f.angle_factor:.6g}] {f.angle_unit}, "
                f"got {v!r}",
            )
        values.append(x)
    return {"poses": (ctx.pose(p["pose"], "path.pose"),), "sweep": tuple(values)}
