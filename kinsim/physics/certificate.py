"""The certificate: FK of a DH table against MuJoCo's FK of a robot description.

``kinsim import`` and ``kinsim export`` both end here: random configurations within the
table's limits (and the zero configuration), kinsim's ``fk`` against MuJoCo's pose of the
chain's tip relative to its base (:func:`kinsim.physics.description.chain_fk`); the
largest position and rotation differences must be at most 1e-9 m and 1e-9 rad.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from kinsim.model.chain import SerialChain
from kinsim.model.transforms import pose_error
from kinsim.physics.description import Chain, Description, chain_fk

CERTIFICATE_TOLERANCE = 1e-9
"""A certificate passes when position [m] and rotation [rad] errors are at most this."""


@dataclass(frozen=True)
class Certificate:
    """FK of a DH table against MuJoCo's FK of a description, at random configurations.

    Attributes:
        samples: Configurations compared (drawn within the table's limits).
        position_error: Largest tool position difference [m].
        rotation_error: Largest tool rotation difference [rad].
        tolerance: The bound both must meet.
        seconds: Wall time [s].
    """

    samples: int
    position_error: float
    rotation_error: float
    tolerance: float = CERTIFICATE_TOLERANCE
    seconds: float = 0.0

    @property
    def passed(self) -> bool:
        """Both errors finite and within the tolerance (a NaN never passes)."""
        figures = (self.position_error, self.rotation_error)
        return all(math.isfinite(v) and v <= self.tolerance for v in figures)

    def to_dict(self) -> dict[str, Any]:
        """Plain dictionary, for JSON."""
        return {
            "samples": self.samples,
            "position_error_m": self.position_error,
            "rotation_error_rad": self.rotation_error,
            "tolerance": self.tolerance,
            "passed": self.passed,
            "seconds": self.seconds,
        }


def certify(
    desc: Description, chain: Chain, robot: SerialChain, samples: int, seed: int = 0
) -> Certificate:
    """Compare ``robot.fk`` with MuJoCo's FK of ``chain`` at random in-limit configurations
    (plus the zero configuration, clipped into the limits)."""
    start = time.perf_counter()
    rng = np.random.default_rng(seed)
    q = robot.random_q(samples, rng)
    q[0] = np.clip(0.0, robot.limits[:, 0], robot.limits[:, 1])
    err = pose_error(robot.fk(q), chain_fk(desc, chain, q))
    pos, rot = float(np.max(err.position)), float(np.max(err.rotation))
    if not (np.all(np.isfinite(err.position)) and np.all(np.isfinite(err.rotation))):
        pos = rot = math.nan
    return Certificate(samples, pos, rot, seconds=time.perf_counter() - start)
