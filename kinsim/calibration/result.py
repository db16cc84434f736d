"""What a calibration gives back: the identified parameters with their standard
deviations, what could not be identified and why, residuals before and after, the
calibrated table."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, NamedTuple

import numpy as np

from kinsim.calibration.identifiability import Unidentifiable
from kinsim.calibration.parameters import Held, Kind, ParameterSpace
from kinsim.model.dh import DHTable
from kinsim.model.transforms import FloatArray


class Residuals(NamedTuple):
    """How far the model's tool is from the measured one, over the measurements."""

    position_rms: float
    """RMS of the distance [m]."""
    position_max: float
    """Largest distance [m]."""
    rotation_rms: float
    """RMS of the rotation angle [rad]; NaN for position-only measurements."""
    rotation_max: float
    """Largest rotation angle [rad]; NaN for position-only measurements."""

    def as_dict(self) -> dict[str, float | None]:
        """In mm and deg, None where not measured."""
        deg = 180.0 / math.pi

        def num(v: float, f: float) -> float | None:
            return None if math.isnan(v) else v * f

        return {
            "position_rms_mm": num(self.position_rms, 1e3),
            "position_max_mm": num(self.position_max, 1e3),
            "rotation_rms_deg": num(self.rotation_rms, deg),
            "rotation_max_deg": num(self.rotation_max, deg),
        }


def residuals(position: FloatArray, rotation: FloatArray | None) -> Residuals:
    """Statistics of residual vectors ``(N, 3)`` [m] and angles ``(N,)`` [rad] (or None)."""
    dist = np.linalg.norm(position, axis=1)
    if rotation is None or len(rotation) == 0:
        rot_rms = rot_max = math.nan
    else:
        rot_rms, rot_max = float(np.sqrt(np.mean(rotation**2))), float(np.max(rotation))
    return Residuals(float(np.sqrt(np.mean(dist**2))), float(np.max(dist)), rot_rms, rot_max)


@dataclass(frozen=True)
class Estimate:
    """One identified parameter.

    Attributes:
        name: ``joint2.a``, ``base.z``, ``joint3.beta``.
        kind: Length [m] or angle [rad].
        nominal: The table's value [m | rad] (0 for a frame's change and ``beta``).
        value: The identified value [m | rad].
        sigma: Its standard deviation [m | rad] (from the residuals' variance).
        in_table: False for a Hayati ``beta``, which a DH table cannot hold (the written
            table is refitted without it).
    """

    name: str
    kind: Kind
    nominal: float
    value: float
    sigma: float
    in_table: bool = True

    @property
    def change(self) -> float:
        """``value - nominal`` [m | rad]."""
        return self.value - self.nominal


def _ro(a: FloatArray) -> FloatArray:
    out = np.array(a, dtype=float)
    out.setflags(write=False)
    return out


@dataclass(frozen=True)
class Calibration:
    """A robot's table identified from measurements.

    Attributes:
        robot: The nominal robot's name.
        table: The calibrated DH table (same convention, joint names, limits and dynamics;
            a new name), what ``kinsim calibrate -o`` writes.
        estimates: Every identified parameter, in the candidates' order.
        unidentifiable: Parameters the measurements cannot tell apart or do not see,
            held at their nominal values, each with its reason.
        held: Parameters held by construction (Hayati's ``d``).
        before: Residuals of the nominal table.
        after: Residuals of the calibrated table.
        after_hayati: Residuals with the Hayati parameters (before they are dropped).
        condition: Condition number of the identified columns (unit-scaled Jacobian).
        observability: Borm and Menq's ``O1`` [m per unit parameter, physical scale].
        noise: Estimated noise of one coordinate [m] and one rotation component [rad]
            (NaN when orientation is not measured).
        iterations: Levenberg-Marquardt iterations.
        measurements: Number of measured configurations.
        orientation: Whether orientations were measured.
        position_before, position_after: ``(N, 3)`` residual vectors
            ``measured - model`` [m] of the nominal and the calibrated table.
        rotation_before, rotation_after: ``(N,)`` residual angles [rad] (empty without
            orientation).
        measured: ``(N, 3)`` the measured tool positions [m].
        changes: ``(P,)`` the candidates' changes from nominal of the calibrated table.
        space: The parameterisation.
    """

    robot: str
    table: DHTable
    estimates: tuple[Estimate, ...]
    unidentifiable: tuple[Unidentifiable, ...]
    held: tuple[Held, ...]
    before: Residuals
    after: Residuals
    after_hayati: Residuals
    condition: float
    observability: float
    noise: tuple[float, float]
    iterations: int
    measurements: int
    orientation: bool
    position_before: FloatArray = field(repr=False)
    position_after: FloatArray = field(repr=False)
    rotation_before: FloatArray = field(repr=False)
    rotation_after: FloatArray = field(repr=False)
    measured: FloatArray = field(repr=False)
    changes: FloatArray = field(repr=False)
    space: ParameterSpace = field(repr=False, compare=False)

    def __post_init__(self) -> None:
        for key in (
            "position_before",
            "position_after",
            "rotation_before",
            "rotation_after",
            "measured",
            "changes",
        ):
            object.__setattr__(self, key, _ro(getattr(self, key)))

    def estimate(self, name: str) -> Estimate:
        """The identified parameter of that name.

        Raises:
            KeyError: it was not identified.
        """
        for e in self.estimates:
            if e.name == name:
                return e
        raise KeyError(name)

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready: lengths in mm, angles in deg."""
        deg = 180.0 / math.pi

        def unit(kind: Kind) -> tuple[str, float]:
            return ("mm", 1e3) if kind is Kind.LENGTH else ("deg", deg)

        params = []
        for e in self.estimates:
            u, f = unit(e.kind)
            params.append(
                {
                    "name": e.name,
                    "unit": u,
                    "nominal": e.nominal * f,
                    "value": e.value * f,
                    "change": e.change * f,
                    "sigma": e.sigma * f,
                    "in_table": e.in_table,
                }
            )
        return {
            "robot": self.robot,
            "calibrated": self.table.name,
            "measurements": self.measurements,
            "orientation": self.orientation,
            "before": self.before.as_dict(),
            "after": self.after.as_dict(),
            "after_with_hayati": self.after_hayati.as_dict(),
            "noise_estimate": {
                "position_mm": self.noise[0] * 1e3,
                "rotation_deg": None if math.isnan(self.noise[1]) else self.noise[1] * deg,
            },
            "condition_number": self.condition,
            "observability_O1": self.observability,
            "iterations": self.iterations,
            "parameters": params,
            "unidentifiable": [{"name": u.name, "reason": u.reason} for u in self.unidentifiable],
            "held": [{"name": h.name, "reason": h.reason} for h in self.held],
        }
