"""Every solution of a general 6R arm: Raghavan and Roth's elimination, as an eigenproblem.

An arm of six revolute joints whose axis lines fit no closed-form family
(:mod:`kinsim.ik.closed_form.poe`) has up to 16 solutions, the roots of a polynomial of degree 16.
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
   ``(1 + x3^2)^4``), solved as the 24 x 24 companion eigenproblem, deflated to 16 x 16
   by the arm's own eigenvectors at ``x3 = +-i`` (:mod:`kinsim.ik.general_6r.kernel`);
   each real eigenvalue gives ``q3``, its eigenvector ``q4, q5``, the right side's terms
   ``q1, q2``, the pose ``q6``.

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
import os
import threading
import weakref
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor

import numba
import numpy as np
from numba import typeof

from kinsim.ik.closed_form.families import Candidates, ClosedForm, OneKernel
from kinsim.ik.general_6r import kernel
from kinsim.ik.general_6r.elimination import (
    Elimination,
    chain_constants,
    complete_reference,
    pack,
)
from kinsim.ik.general_6r.kernel import MAX_SOLUTIONS
from kinsim.ik.numeric.solver import kernel_chain, solve_numeric
from kinsim.ik.rules import POLISH, POSITION_TOL, ROTATION_TOL, SINGULAR_CONDITION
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
    reading degenerates (axes 1 and 2 meeting, say, or parallel) another holds.

    What depends on the arm alone is computed here, once, into one array
    (:func:`kinsim.ik.general_6r.kernel.pack`): the reading's constants, the left side's
    coefficients and the deflation basis of the eigenproblem, the arm's DH walk and the
    verification's rules; a target then costs one compiled call
    (:func:`kinsim.ik.general_6r.kernel.entry`)."""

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
        params, ends, limits = kernel_chain(chain)
        self._arm = kernel.pack(
            self.g,
            params,
            ends,
            limits,
            reverse,
            shift,
            self.unit,
            chain.reach,
            SINGULAR_CONDITION,
            (POSITION_TOL, ROTATION_TOL, POLISH),
        )
        kernel.entry(kernel.PREPARE, self._arm, _EYE, _ZERO_REF, False, _SCRATCH)
        self._run = _entry_point(self._arm)

    def complete(self, targets: FloatArray) -> tuple[FloatArray, np.ndarray, np.ndarray]:
        """:func:`complete` for the chain's own targets and joint order, solutions first
        in order of increasing ``q3``; a target that is not a rigid transform has none
        (and is marked degenerate)."""
        t = np.ascontiguousarray(targets, dtype=float)
        m = t.shape[0]
        out = np.empty((m, MAX_SOLUTIONS, kernel.WIDTH))
        degenerate = np.empty(m, dtype=bool)
        run, arm, mode = self._run, self._arm, kernel.CANDIDATES
        for k in range(m):
            degenerate[k] = run(mode, arm, t[k], _ZERO_REF, False, out[k])[0] != 0
        return np.ascontiguousarray(out[..., :6]), out[..., 6] > 0.5, degenerate

    def recovers(self, q: FloatArray) -> bool:
        """Each configuration ``q (N, 6)`` is among the solutions of its pose (the arm's
        DH walk), and no pose's elimination is degenerate.

        Half of them are checked on a second thread where there is a second core (the
        compiled entry releases the GIL, and reads the arm only): an arm's calibration
        is most of its first call (24 eliminations of ~0.1 ms)."""
        run, arm, mode = self._run, self._arm, kernel.RECOVERS
        qs = np.ascontiguousarray(q, dtype=float)

        def each(rows: FloatArray) -> bool:
            return all(run(mode, arm, _EYE, x, False, _SCRATCH)[0] == 0 for x in rows)

        helper = _helper() if len(qs) >= _SPLIT else None
        if helper is None:
            return each(qs)
        half = len(qs) // 2
        theirs = helper.submit(each, qs[half:])
        mine = each(qs[:half])
        return theirs.result() and mine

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

    def one(self) -> OneKernel:
        """The single-target solver of ``robot.ik``: the compiled entry point of
        :func:`kinsim.ik.general_6r.kernel.entry` (mode :data:`~kinsim.ik.general_6r.kernel.SOLVE`)
        bound to this arm."""
        return OneKernel(self._run, kernel.SOLVE, self._arm, MAX_SOLUTIONS)


_EYE = np.eye(4)
_SCRATCH = np.empty((MAX_SOLUTIONS, kernel.WIDTH))
_ZERO_REF = np.zeros(6)
_ENTRY: list[Callable[..., tuple[int, bool, int, int]]] = []


def _entry_point(arm: FloatArray) -> Callable[..., tuple[int, bool, int, int]]:
    """The compiled entry point of :func:`kinsim.ik.general_6r.kernel.entry` for the one
    signature every mode calls it with (compiled or loaded by a call through its
    dispatcher first), found once a process: the dispatcher's type resolution costs
    ~10 us a call, and an arm's calibration makes 24."""
    if not _ENTRY:
        types = tuple(map(typeof, (kernel.SOLVE, arm, _EYE, _ZERO_REF, False, _SCRATCH)))
        _ENTRY.append(kernel.entry.overloads[types].entry_point)  # type: ignore[attr-defined]
    return _ENTRY[0]


_SPLIT = 4
"""Configurations of a check worth splitting over two threads (a thread's hand-over costs
~20-50 us, an elimination ~100)."""
_HELPERS: list[ThreadPoolExecutor | None] = []
_HELPERS_LOCK = threading.Lock()


