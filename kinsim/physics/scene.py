"""``models/<name>/scene.xml``: the model at home, framed by an overview camera and lit.

The camera is placed from the model itself: it is compiled, set to its ``home`` keyframe,
and the corners of every visible geom's bounding box (floor excluded) are projected through
a camera at a fixed azimuth and elevation; the camera looks at the centre of the projected
box and stands back until the box's larger side spans :data:`FILL` of the frame (aspect
:data:`ASPECT`). The robot then fills a large part of the picture without touching its
border, whatever its size (tests/physics/test_scenes.py renders every scene to check).

Light: MuJoCo's headlight dimmed plus one directional key light from the camera's side and
above, casting shadows; with the matte ``robot`` material no surface saturates.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from kinsim.model.transforms import FloatArray
from kinsim.physics.engine import compile_model, mujoco
from kinsim.physics.xml import FLOOR

AZIMUTH = -50.0
"""Camera azimuth [deg] (MuJoCo's convention: about world z, 0 looks along +x)."""
ELEVATION = -22.0
"""Camera elevation [deg] (negative: looking down)."""
PLANE_AZIMUTH = -75.0
"""Azimuth [deg] for a mechanism in a vertical x-z plane: nearly square on to it."""
FLAT_ELEVATION = -50.0
"""Elevation [deg] for an arm that moves in a horizontal plane: from high above it."""
FOVY = 45.0
"""Vertical field of view [deg] (MuJoCo's default)."""
ASPECT = 4.0 / 3.0
"""Width / height of the frame the camera is fitted for (wider frames only gain margin)."""
FILL = 0.88
"""Fraction of the frame's half-width or half-height the robot's box reaches."""


@dataclass(frozen=True)
class Camera:
    """An overview camera: position [m], its right and up axes (MuJoCo ``xyaxes``), the
    point it looks at [m] and its distance from it [m]."""

    pos: FloatArray
    right: FloatArray
    up: FloatArray
    center: FloatArray
    distance: float


def visible_points(model: Any, data: Any) -> FloatArray:
    """``(8 k, 3)`` world corners of the bounding boxes of the visible geoms (groups 0-2)
    but the floor, at the state of ``data`` (kinematics computed)."""
    floor = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, FLOOR)
    signs = np.array(np.meshgrid([-1, 1], [-1, 1], [-1, 1], indexing="ij")).reshape(3, -1).T
    out = []
    for g in range(model.ngeom):
        if g == floor or model.geom_group[g] > 2 or model.geom_rgba[g, 3] == 0:
            continue
        centre, half = model.geom_aabb[g, :3], model.geom_aabb[g, 3:]
        local = centre + signs * half
        rot = data.geom_xmat[g].reshape(3, 3)
        out.append(local @ rot.T + data.geom_xpos[g])
    return np.concatenate(out)


def _axes(azimuth: float, elevation: float) -> tuple[FloatArray, FloatArray, FloatArray]:
    az, el = math.radians(azimuth), math.radians(elevation)
    forward = np.array([math.cos(el) * math.cos(az), math.cos(el) * math.sin(az), math.sin(el)])
    right = np.cross(forward, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, forward)
    return forward, right, up


def _ndc(points: FloatArray, pos: FloatArray, axes: tuple[FloatArray, ...]) -> FloatArray:
    """``(k, 2)`` normalised image coordinates (-1..1 across the frame) of points."""
    forward, right, up = axes
    v = points - pos
    depth = v @ forward
    ty = math.tan(math.radians(FOVY) / 2)
    return np.stack([(v @ right) / (depth * ty * ASPECT), (v @ up) / (depth * ty)], axis=-1)


def fit_camera(
    points: FloatArray, azimuth: float = AZIMUTH, elevation: float = ELEVATION
) -> Camera:
    """The camera at ``azimuth``, ``elevation`` [deg] whose frame holds ``points``
    centred, the larger side of their box at :data:`FILL` of the frame."""
    axes = _axes(azimuth, elevation)
    forward, right, up = axes
    lo, hi = points.min(axis=0), points.max(axis=0)
    center = 0.5 * (lo + hi)
    size = float(np.linalg.norm(hi - lo))
    distance = 2.0 * size
    for _ in range(6):
        # Stand back until the box fits, then re-centre on it; both converge in a few rounds.
        near, far = 0.05 * size, 50.0 * size
        for _ in range(60):
            distance = 0.5 * (near + far)
            ndc = _ndc(points, center - distance * forward, axes)
            if np.any(ndc.max(axis=0) - ndc.min(axis=0) > 2 * FILL) or np.any(
                (points - (center - distance * forward)) @ forward <= 0
            ):
                near = distance
            else:
                far = distance
        distance = far
        ndc = _ndc(points, center - distance * forward, axes)
        mid = 0.5 * (ndc.max(axis=0) + ndc.min(axis=0))
        ty = math.tan(math.radians(FOVY) / 2)
        center = center + distance * (mid[0] * ty * ASPECT * right + mid[1] * ty * up)
    return Camera(center - distance * forward, right, up, center, distance)


def home_data(model: Any) -> Any:
    """``mujoco.MjData`` at the model's first keyframe (``home``), kinematics computed."""
    data = mujoco.MjData(model)
    if model.nkey:
        mujoco.mj_resetDataKeyframe(model, data, 0)
    mujoco.mj_forward(model, data)
    return data


def scene_xml(
    name: str, model_text: str, azimuth: float = AZIMUTH, elevation: float = ELEVATION
) -> str:
    """The text of ``models/<name>/scene.xml`` for the model text ``model_text``, the
    camera at ``azimuth`` and ``elevation`` [deg]."""
    model = compile_model(model_text, name)
    data = home_data(model)
    cam = fit_camera(visible_points(model, data), azimuth, elevation)
    forward = cam.center - cam.pos
    forward /= np.linalg.norm(forward)
    # The key light comes from the camera's left, above: it lights the faces the camera sees.
    key = forward + 0.8 * cam.right - 1.2 * np.array([0.0, 0.0, 1.0])
    key /= np.linalg.norm(key)
    light_pos = cam.center - 2.0 * cam.distance * key
    return f"""<!-- Generated by `kinsim build`; do not edit. -->
<mujoco model="{name} scene">
  <include file="{name}.xml"/>
  <statistic center="{_fmt(cam.center)}" extent="{_fmt_one(cam.distance / 1.5)}"/>
  <visual>
    <headlight diffuse="0.35 0.35 0.35" ambient="0.25 0.25 0.25" specular="0 0 0"/>
    <global azimuth="{_fmt_one(azimuth)}" elevation="{_fmt_one(elevation)}"
      fovy="{_fmt_one(FOVY)}"/>
    <quality shadowsize="4096"/>
  </visual>
  <asset>
    <texture type="skybox" builtin="gradient" rgb1="0.3 0.5 0.7" rgb2="0 0 0"
      width="512" height="3072"/>
  </asset>
  <worldbody>
    <light name="key" pos="{_fmt(light_pos)}" dir="{_fmt(key)}" directional="true"
      diffuse="0.55 0.55 0.55" specular="0.1 0.1 0.1" castshadow="true"/>
    <camera name="overview" pos="{_fmt(cam.pos)}" xyaxes="{_fmt(cam.right)} {_fmt(cam.up)}"
      fovy="{_fmt_one(FOVY)}"/>
  </worldbody>
</mujoco>
"""


def _fmt_one(v: float) -> str:
    text = repr(round(float(v), 6) + 0.0)
    return text[:-2] if text.endswith(".0") else text


def _fmt(v: Any) -> str:
    return " ".join(_fmt_one(x) for x in np.asarray(v, dtype=float))
