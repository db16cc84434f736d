"""IK's rules, written once: when a candidate is verified, when it is worth polishing, and
when two solutions are one.

Every solver answers by these: the numpy paths of :mod:`kinsim.ik.solve`, the compiled
closed forms (:mod:`kinsim.ik.closed_form.six_dof`), the general 6R elimination
(:mod:`kinsim.ik.general_6r.solver`, :mod:`kinsim.ik.general_6r.kernel`), the 7-joint families
(:mod:`kinsim.ik.redundancy.redundant`) and position-only IK
(:mod:`kinsim.ik.numeric.position`). The
compiled code calls the scalar tests below (:func:`wrapped`, :func:`same_joint`), the
numpy code their array twin (:func:`joint_gap`), so that a rule changed here changes
everywhere. Importing it loads no numba: the scalar tests compile with their first
compiled caller (:func:`kinsim.model.jit.deferred`).
"""

from __future__ import annotations

import math

import numpy as np

from kinsim.model.jit import deferred
from kinsim.model.transforms import FloatArray

POSITION_TOL = 1e-9
"""A solution's tool position must be within this of the target [m]."""
ROTATION_TOL = 1e-9
"""A solution's tool rotation must be within this of the target [rad]."""
POLISH = 1e-4
"""Candidates this close to the target (position [m] and rotation [rad]) are polished by
Newton steps before verification."""
DUPLICATE = 1e-7
"""Two solutions whose every joint gap (:func:`joint_gap`) is within this are one
[rad or m]: revolute angles 2 pi apart are the same arm configuration."""
SINGULAR_CONDITION = 1e-4
"""A solution is singular when its Jacobian, linear rows divided by the arm's length
scale (:attr:`kinsim.model.chain.SerialChain.reach`) so that every entry is
dimensionless, has a smallest-to-largest singular value ratio below this. A solver that
converges to 1e-11 on the workspace boundary stops about 5e-6 rad from the exact
singularity, so the bound sits well above that and well below random configurations
(~1e-2)."""
TWO_PI = 2.0 * math.pi


@deferred(cache=True, error_model="numpy")
def wrapped(x: float) -> float:
    """``x`` moved by whole turns into ``[-pi, pi)``."""
    return (x + math.pi) % TWO_PI - math.pi


@deferred(cache=True, error_model="numpy")
def same_joint(diff: float, prismatic: bool) -> bool:
    """Whether a joint's difference ``diff`` between two solutions is within
    :data:`DUPLICATE` (2 pi wrapped for a revolute joint). A raw difference within it is
    within it wrapped: no modulo needed then; nor for one clearly away from every whole
    turn (the distance to the nearest, by a division, differs from the modulo's only by
    round-off, ~1e-15, far inside the margin), as most gaps between distinct solutions
    are: the modulo costs more than the rest of the test."""
    gap = abs(diff)
    if gap <= DUPLICATE:
        return True
    if prismatic or 2.0 * DUPLICATE < gap < TWO_PI - 2.0 * DUPLICATE:
        return False
    if abs(diff - TWO_PI * round(diff / TWO_PI)) > 2.0 * DUPLICATE:
        return False
    return abs(wrapped(diff)) <= DUPLICATE


@deferred(cache=True, error_model="numpy")
def is_duplicate(q: FloatArray, kept: FloatArray, rows: int, n: int, prismatic: int) -> bool:
    """Whether the solution ``q[:n]`` is one of ``kept[:rows, :n]``: every joint the same
    (:func:`same_joint`; joint ``prismatic`` is prismatic, -1 for none), the first joint
    that differs deciding."""
    for r in range(rows):
        same = True
        for j in range(n):
            if not same_joint(q[j] - kept[r, j], j == prismatic):
                same = False
                break
        if same:
            return True
    return False


def joint_gap(diff: FloatArray, revolute: np.ndarray) -> FloatArray:
    """The gap of each joint difference ``diff (..., n)``: 2 pi wrapped where ``revolute
    (n,)``, plain for a prismatic joint (the array form of :func:`same_joint`'s test: two
    solutions are one where every gap is within :data:`DUPLICATE`)."""
    gap: FloatArray = np.where(revolute, np.abs((diff + np.pi) % TWO_PI - np.pi), np.abs(diff))
    return gap
