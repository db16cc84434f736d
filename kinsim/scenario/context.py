"""What every table parser of one scenario file shares: its fields, units and mechanism."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from kinsim.model.bounds import MAX_JOINT_ANGLE, MAX_LENGTH
from kinsim.model.fields import Fields
from kinsim.model.mechanism import Mechanism
from kinsim.model.transforms import pose_from_xyz_rpy

Pose = tuple[tuple[float, ...], ...]


@dataclass(frozen=True)
class Context:
    """The field reader of one file (its units read) and the mechanism it moves."""

    f: Fields
    mechanism: Mechanism

    def config(self, value: Any, at: str, *, within_limits: bool = True) -> tuple[float, ...]:
        """A configuration (joint vector) in SI units, each value within its range."""
        f = self.f
        prismatic = self.mechanism.config_prismatic
        limits = self.mechanism.config_limits
        vec = f.vector(value, at, len(prismatic))
        out = []
        for i, (v, p) in enumerate(zip(vec, prismatic, strict=True)):
            if p:
                x = f.length(v, f"{at}[{i}]", bound=MAX_LENGTH)
                unit, factor = f.length_unit, f.length_factor
            else:
                x = f.angle(v, f"{at}[{i}]", bound=MAX_JOINT_ANGLE)
                unit, factor = f.angle_unit, f.angle_factor
            lo, hi = (float(b) for b in limits[i])
            # Round-off of a limit written in degrees is not outside it.
            slack = 1e-12 * max(1.0, abs(lo), abs(hi))
            if within_limits and not lo - slack <= x <= hi + slack:
                raise f.fail(
                    f"{at}[{i}]",
                    f"expected a value within the joint's limits [{lo / factor:.6g}, "
                    f"{hi / factor:.6g}] {unit}, got {v!r}",
                )
            out.append(float(np.clip(x, lo, hi)) if within_limits else x)
        return tuple(out)

    def pose(self, value: Any, at: str, need_rpy: bool = True) -> Pose:
        """A ``{xyz, rpy}`` table as a 4x4 pose."""
        f = self.f
        t = f.table(value, at)
        f.keys(t, at, ("xyz", "rpy") if need_rpy else ("xyz",), () if need_rpy else ("rpy",))
        xyz = f.lengths(t["xyz"], f"{at}.xyz", 3)
        rpy = f.angles(t.get("rpy", [0.0, 0.0, 0.0]), f"{at}.rpy", 3)
        return as_tuple(pose_from_xyz_rpy(xyz, rpy))

    def samples(self, duration: float, timestep: float) -> int:
        """Number of time samples of a path of ``duration`` [s]."""
        return round(duration / timestep) + 1

    def first_judged(self, settle: float, timestep: float) -> int:
        """Index of the first sample at or after ``settle`` [s]."""
        return math.ceil(settle / timestep - 1e-9)


def as_tuple(m: Any) -> Pose:
    """A matrix as nested tuples of floats (frozen dataclasses hold no arrays)."""
    return tuple(tuple(float(x) for x in row) for row in np.asarray(m, dtype=float))
