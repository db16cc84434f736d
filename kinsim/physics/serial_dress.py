"""What a serial arm stands on and holds, drawn around its links (visual geoms only: no
mass, no contacts): where frame 0 is mounted (:func:`stand`), the pedestal or base
housing from the floor to it, and the flange and a two-finger tool at the tool frame.
Used by :mod:`kinsim.physics.serial_model`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from kinsim.model.chain import SerialChain
from kinsim.model.transforms import FloatArray


def link_radius(robot: SerialChain) -> float:
    """Capsule radius [m] scaled to the robot's size."""
    # Rounded: the geometry need not be exact, and short numbers keep the files readable.
    return round(float(np.clip(0.04 * robot.reach, 0.01, 0.05)), 3)


@dataclass(frozen=True)
class Stand:
    """Where a serial arm stands: the floor and what holds frame 0 above it.

    Attributes:
        height: Frame 0's height above the floor [m].
        own_base: The first link rises from frame 0 along its z axis (a Panda, a UR
            arm): frame 0 is the mounting face and stands on the floor. Otherwise
            (frame 0 at the shoulder, a PUMA) a pedestal carries it.
    """

    height: float
    own_base: bool


def stand(robot: SerialChain) -> Stand:
    """Frame 0's mounting: on the floor when the arm has its own base, else on a pedestal
    of about two thirds of the arm's reach (the PUMA 560's is 0.66 m)."""
    radius = link_radius(robot)
    first = robot.table.to_modified().rows[0]
    own = first.alpha == 0.0 and first.a == 0.0 and first.d >= 2.0 * radius
    return Stand(0.0 if own else max(round(0.65 * robot.reach, 2), round(4.0 * radius, 3)), own)


def floor_height(robot: SerialChain) -> float:
    """The floor's height in the world: frame 0's less its :func:`stand`'s (on a pedestal or
    on its own base)."""
    return float(robot.table.to_modified().base.matrix[2, 3]) - stand(robot).height


PEDESTAL = ("pedestal", "pedestal_foot")
"""The pedestal's geoms: its column and its foot plate (in the base body)."""
PEDESTAL_RADIUS = 1.6
"""The column's radius in link radii."""


def add_pedestal(
    base: Any, world_T_base: FloatArray, floor_z: float, mount: Stand, first: FloatArray, r: float
) -> None:
    """Visual geoms in the base body: a column from the floor to frame 0 (or the base
    housing of an arm on its own base) and a foot plate on the floor."""
    base_T_world = np.linalg.inv(world_T_base)
    origin = world_T_base[:3, 3]

    def local(z: float) -> list[float]:
        p = base_T_world @ np.array([origin[0], origin[1], z, 1.0])
        return [round(float(v), 9) + 0.0 for v in p[:3]]

    top = (
        floor_z + mount.height if not mount.own_base else floor_z + min(float(first[2, 3]), 3.0 * r)
    )
    base.add(
        "geom",
        dclass="pedestal",
        type="cylinder",
        size=[round(PEDESTAL_RADIUS * r, 4)],
        fromto=[*local(floor_z), *local(top)],
        name=PEDESTAL[0],
    )
    base.add(
        "geom",
        dclass="pedestal",
        type="cylinder",
        size=[round(3.0 * r, 4)],
        fromto=[*local(floor_z), *local(floor_z + round(0.4 * r, 4))],
        name=PEDESTAL[1],
    )


def add_flange(body: Any, body_T_tool: FloatArray, r: float) -> None:
    """A flange at the tool frame (a disc across its z axis) and a two-finger tool."""

    def at(p: list[float]) -> list[float]:
        q = body_T_tool @ np.array([*p, 1.0])
        return [round(float(v), 9) + 0.0 for v in q[:3]]

    t = round(0.3 * r, 4)
    body.add(
        "geom",
        dclass="tool",
        type="cylinder",
        size=[round(1.2 * r, 4)],
        fromto=[*at([0.0, 0.0, -0.5 * t]), *at([0.0, 0.0, 0.5 * t])],
        name="flange",
    )
    for side, y in (("left", 0.6 * r), ("right", -0.6 * r)):
        body.add(
            "geom",
            dclass="tool",
            type="capsule",
            size=[round(0.22 * r, 4)],
            fromto=[*at([0.0, y, 0.5 * t]), *at([0.0, y, 2.2 * r])],
            name=f"finger_{side}",
        )
