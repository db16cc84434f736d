"""The primitive geometry of a compiled MuJoCo model, as plain records for the recorder."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from kinsim.errors import ParameterError
from kinsim.physics.engine import mujoco

GEOM_KINDS = ("plane", "sphere", "capsule", "ellipsoid", "cylinder", "box")


@dataclass(frozen=True)
class Geom:
    """Static geometry attached to a body (MuJoCo geom semantics).

    Attributes:
        body: Name of the body it is attached to; ``""`` for the world.
        kind: ``"plane" | "sphere" | "capsule" | "ellipsoid" | "cylinder" | "box"``.
        size: MuJoCo ``geom_size`` [m]: radius / (radius, half-length) / half-sizes.
        pos: Position in the body frame [m].
        quat: Orientation in the body frame, unit quaternion ``wxyz``.
        rgba: Colour, each channel in [0, 1].
        name: The geom's name, ``""`` if it has none.
    """

    body: str
    kind: str
    size: tuple[float, float, float]
    pos: tuple[float, float, float] = (0.0, 0.0, 0.0)
    quat: tuple[float, float, float, float] = (1.0, 0.0, 0.0, 0.0)
    rgba: tuple[float, float, float, float] = (0.7, 0.7, 0.7, 1.0)
    name: str = ""

    def __post_init__(self) -> None:
        if self.kind not in GEOM_KINDS:
            raise ParameterError(
                "Geom.kind", f"expected one of {', '.join(GEOM_KINDS)}, got {self.kind!r}"
            )


_MJ_GEOM_KINDS = {
    "mjGEOM_PLANE": "plane",
    "mjGEOM_SPHERE": "sphere",
    "mjGEOM_CAPSULE": "capsule",
    "mjGEOM_ELLIPSOID": "ellipsoid",
    "mjGEOM_CYLINDER": "cylinder",
    "mjGEOM_BOX": "box",
}


def geoms_from_model(model: Any) -> tuple[Geom, ...]:
    """The primitive geoms of a compiled ``mujoco.MjModel`` (meshes and height fields skipped).

    Args:
        model: A compiled MuJoCo model.

    Returns:
        One :class:`Geom` per primitive geom, in model order; ``body`` is ``""`` for the world.
    """
    kinds = {int(getattr(mujoco.mjtGeom, k)): v for k, v in _MJ_GEOM_KINDS.items()}
    out: list[Geom] = []
    for i in range(model.ngeom):
        kind = kinds.get(int(model.geom_type[i]))
        if kind is None:
            continue
        body_id = int(model.geom_bodyid[i])
        out.append(
            Geom(
                body="" if body_id == 0 else model.body(body_id).name,
                kind=kind,
                size=_floats3(model.geom_size[i]),
                pos=_floats3(model.geom_pos[i]),
                quat=_floats4(model.geom_quat[i]),
                rgba=_floats4(model.geom_rgba[i]),
                name=model.geom(i).name,
            )
        )
    return tuple(out)


def _floats3(v: Any) -> tuple[float, float, float]:
    return (float(v[0]), float(v[1]), float(v[2]))


def _floats4(v: Any) -> tuple[float, float, float, float]:
    return (float(v[0]), float(v[1]), float(v[2]), float(v[3]))
