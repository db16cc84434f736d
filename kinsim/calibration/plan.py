"""Measurement planning: the configurations to measure that make calibration best.

:func:`plan` draws a pool of seeded configurations within the joint limits, keeps those
whose collision geometry stands at least :data:`CLEARANCE` clear of the floor, the
pedestal and the robot's own links (:meth:`kinsim.physics.harness.Simulation.world`),
and picks ``N`` of them that maximise the determinant of the information matrix
``J^T J`` of the identifiable parameters (D-optimality, in physical scale: lengths in m,
angles in rad times the reach; the choice does not depend on that scale): greedily, one
configuration at a time, then by exchanges (Mitchell's DETMAX: swap a chosen
configuration for a pool one while that raises the determinant). Each step scores every
pool configuration at once by the determinant lemma,
``det(A + J_c^T J_c) = det(A) det(I + J_c A^-1 J_c^T)``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from kinsim.calibration.identifiability import observability
from kinsim.calibration.identify import PRIOR_NOISE, Problem, structural_rank
from kinsim.calibration.measurements import Measurements
from kinsim.calibration.parameters import Kind, ParameterSpace
from kinsim.errors import ParameterError
from kinsim.ik.robot import Robot
from kinsim.model.transforms import FloatArray
from kinsim.physics.harness import Simulation

CLEARANCE = 0.01
"""Smallest distance [m] of a planned configuration's links from the world and each other."""
POOL_PER_MEASUREMENT = 20
"""Pool configurations drawn per configuration planned (at least :data:`MIN_POOL`)."""
MIN_POOL = 2000
"""Smallest pool."""
EXCHANGE_PASSES = 10
"""Most DETMAX passes over the chosen configurations."""


@dataclass(frozen=True)
class Plan:
    """Configurations to measure.

    Attributes:
        q: ``(N, n)`` joint readings to take [rad | m].
        observability: Borm and Menq's ``O1`` of the plan (positions in m, see
            :mod:`kinsim.calibration.identifiability`).
        random_observability: ``O1`` of as many random pool configurations, for scale.
        parameters: How many parameters the plan identifies.
        pool: Configurations drawn; ``clear``: how many were clear of collisions.
        clear: See ``pool``.
        exchanges: Swaps the exchange passes made.
    """

    q: FloatArray = field(repr=False)
    observability: float
    random_observability: float
    parameters: int
    pool: int
    clear: int
    exchanges: int


def _logdet_gain(ainv: np.ndarray, jc: FloatArray) -> FloatArray:
    """``log det(I + J_c A^-1 J_c^T)`` for every candidate ``(C, k, L)``."""
    m = (jc @ ainv) @ np.swapaxes(jc, 1, 2)
    m += np.eye(jc.shape[1])
    sign, logdet = np.linalg.slogdet(m)
    return np.where(sign > 0, logdet, -np.inf)


def plan(
    robot: Robot,
    n: int,
    *,
    seed: int = 0,
    orientation: bool = False,
    clearance: float = CLEARANCE,
) -> Plan:
    """``n`` configurations within the limits, clear of collisions, maximising
    observability (see the module doc).

    Args:
        robot: The robot.
        n: How many configurations.
        seed: Seed of the pool.
        orientation: Plan for pose measurements (position only by default).
        clearance: Smallest distance from the world and between links [m].

    Raises:
        ParameterError: fewer clear configurations than asked for, or too few to
            identify the parameters.
    """
    space = ParameterSpace(robot.table)
    kept = list(structural_rank(space, robot, orientation).kept)
    per = 6 if orientation else 3
    if n * per <= len(kept):
        raise ParameterError(
            "plan.n",
            f"expected at least {len(kept) // per + 1} configurations for the "
            f"{len(kept)} identifiable parameters, got {n}",
        )
    rng = np.random.default_rng(seed)
    size = max(MIN_POOL, POOL_PER_MEASUREMENT * n)
    pool = robot.random_q(size, rng)
    world = Simulation(robot).world()
    if world is not None:
        pool = pool[world.distances(pool).min(axis=1) >= clearance]
    if len(pool) < n:
        raise ParameterError(
            "plan.n",
            f"only {len(pool)} of {size} random configurations are clear of collisions; "
            f"expected at least {n}",
        )
    quat = np.tile([1.0, 0.0, 0.0, 0.0], (len(pool), 1)) if orientation else None
    problem = Problem(space, Measurements(pool, np.zeros((len(pool), 3)), quat), PRIOR_NOISE)
    _, jac = problem.residual_jacobian(np.zeros(space.size))
    scale = np.array([1.0 if p.kind is Kind.LENGTH else robot.reach for p in space.parameters])
    m3 = 3 * len(pool)
    phys = jac[:, kept] / scale[kept]
    pos = (phys[:m3] * PRIOR_NOISE[0]).reshape(len(pool), 3, len(kept))
    if orientation:
        rot = (phys[m3:] * PRIOR_NOISE[1] * robot.reach).reshape(len(pool), 3, len(kept))
        jc = np.concatenate([pos, rot], axis=1)
    else:
        jc = pos
    info_of = np.einsum("ckl,ckm->clm", jc, jc)
    eps = 1e-9 * float(np.mean(np.trace(info_of, axis1=1, axis2=2))) / len(kept)
    a = eps * np.eye(len(kept))
    chosen: list[int] = []
    free = np.ones(len(pool), dtype=bool)
    for _ in range(n):
        gain = _logdet_gain(np.linalg.inv(a), jc)
        gain[~free] = -np.inf
        c = int(np.argmax(gain))
        chosen.append(c)
        free[c] = False
        a = a + info_of[c]
    exchanges = 0
    for _ in range(EXCHANGE_PASSES):
        swapped = False
        for slot in range(n):
            old = chosen[slot]
            rest = a - info_of[old]
            gain = _logdet_gain(np.linalg.inv(rest), jc)
            own = gain[old]
            gain[~free] = -np.inf
            c = int(np.argmax(gain))
            if gain[c] > own + 1e-9:
                chosen[slot] = c
                free[old], free[c] = True, False
                a = rest + info_of[c]
                exchanges += 1
                swapped = True
        if not swapped:
            break
    q = pool[chosen]
    q.setflags(write=False)
    flat = jc.reshape(len(pool), -1, len(kept))
    o1 = observability(flat[chosen].reshape(-1, len(kept)), np.ones(len(kept)), n)
    random = rng.choice(len(pool), size=n, replace=False)
    o1_random = observability(flat[random].reshape(-1, len(kept)), np.ones(len(kept)), n)
    return Plan(q, o1, o1_random, len(kept), size, len(pool), exchanges)
