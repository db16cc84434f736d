"""Physics settings and obstacles, validated once, in SI units. Imports no MuJoCo.

:class:`SimSettings` is what the MJCF generator writes into a model (timestep,
integrator, gravity, servo bandwidth) and what the harness uses (feed-forward);
:class:`Obstacle` is a fixed box or sphere in the world. Closed chains take a smaller
default timestep (:func:`default_settings`): their loops are closed by equality
constraints, which need it (FIELD-NOTES).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from kinsim.errors import SettingsError

INTEGRATORS = ("implicitfast", "implicit", "Euler", "RK4")
"""MuJoCo integrator names a scenario may choose."""
OBSTACLE_KINDS = ("box", "sphere")


@dataclass(frozen=True)
class SimSettings:
    """Physics settings written into the model and used by the simulation harness.

    The defaults meet the tracking target (PUMA 560, 0.5 rad sines at 0.5 Hz on every
    joint, gravity on: tool within 1 mm of FK of the commands after 0.2 s).

    Attributes:
        timestep: Physics step [s].
        gravity: Gravity on (-9.81 m/s^2 along world z); bodies are gravity-compensated.
        bandwidth: Servo natural frequency ``w`` [rad/s]; ``kp = M_jj w^2``.
        dampratio: Servo damping ratio ``zeta``; ``kv = 2 zeta M_jj w``.
        integrator: MuJoCo integrator name (``implicitfast``, ``implicit``, ``Euler``,
            ``RK4``).
        feedforward: Add the joint-space feed-forward ``kv qd_cmd + M_jj qdd_cmd``
            (velocity setpoint and inertia) through a motor beside each servo, so the servo
            does not lag. Gravity is compensated in either case, through the actuators.
        computed_torque: With ``feedforward``, take it from inverse dynamics instead
            (MuJoCo's ``mj_inverse`` of the commands: the whole mass matrix, Coriolis and
            centrifugal terms, joint friction; gravity stays the actuators' own
            compensation): ``kv qd_cmd + tau_id - g``. Serial arms only.
    """

    timestep: float = 0.001
    gravity: bool = True
    bandwidth: float = 2.0 * math.pi * 20.0
    dampratio: float = 1.0
    integrator: str = "implicitfast"
    feedforward: bool = True
    computed_torque: bool = False

    def __post_init__(self) -> None:
        for key in ("timestep", "bandwidth", "dampratio"):
            value = getattr(self, key)
            if isinstance(value, bool) or not isinstance(value, int | float):
                raise SettingsError(f"SimSettings.{key}", f"expected a number, got {value!r}")
            if not (math.isfinite(value) and value > 0.0):
                raise SettingsError(
                    f"SimSettings.{key}", f"expected a positive number, got {value!r}"
                )
        if self.integrator not in INTEGRATORS:
            raise SettingsError(
                "SimSettings.integrator",
                f"expected one of {', '.join(INTEGRATORS)}, got {self.integrator!r}",
            )


SERIAL_SETTINGS = SimSettings()
"""Default physics settings of the serial arms (1 ms step)."""
LINKAGE_SETTINGS = SimSettings(timestep=0.0005)
"""Default physics settings of the closed chains (0.5 ms step)."""


def default_settings(kind: str) -> SimSettings:
    """The default settings of a mechanism ``kind`` (closed chains: 0.5 ms step)."""
    return SERIAL_SETTINGS if kind == "serial" else LINKAGE_SETTINGS


@dataclass(frozen=True)
class Obstacle:
    """A fixed box or sphere in the world frame.

    Attributes:
        kind: ``"box"`` or ``"sphere"``.
        name: Unique name (the MuJoCo geom is ``obstacle_<name>``).
        pos: Centre [m], world frame.
        size: Half-sizes ``(3,)`` [m] of a box, or ``(radius,)`` [m] of a sphere.
        rpy: Orientation, fixed-axis X-Y-Z roll, pitch, yaw [rad].
    """

    kind: str
    name: str
    pos: tuple[float, float, float]
    size: tuple[float, ...]
    rpy: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def __post_init__(self) -> None:
        if self.kind not in OBSTACLE_KINDS:
            raise SettingsError("Obstacle.kind", f"expected box or sphere, got {self.kind!r}")
        object.__setattr__(self, "pos", tuple(float(v) for v in self.pos))
        object.__setattr__(self, "size", tuple(float(v) for v in self.size))
        object.__setattr__(self, "rpy", tuple(float(v) for v in self.rpy))
        want = 3 if self.kind == "box" else 1
        if len(self.pos) != 3 or len(self.rpy) != 3:
            raise SettingsError(f"Obstacle {self.name}", "pos and rpy need 3 numbers each")
        if not all(math.isfinite(v) for v in (*self.pos, *self.rpy)):
            raise SettingsError(f"Obstacle {self.name}", "expected finite pos and rpy")
        if len(self.size) != want or not all(math.isfinite(v) and v > 0 for v in self.size):
            raise SettingsError(
                f"Obstacle {self.name}.size",
                f"expected {want} positive number(s) for a {self.kind}, got {self.size}",
            )
