"""The ``[limits]`` table of a scenario file: joint speed, acceleration and jerk limits the
commanded trajectory must keep to.

Each of ``velocity``, ``acceleration`` and ``jerk`` is ``"model"`` (the robot's published
limits from its model file, :attr:`SerialChain.rate_limits`), one number for every joint,
or an array of one number per joint, in the file's angle unit (length unit for a
prismatic joint) per s, s^2, s^3. A kind not given is not judged; ``"model"`` for a robot
that publishes nothing for a kind is refused (nothing would be judged).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from kinsim.model.bounds import MAX_JOINT_RATES
from kinsim.scenario.context import Context

KINDS = (("velocity", "/s"), ("acceleration", "/s^2"), ("jerk", "/s^3"))


def parse_limits(ctx: Context, table: dict[str, Any]) -> tuple[tuple[float, ...], ...] | None:
    """``[limits]``: ``(dof, 3)`` limits [SI] (``inf`` where not judged), or None."""
    f = ctx.f
    f.keys(table, "limits", (), tuple(k for k, _ in KINDS))
    if not table:
        return None
    chain = ctx.mechanism.chain
    if chain is None:
        raise f.fail("limits", "joint rate limits apply to serial robots")
    out = np.full((chain.dof, 3), math.inf)
    for k, (kind, per) in enumerate(KINDS):
        if kind not in table:
            continue
        field = f"limits.{kind}"
        value = table[kind]
        if value == "model":
            published = chain.rate_limits[:, k]
            if not np.isfinite(published).any():
                raise f.fail(field, f"{chain.name}'s model file publishes no joint {kind} limit")
            out[:, k] = published
            continue
        values = value if isinstance(value, list) else [value] * chain.dof
        if len(values) != chain.dof:
            raise f.fail(field, f"expected 'model', a number or {chain.dof} numbers")
        for j, v in enumerate(values):
            at = f"{field}[{j}]" if isinstance(value, list) else field
            prismatic = bool(chain.prismatic[j])
            factor = f.length_factor if prismatic else f.angle_factor
            unit = (f.length_unit if prismatic else f.angle_unit) + per
            if isinstance(v, str):
                raise f.fail(at, f"expected 'model' or a positive number in {unit}, got {v!r}")
            out[j, k] = f.ranged(v, at, MAX_JOINT_RATES[k], factor, unit, True)
    return tuple(tuple(float(x) for x in row) for row in out)
