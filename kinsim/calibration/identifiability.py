"""Which parameters the measurements can tell apart: a rank-revealing factorisation of the
scaled identification Jacobian.

The weighted Jacobian's columns are scaled to unit length (so that the rank decision is
the same in any units) and factorised by QR with column pivoting in the parameters'
priority order (:class:`~kinsim.calibration.parameters.ParameterSpace`): a column is
kept when what is left of it, once the columns kept before it are projected out, is more
than :data:`RANK_TOLERANCE` of it; otherwise it is a combination of them (to that
tolerance), and it is held at its nominal value and named with the parameters it cannot
be told from (``base.z`` against ``joint1.d``, the tool's angles with position-only
data, the pure offset of two parallel axes). The kept columns' singular values then give
the condition number and the observability index.

Observability (Borm and Menq 1991, their ``O1``): ``(s_1 s_2 ... s_L)^(1/L) / sqrt(m)``
of the Jacobian in physical scale (lengths in m, angles in rad times the robot's
reach), ``L`` parameters, ``m`` measured configurations: the geometric mean of how far
the tool moves per unit parameter error, per measurement. Larger is better; it compares
measurement sets of one robot (the planner maximises the determinant, its ``L``-th power).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from kinsim.model.transforms import FloatArray

RANK_TOLERANCE = 1e-6
"""A unit column whose remainder after the kept columns is below this is not identifiable."""
NO_EFFECT = 1e-12
"""A column this short against the longest has no effect on what is measured."""


@dataclass(frozen=True)
class Unidentifiable:
    """A parameter held at its nominal value because the measurements cannot see it.

    Attributes:
        index: Its position among the candidates.
        name: Its name.
        reason: Why, in words (``no effect on the measured positions``,
            ``indistinguishable from base.z``).
    """

    index: int
    name: str
    reason: str


@dataclass(frozen=True)
class Rank:
    """The outcome of the factorisation.

    Attributes:
        kept: Indices of the identifiable candidates, in priority order.
        unidentifiable: The others, each with its reason.
        condition: Condition number of the kept unit-scaled columns.
    """

    kept: tuple[int, ...]
    unidentifiable: tuple[Unidentifiable, ...]
    condition: float


def rank(
    jac: FloatArray,
    names: tuple[str, ...],
    candidates: tuple[int, ...] | None = None,
    excluded_reason: str = "",
) -> Rank:
    """Factorise the weighted Jacobian ``(M, P)`` (rows: every scalar measurement).

    Args:
        jac: The weighted identification Jacobian.
        names: The ``P`` parameter names.
        candidates: The columns to consider, in priority order (default: all).
        excluded_reason: Added to the reason of each column found unidentifiable here
            (e.g. ``"not excited by these measurements"``).
    """
    order = tuple(range(jac.shape[1])) if candidates is None else tuple(candidates)
    norms = np.linalg.norm(jac, axis=0)
    longest = max((float(norms[k]) for k in order), default=0.0)
    basis: list[FloatArray] = []
    kept: list[int] = []
    out: list[Unidentifiable] = []
    suffix = f" ({excluded_reason})" if excluded_reason else ""
    for k in order:
        if norms[k] <= NO_EFFECT * longest or longest == 0.0:
            out.append(Unidentifiable(k, names[k], f"no effect on what is measured{suffix}"))
            continue
        v = jac[:, k] / norms[k]
        for _ in range(2):  # Gram-Schmidt twice: orthogonal to the working precision
            for b in basis:
                v = v - (b @ v) * b
        left = float(np.linalg.norm(v))
        if left > RANK_TOLERANCE:
            basis.append(v / left)
            kept.append(k)
            continue
        out.append(Unidentifiable(k, names[k], _alike(jac, names, kept, k) + suffix))
    if kept:
        scaled = jac[:, kept] / norms[kept]
        s = np.linalg.svd(scaled, compute_uv=False)
        condition = float(s[0] / s[-1]) if s[-1] > 0 else math.inf
    else:
        condition = math.inf
    return Rank(tuple(kept), tuple(out), condition)


def _alike(jac: FloatArray, names: tuple[str, ...], kept: list[int], k: int) -> str:
    """``indistinguishable from A, B`` naming the kept columns that make up column ``k``."""
    cols = jac[:, kept]
    scale = np.linalg.norm(cols, axis=0)
    coef = np.linalg.lstsq(cols / scale, jac[:, k], rcond=None)[0]
    weight = np.abs(coef)
    top = np.argsort(-weight)
    chosen = [names[kept[i]] for i in top[:4] if weight[i] > 0.05 * weight[top[0]]]
    return "indistinguishable from " + (" + ".join(chosen) if chosen else "the others")


def observability(jac: FloatArray, scale: FloatArray, configurations: int) -> float:
    """Borm and Menq's ``O1`` of the weighted Jacobian's kept columns in physical scale.

    Args:
        jac: ``(M, L)`` the kept columns (position rows in m per unit parameter).
        scale: ``(L,)`` each parameter's physical unit (1 for lengths, the reach [m] for
            angles: a radian of error moves a point at the reach by that much).
        configurations: The number of measured configurations.
    """
    if jac.shape[1] == 0 or configurations == 0:
        return 0.0
    s = np.linalg.svd(jac / scale, compute_uv=False)
    if s[-1] <= 0:
        return 0.0
    return float(np.exp(np.mean(np.log(s))) / math.sqrt(configurations))