def _forget_helper() -> None:
    """In a forked child, which has none of its parent's threads: a helper of its own."""
    global _HELPERS_LOCK
    _HELPERS.clear()
    _HELPERS_LOCK = threading.Lock()


if hasattr(os, "register_at_fork"):
    os.register_at_fork(after_in_child=_forget_helper)


def _helper() -> ThreadPoolExecutor | None:
    """The process's one helper thread for calibrations (started on first use), or None
    where numba may use one thread only (``NUMBA_NUM_THREADS``: the cores this process
    may run on, unless a user set fewer)."""
    if not _HELPERS:
        with _HELPERS_LOCK:
            if not _HELPERS:
                two = numba.config.NUMBA_NUM_THREADS > 1  # type: ignore[attr-defined]
                _HELPERS.append(
                    ThreadPoolExecutor(1, thread_name_prefix="kinsim-6r") if two else None
                )
    return _HELPERS[0]


def recovers(solver: General6R, q: FloatArray | None = None) -> bool:
    """The elimination finds the configurations ``q (N, 6)`` (default: 24 random ones) of
    the arm among the solutions of their poses (no pose degenerate)."""
    if q is None:
        q = solver.chain.random_q(_CALIBRATION, np.random.default_rng(20261218))
    return solver.recovers(q)


READINGS = ((False, 0), (True, 0)) + tuple((r, k) for k in range(1, 6) for r in (False, True))
"""``(reverse, shift)`` in the order :func:`match` tries them."""


def match(chain: SerialChain) -> ClosedForm | None:
    """The complete solver for a 6R arm outside the families, or None (numeric): the
    first reading of :data:`READINGS` that recovers 4, then 20 more, random
    configurations. Kept per arm."""
    if chain.dof != 6 or any(chain.prismatic):
        return None
    got = _CACHE.get(chain)
    if got is None:
        solver = _calibrated(chain, General6R)
        form = None
        if solver is not None:
            form = ClosedForm(METHOD, BRANCHES, solver.solve, one=solver.one(), singular_check=True)
        got = (form,)
        _CACHE[chain] = got
    return got[0]


def _calibrated(chain: SerialChain, kind: type[General6R]) -> General6R | None:
    """The solver of the first reading that recovers the calibration configurations."""
    q = chain.random_q(_CALIBRATION, np.random.default_rng(20261218))
    for reverse, shift in READINGS:
        solver = kind(chain, reverse, shift)
        if recovers(solver, q[:4]) and recovers(solver, q[4:]):
            return solver
    return None


_CACHE: weakref.WeakKeyDictionary[SerialChain, tuple[ClosedForm | None]] = (
    weakref.WeakKeyDictionary()
)


class Reference6R(General6R):
    """The method as it was before it was compiled, kept as the benchmark's baseline and
    the tests' reference: the numpy elimination
    (:func:`kinsim.ik.general_6r.elimination.complete_reference`,
    24 x 24 eigenproblem) and :mod:`kinsim.ik.solve`'s general path (no single-target
    call)."""

    def __init__(self, chain: SerialChain, reverse: bool = False, shift: int = 0) -> None:
        # The reading alone: nothing compiled is prepared (nor loaded) for it.
        self.chain = chain
        self.reverse = reverse
        self.shift = shift
        self.unit = float(max(chain.reach, 1e-12))
        self.g = chain_constants(chain, reverse)
        self.g[:, :3, 3] /= self.unit
        self._elimination: Elimination | None = None

    def recovers(self, q: FloatArray) -> bool:
        """:meth:`General6R.recovers` in numpy (poses by the arm's FK)."""
        got, ok, degenerate = self.complete(self.chain.fk(q))
        gap = np.abs(np.remainder(got - q[:, None] + math.pi, 2.0 * math.pi) - math.pi)
        found = ((gap.max(axis=-1) <= 1e-6) & ok).any(axis=1)
        return bool(found.all() and not degenerate.any())

    def complete(self, targets: FloatArray) -> tuple[FloatArray, np.ndarray, np.ndarray]:
        """:meth:`General6R.complete` in numpy."""
        t = inverse(targets) if self.reverse else np.array(targets, dtype=float)
        t[..., :3, 3] /= self.unit
        if self.shift == 0:
            if self._elimination is None:
                self._elimination = Elimination(self.g)
            q, ok, degenerate = complete_reference(self._elimination, t)
        else:
            g, t = cycled(self.g, t, self.shift)
            q, ok, degenerate = complete_reference(Elimination(g), t)
            order = list(range(self.shift, 6)) + list(range(self.shift))
            q = q[..., np.argsort(order)]
        if self.reverse:
            q = q[..., ::-1]
        key = np.where(ok, np.remainder(q[..., 2] + math.pi, 2.0 * math.pi), np.inf)
        sort = np.argsort(key, axis=1, kind="stable")
        q = np.ascontiguousarray(np.take_along_axis(q, sort[..., None], axis=1))
        return q, np.take_along_axis(ok, sort, axis=1), degenerate


def bind_reference(chain: SerialChain) -> ClosedForm | None:
    """Bind :class:`Reference6R` to ``chain`` (calibrated the same way) in place of the
    compiled solver: its ``robot.ik`` then takes the method as it was. For a chain
    object of its own (a second ``Robot`` of the same table): the binding is kept per
    chain."""
    solver = _calibrated(chain, Reference6R)
    form = None
    if solver is not None:
        form = ClosedForm(METHOD, BRANCHES, solver.solve, singular_check=True)
    _CACHE[chain] = (form,)
    return form
