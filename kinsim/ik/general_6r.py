"""Every solution of a general 6R arm: Raghavan and Roth's elimination, as an eigenproblem.

An arm of six revolute joints whose axis lines fit no closed-form family
(:mod:`kinsim.ik.poe`) has up to 16 solutions, the roots of a polynomial of degree 16.
The method (Raghavan & Roth 1993, "Inverse kinematics of the general 6R manipulator and
related linkages"; the eigenvalue form of Manocha & Canny 1994):

1. From the axis lines, ``T = G0 Rz(q1) G1 Rz(q2) ... Rz(q6) G6`` with constant ``G``.
   Rearranged, ``Rz(q3) G3 Rz(q4) G4 Rz(q5) G5 Rz(q6) = G2^-1 Rz(-q2) G1^-1 Rz(-q1) G0^-1
   T G6^-1``; applied to the origin and the ``z`` axis (which ``Rz(q6)`` keeps) it gives
   two vectors ``p, l`` free of ``q6`` on both sides.
2. The 14 quantities ``p, l, p.p, p.l, p x l, (p.p) l - 2 (p.l) p`` are, on the left,
   linear in the 27 products of ``{1, cos, sin}`` of ``q3, q4, q5`` and, on the right,
   in the 9 of ``q1, q2`` (Raghavan and Roth's result; the coefficients are found here
   by exact trigonometric interpolation on a 3-point grid per angle, and the test suite
   checks the structure at random angles).
3. The 6 combinations of the 14 equations that annihilate the right side's 8 non-constant
   terms leave 6 equations in ``q3, q4, q5``; with half-angle tangents and multiplied by
   ``x4`` they are 12 equations in the 12 monomials ``x4^a x5^b`` (a <= 3, b <= 2),
   quadratic in ``x3``. ``det M(x3) = 0`` is the polynomial of degree 16 (times
   ``(1 + x3^2)^4``), solved as the 24 x 24 companion eigenproblem; each real eigenvalue
   gives ``q3``, its eigenvector ``q4, q5``, the right side's terms ``q1, q2``, the pose
   ``q6``.

``q3`` is shifted by one of a few constant angles, chosen per target so that the
companion's leading matrix is well conditioned (a root at ``x3 = inf`` is then finite).
Every candidate is polished by damped Newton steps and verified by FK like any other IK
result; duplicates are removed. A target whose elimination is degenerate (the right
side's 8 terms dependent, or every leading matrix singular) is solved numerically
instead, with every seed.

Special geometries make the equations of one reading of the chain lose rank (axes 1 and
2 meeting or parallel, say). The chain can be read from the tool (the target ``T^-1``)
and from any joint round the closed loop the target makes of it (:func:`cycled`);
:func:`match` takes the first reading of :data:`READINGS` that recovers random
configurations of the arm. An arm no reading recovers (one without six degrees of
freedom, such as six parallel axes) stays numeric.
"""

from __future__ import annotations

import math
import weakref

import numpy as np

from kinsim.ik.elimination import (
    MAX_SOLUTIONS,
    Elimination,
    chain_constants,
    complete,
    pack,
)
from kinsim.ik.families import Candidates, ClosedForm
from kinsim.ik.numeric import solve_numeric
from kinsim.model.chain import SerialChain
from kinsim.model.transforms import FloatArray, inverse

BRANCHES = tuple(f"root{k + 1}" for k in range(MAX_SOLUTIONS))
"""Column labels: roots in order of increasing ``q3`` (a general arm has no branch words)."""
METHOD = "algebraic:general_6r"
_CALIBRATION = 24
_FALLBACK_RESTARTS = 72


def cycled(g: FloatArray, targets: FloatArray, shift: int) -> tuple[FloatArray, FloatArray]:
    """The chain read from joint ``shift + 1`` round the closed loop that the target
    makes of it: with ``X = G0^-1 T G6^-1 = Rz(q1) G1 ... G5 Rz(q6)``,

        Rz(q_{k+1}) G_{k+1} ... G5 Rz(q6) X^-1 Rz(q1) G1 ... G_{k-1} Rz(q_k) = G_k^-1,

    a 6R chain of joints ``k+1 ... 6, 1 ... k`` whose constant between joints 6 and 1 is
    the target's ``X^-1``, with the constant target ``G_k^-1``. Returns the constants
    ``(M, 7, 4, 4)`` and the targets ``(M, 4, 4)`` of that reading."""
    m = targets.shape[0]
    x_inv = inverse(inverse(g[0]) @ targets @ inverse(g[6]))
    order = list(range(shift, 6)) + list(range(shift))
    out = np.empty((m, 7, 4, 4))
    out[:, 0] = out[:, 6] = np.eye(4)
    for j, a in enumerate(order[:-1]):
        out[:, j + 1] = x_inv if a == 5 else g[a + 1]
    return out, np.broadcast_to(inverse(g[shift]), (m, 4, 4)).copy()


