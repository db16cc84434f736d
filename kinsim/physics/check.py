"""``kinsim check``: a mechanism's MuJoCo model against its analytic model.

Serial arms are compared configuration by configuration through MuJoCo's kinematics
(:meth:`kinsim.physics.rig_serial.SerialRig.check`); closed chains, whose loops MuJoCo
closes only in the dynamics, after settled runs to random targets
(:mod:`kinsim.physics.rig_linkage`). Either way the result is one
:class:`~kinsim.physics.rig.CheckResult`.
"""

from __future__ import annotations

from kinsim.errors import ParameterError
from kinsim.model.mechanism import Mechanism
from kinsim.physics.harness import Simulation
from kinsim.physics.rig import CheckResult


def check(mechanism: Mechanism, samples: int | None = None, seed: int = 0) -> CheckResult:
    """Compare the mechanism's MuJoCo model with its analytic model at random samples
    (default: the rig's ``check_samples``: 10,000 configurations of a serial arm, 64
    settled runs of a closed chain)."""
    sim = Simulation(mechanism)
    n = sim.rig.check_samples if samples is None else samples
    if not 1 <= n <= sim.rig.max_check_samples:
        raise ParameterError(
            "--samples",
            f"expected 1 to {sim.rig.max_check_samples:,} samples for {mechanism.name}, got {n:,}",
        )
    return sim.rig.check(sim, n, seed)
