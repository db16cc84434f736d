"""How a recording draws things: MuJoCo geoms as Rerun shapes, whole paths told apart,
the size of a mechanism's joint geometry."""

from __future__ import annotations

from typing import Any

import numpy as np
import rerun as rr

from kinsim.model.transforms import FloatArray
from kinsim.physics.geoms import Geom
from kinsim.physics.serial_dress import PEDESTAL
from kinsim.recording.layout import PATH_COLORS, Scale

_PLANE_HALF_EXTENT = 2.0  # [m] drawn size of an infinite MuJoCo plane (size 0)


def joint_radius(geoms: tuple[Geom, ...]) -> float:
    """The largest radius [m] of the spheres, capsules and cylinders of the links: not of
    the pedestal, its foot plate or the floor (a base plate would scale every frame's axes
    and the camera's margin to itself)."""
    radii = [
        g.size[0]
        for g in geoms
        if g.body and g.kind in ("sphere", "capsule", "cylinder") and g.name not in PEDESTAL
    ]
    return float(max(radii, default=0.0))


def path_style(name: str, xyz: FloatArray, scale: Scale) -> Any:
    """A whole path drawn so the three tell apart where they coincide: the target as
    sparse red dots, the command as a wide blue dashed line, the simulated as a thin solid
    green line that shows through the dashes."""
    finite = xyz[np.isfinite(xyz).all(axis=1)]
    length = float(np.linalg.norm(np.diff(finite, axis=0), axis=1).sum()) if len(finite) else 0.0
    if name == "target":
        # Dots six radii apart along the path, so the lines show between them.
        radius = 1.5 * scale.line
        step = max(1, round(len(xyz) * 6 * radius / length)) if length > 0 else 1
        return rr.Points3D(xyz[::step], colors=[PATH_COLORS[name]], radii=[radius])
    if name == "tool_sim":
        return rr.LineStrips3D([xyz], colors=[PATH_COLORS[name]], radii=[0.8 * scale.line])
    # Dashes and gaps of ~8 line widths along the path.
    dash = max(1, round(len(xyz) * 16 * scale.line / length) if length > 0 else len(xyz))
    starts = range(0, max(len(xyz) - 1, 1), 2 * dash)
    strips = [xyz[i : i + dash + 1] for i in starts]
    return rr.LineStrips3D(strips, colors=[PATH_COLORS[name]], radii=[1.6 * scale.line])


def shape(g: Geom) -> Any:
    """The Rerun archetype drawing one geom in its own frame (no label: the frames carry
    the names)."""
    rgba = [round(255 * c) for c in g.rgba]
    style: dict[str, Any] = {"colors": [rgba], "fill_mode": "solid"}
    s = g.size
    if g.kind == "box":
        return rr.Boxes3D(half_sizes=[s], **style)
    if g.kind == "plane":
        hx = s[0] or _PLANE_HALF_EXTENT
        hy = s[1] or _PLANE_HALF_EXTENT
        return rr.Boxes3D(half_sizes=[(hx, hy, 0.0)], **style)
    if g.kind == "sphere":
        return rr.Ellipsoids3D(half_sizes=[(s[0], s[0], s[0])], **style)
    if g.kind == "ellipsoid":
        return rr.Ellipsoids3D(half_sizes=[s], **style)
    if g.kind == "cylinder":
        return rr.Cylinders3D(lengths=[2 * s[1]], radii=[s[0]], **style)
    # Rerun's capsule runs from z = 0 to z = length; MuJoCo's is centred on the frame.
    return rr.Capsules3D(
        lengths=[2 * s[1]], radii=[s[0]], translations=[(0.0, 0.0, -s[1])], **style
    )