class General6R:
    """The complete solver bound to one arm, in one reading of its joints: from the base,
    or from the tool (``reverse``: for ``T^-1`` the joints ``q6 ... q1``), and starting at
    joint ``shift + 1`` round the loop (:func:`cycled`). Where the elimination of one
    reading degenerates (axes 1 and 2 meeting, say, or parallel) another holds."""

    def __init__(self, chain: SerialChain, reverse: bool = False, shift: int = 0) -> None:
        self.chain = chain
        self.reverse = reverse
        self.shift = shift
        # Lengths in units of the arm's length scale: the 14 quantities mix p (a length),
        # p.p (its square) and l (a direction), whose magnitudes part for a tiny or a huge
        # arm; the Newton and acceptance tolerances are then relative to the arm too.
        self.unit = float(max(chain.reach, 1e-12))
        self.g = chain_constants(chain, reverse)
        self.g[:, :3, 3] /= self.unit
        self.elimination = Elimination(self.g) if shift == 0 else None
        order = list(range(shift, 6)) + list(range(shift))
        self._back = np.argsort(order)

    def complete(self, targets: FloatArray) -> tuple[FloatArray, np.ndarray, np.ndarray]:
        """:func:`complete` for the chain's own targets and joint order, solutions first
        in order of increasing ``q3``."""
        t = inverse(targets) if self.reverse else targets.copy()
        t[..., :3, 3] /= self.unit
        if self.elimination is not None:
            q, ok, degenerate = complete(self.elimination, t)
        else:
            g, t = cycled(self.g, t, self.shift)
            q, ok, degenerate = complete(Elimination(g), t)
            q = q[..., self._back]
        if self.reverse:
            q = q[..., ::-1]
        key = np.where(ok, np.remainder(q[..., 2] + math.pi, 2.0 * math.pi), np.inf)
        sort = np.argsort(key, axis=1, kind="stable")
        q = np.ascontiguousarray(np.take_along_axis(q, sort[..., None], axis=1))
        return q, np.take_along_axis(ok, sort, axis=1), degenerate

    def solve(self, targets: FloatArray, q_ref: FloatArray | None) -> Candidates:
        """:class:`Candidates` for ``targets (M, 4, 4)``; degenerate targets numerically."""
        t = np.ascontiguousarray(targets, dtype=float)
        q, ok, degenerate = self.complete(t)
        if degenerate.any():
            rows = np.flatnonzero(degenerate)
            ref = None if q_ref is None else q_ref[rows]
            qn, okn = solve_numeric(
                self.chain, t[rows], ref, restarts=_FALLBACK_RESTARTS, every_seed=True
            )
            q[rows], ok[rows] = pack(qn, okn)
        return Candidates(q=q, ok=ok, singular=np.zeros(t.shape[0], dtype=bool))


def recovers(solver: General6R, q: FloatArray | None = None) -> bool:
    """The elimination finds the configurations ``q (N, 6)`` (default: 24 random ones) of
    the arm among its solutions."""
    chain = solver.chain
    if q is None:
        q = chain.random_q(_CALIBRATION, np.random.default_rng(20261218))
    got, ok, degenerate = solver.complete(chain.fk(q))
    gap = np.abs(np.remainder(got - q[:, None] + math.pi, 2.0 * math.pi) - math.pi).max(axis=-1)
    found = ((gap <= 1e-6) & ok).any(axis=1)
    return bool(found.all() and not degenerate.any())


READINGS = ((False, 0), (True, 0)) + tuple((r, k) for k in range(1, 6) for r in (False, True))
"""``(reverse, shift)`` in the order :func:`match` tries them."""


def match(chain: SerialChain) -> ClosedForm | None:
    """The complete solver for a 6R arm outside the families, or None (numeric): the
    first reading of :data:`READINGS` that recovers 4, then 20 more, random
    configurations."""
    if chain.dof != 6 or any(chain.prismatic):
        return None
    got = _CACHE.get(chain)
    if got is None:
        got = (None,)
        q = chain.random_q(_CALIBRATION, np.random.default_rng(20261218))
        for reverse, shift in READINGS:
            solver = General6R(chain, reverse, shift)
            if recovers(solver, q[:4]) and recovers(solver, q[4:]):
                got = (ClosedForm(METHOD, BRANCHES, solver.solve, singular_check=True),)
                break
        _CACHE[chain] = got
    return got[0]


_CACHE: weakref.WeakKeyDictionary[SerialChain, tuple[ClosedForm | None]] = (
    weakref.WeakKeyDictionary()
)
