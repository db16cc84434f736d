"""MJCF text: full-precision floats, scene files, servo gains; shared by every model kind.

Floats are written as their shortest exact decimal (a double reads back bit for bit),
angles in radians; servo gains are rounded to 6 digits (:func:`servo_gains`) so that the
committed files are identical on every platform.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from typing import Any

import numpy as np

from kinsim.model.transforms import FloatArray
from kinsim.physics.settings import SimSettings


@dataclass(frozen=True)
class Servos:
    """The position servos a model builder wrote, and the inertia it tuned them for.

    Attributes:
        joints: The driven joints, in actuator order.
        inertia: ``(nact,)`` the inertia each servo was tuned for [kg m^2 or kg] (before
            the gains were rounded): the harness's feed-forward uses it.
    """

    joints: tuple[str, ...]
    inertia: FloatArray


@dataclass(frozen=True)
class Built:
    """A generated model: the ``dm_control.mjcf`` root element and its servos."""

    root: Any
    servos: Servos


def round_gain(value: float) -> float:
    """Six significant digits: gains come from a compiled inertia, whose last bits may
    differ between platforms; rounding keeps the generated files identical everywhere."""
    return float(f"{value:.6g}")


GRAVITY = 9.81
"""Gravity [m/s^2] along world -z, where :attr:`SimSettings.gravity` is on."""


def gravity_vector(settings: SimSettings) -> list[float]:
    """The model's gravity [m/s^2] under ``settings``."""
    return [0.0, 0.0, -GRAVITY if settings.gravity else 0.0]


def add_options(root: Any, settings: SimSettings) -> None:
    """A model's ``<option>`` and ``<compiler>``: timestep, integrator and gravity of
    ``settings``, angles in radians (what :meth:`kinsim.physics.harness.Simulation.with_settings`
    sets on a compiled model instead)."""
    root.compiler.angle = "radian"
    root.compiler.autolimits = "true"
    root.option.timestep = settings.timestep
    root.option.integrator = settings.integrator
    root.option.gravity = gravity_vector(settings)


def servo_gains(inertia: float, bandwidth: float, dampratio: float) -> tuple[float, float]:
    """A position servo's ``kp = I w^2`` and ``kv = 2 zeta I w``, each rounded
    (:func:`round_gain`), for the inertia ``I`` it is tuned for: what every model builder
    writes, and what :meth:`kinsim.physics.harness.Simulation.with_settings` sets on a compiled
    model (the file's text reads back as the same doubles)."""
    w = bandwidth
    return round_gain(inertia * w * w), round_gain(2.0 * dampratio * inertia * w)


_FLOAT = re.compile(r"(?<![\w.])-?\d+\.\d*(?:e[-+]?\d+)?(?![\w.])")


def _shortest(match: re.Match[str]) -> str:
    """Shortest decimal that reads back as the same double (``repr``)."""
    value = float(match.group(0))
    text = repr(value + 0.0)
    return text[:-2] if text.endswith(".0") else text


def to_xml(root: Any) -> str:
    """MJCF text at full precision: every float printed as its shortest exact decimal."""
    text = root.to_xml_string(precision=17, zero_threshold=0.0)
    return _FLOAT.sub(_shortest, str(text))


FLOOR = "floor"
FEEDFORWARD = "_feedforward"
"""Suffix of the motor actuator that carries a driven joint's feed-forward torque."""
"""Name of the floor geom every generated model carries (drawn, never colliding)."""


def add_materials(root: Any) -> None:
    """The materials of a generated model: ``robot`` (matte: little specular, so a link
    facing the light is not washed out) and the floor's checker."""
    root.asset.add("material", name="robot", specular=0.15, shininess=0.2, reflectance=0.0)
    root.asset.add(
        "texture",
        type="2d",
        name="groundplane",
        builtin="checker",
        mark="edge",
        # MuJoCo multiplies the texture by the floor's rgba (the colour the recordings
        # draw it in): checker 0.2 0.3 0.4 / 0.1 0.2 0.3 as drawn, grid lines in the rgba.
        rgb1=[0.5, 0.666667, 0.8],
        rgb2=[0.25, 0.444444, 0.6],
        markrgb=[1.0, 1.0, 1.0],
        width=300,
        height=300,
    )
    root.asset.add(
        "material",
        name="groundplane",
        texture="groundplane",
        texuniform="true",
        texrepeat=[5, 5],
        reflectance=0.05,
    )


def add_floor(root: Any, z: float, half: float) -> None:
    """The floor at height ``z`` [m], ``half`` [m] each way: drawn (in MuJoCo and in the
    recordings), never colliding, so no scenario's result depends on it."""
    root.worldbody.add(
        "geom",
        name=FLOOR,
        type="plane",
        pos=[0.0, 0.0, z],
        size=[round(half, 3), round(half, 3), 0.05],
        material="groundplane",
        rgba=[0.4, 0.45, 0.5, 1.0],
        contype=0,
        conaffinity=0,
        group=0,
    )


def _fmt_one(v: float) -> str:
    text = repr(round(float(v), 6) + 0.0)
    return text[:-2] if text.endswith(".0") else text


def _fmt(v: Any) -> str:
    return " ".join(_fmt_one(x) for x in np.asarray(v, dtype=float))
