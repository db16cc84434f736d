"""The certificate: FK of a DH table against MuJoCo's FK of a robot description.

``kinsim import`` and ``kinsim export`` both end here: random configurations within the
table's limits (and the zero configuration), kinsim's ``fk`` against MuJoCo's pose of the
chain's tip relative to its base (:func:`kinsim.physics.description.chain_fk`); the
largest position and rotation differences must be at most 1e-9 m and 1e-9 rad.

A certificate compares :data:`~kinsim.model.bounds.MIN_CERTIFICATE_SAMPLES` to
:data:`~kinsim.model.bounds.MAX_CHECK_SAMPLES` configurations (10,000 to 10,000,000):
fewer say little of a table (a single configuration, the zero one, agrees for many wrong
tables), more only cost time and memory. :func:`certify` refuses any other count with a
:class:`~kinsim.errors.ParameterError`, and a certificate of fewer never passes.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from kinsim.errors import ParameterError
from kinsim.model.bounds import MAX_CHECK_SAMPLES, MIN_CERTIFICATE_SAMPLES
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
        """Both errors finite and within the tolerance (a NaN never passes), over at least
        :data:`~kinsim.model.bounds.MIN_CERTIFICATE_SAMPLES` configurations."""
        figures = (self.position_error, self.rotation_error)
        enough = self.samples >= MIN_CERTIFICATE_SAMPLES
        return enough and all(math.isfinite(v) and v <= self.tolerance for v in figures)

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
    """Compare ``robot.fk`` with MuJoCo's FK of ``chain`` at ``samples`` random in-limit
    configurations (the first of them the zero configuration, clipped into the limits).

    Raises:
        ParameterError: ``samples`` is not an integer from
            :data:`~kinsim.model.bounds.MIN_CERTIFICATE_SAMPLES` to
            :data:`~kinsim.model.bounds.MAX_CHECK_SAMPLES` (the ``--samples`` of ``kinsim
            import`` and ``kinsim export``).
    """
    check_samples(samples)
    start = time.perf_counter()
    rng = np.random.default_rng(seed)
    q = robot.random_q(samples, rng)
    q[0] = np.clip(0.0, robot.limits[:, 0], robot.limits[:, 1])
    err = pose_error(robot.fk(q), chain_fk(desc, chain, q))
    pos, rot = float(np.max(err.position)), float(np.max(err.rotation))
    if not (np.all(np.isfinite(err.position)) and np.all(np.isfinite(err.rotation))):
        pos = rot = math.nan
    return Certificate(samples, pos, rot, seconds=time.perf_counter() - start)


def check_samples(samples: object) -> int:
    """``samples`` if it is a certificate's count of configurations (see the module).

    Raises:
        ParameterError: naming ``--samples`` and the bounds.
    """
    n = -1
    if isinstance(samples, int | np.integer) and not isinstance(samples, bool):
        n = int(samples)
    if not MIN_CERTIFICATE_SAMPLES <= n <= MAX_CHECK_SAMPLES:
        raise ParameterError(
            "--samples",
            f"expected an integer in [{MIN_CERTIFICATE_SAMPLES}, {MAX_CHECK_SAMPLES}] "
            f"(configurations of a certificate), got {samples!r}",
        )
    return n
