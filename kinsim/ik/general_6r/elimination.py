"""Raghavan and Roth's elimination of a 6R chain, as Manocha and Canny's eigenproblem:
the numbers under :mod:`kinsim.ik.general_6r.solver` (which chooses the reading of an arm and
binds it to ``robot.ik``).

A chain is its constants ``G``: ``T = G0 Rz(q1) G1 ... Rz(q6) G6``
(:func:`chain_constants`). :class:`Elimination` holds the constant part for ``A`` chains
(one, or one per target) and :meth:`Elimination.roots` the candidates of targets;
:func:`complete` polishes them by Newton steps (:func:`newton`) and removes duplicates.
The method is described in :mod:`kinsim.ik.general_6r.solver`.
"""

from __future__ import annotations

import math

import numpy as np

from kinsim.ik.closed_form.poe import axes_of
from kinsim.ik.general_6r import kernel
from kinsim.ik.general_6r.kernel import (
    ACCEPT_TOL,
    DUPLICATE_TOL,
    FROM_GRID,
    GRID,
    HALF,
    HALF2,
    LEAD_TOL,
    MAX_SOLUTIONS,
    NEWTON_DAMPING,
    NEWTON_STEPS,
    NEWTON_STOP,
    RANK_TOL,
    REAL_TOL,
    SHIFTS,
    rz,
)
from kinsim.model.chain import SerialChain
from kinsim.model.transforms import FloatArray, inverse


def _trig(q: FloatArray) -> FloatArray:
    """``{1, cos q, sin q}`` along a new last axis."""
    return np.stack([np.ones_like(q), np.cos(q), np.sin(q)], axis=-1)


def _cross(a: FloatArray, b: FloatArray) -> FloatArray:
    """``np.cross`` of rows ``(n, 3)``, bit for bit (its products and differences, in its
    order), without its axis handling: ~10 us, not ~25 (an arm's first IK asks)."""
    a0, a1, a2 = a[:, 0], a[:, 1], a[:, 2]
    b0, b1, b2 = b[:, 0], b[:, 1], b[:, 2]
    return np.stack([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0], axis=1)


def _frames(h: FloatArray, c: FloatArray) -> FloatArray:
    """Frames ``(n, 4, 4)`` with ``z`` along ``h (n, 3)`` and origins ``c (n, 3)``."""
    z = h / np.linalg.norm(h, axis=1)[:, None]
    t = np.where((np.abs(z[:, 0]) < 0.9)[:, None], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0])
    x = _cross(t, z)
    x /= np.linalg.norm(x, axis=1)[:, None]
    f = np.zeros((len(h), 4, 4))
    f[:, :3, 0], f[:, :3, 1], f[:, :3, 2], f[:, :3, 3] = x, _cross(z, x), z, c
    f[:, 3, 3] = 1.0
    return f


def _quantities(v: FloatArray) -> FloatArray:
    """The 14 quantities of ``z = v[..., :3, 0]`` and ``p = v[..., :3, 1]``."""
    z, p = v[..., :3, 0], v[..., :3, 1]
    pp = np.einsum("...i,...i->...", p, p)[..., None]
    pz = np.einsum("...i,...i->...", p, z)[..., None]
    return np.concatenate([p, z, pp, pz, np.cross(p, z), pp * z - 2.0 * pz * p], axis=-1)


_ENDS = np.zeros((4, 2))
_ENDS[2, 0] = _ENDS[3, 1] = 1.0  # the z axis (direction) and the origin (point)


_FLIP = np.diag([1.0, -1.0, -1.0, 1.0])
"""``Rx(pi)``: ``Rz(-q) = Rx(pi) Rz(q) Rx(pi)``."""


def chain_constants(chain: SerialChain, reverse: bool = False) -> FloatArray:
    """``(7, 4, 4)`` the constant transforms ``G`` of ``T = G0 Rz(q1) G1 ... Rz(q6) G6``,
    from the chain's axis lines (each ``Rz`` turns about a frame whose ``z`` is the axis).

    With ``reverse`` those of the chain read from the tool: ``T^-1 = G0' Rz(q6) G1' ...
    Rz(q1) G6'`` (joint ``k`` of the reversed chain is joint ``7 - k``)."""
    axes = axes_of(chain)
    f = _frames(axes.h, axes.points)
    g = np.empty((7, 4, 4))
    g[0] = f[0]
    g[1:6] = inverse(f[:5]) @ f[1:]
    g[6] = inverse(f[5]) @ axes.tool
    if reverse:
        inv = inverse(g[::-1])
        g[0] = inv[0] @ _FLIP
        g[1:6] = _FLIP @ inv[1:6] @ _FLIP
        g[6] = _FLIP @ inv[6]
    return g


class Elimination:
    """The constant part of the elimination for ``A`` arms: constants ``g (A, 7, 4, 4)``;
    :meth:`roots` takes one target per arm (or any number for a single arm)."""

    def __init__(self, g: FloatArray) -> None:
        self.g = np.asarray(g, dtype=float).reshape(-1, 7, 4, 4)
        self.g_inv = inverse(self.g)
        # Left side at the grid of (q3, q4, q5) -> coefficients (arm, i3, 14, (i4, i5)).
        a3, a4, a5 = map(rz, np.meshgrid(GRID, GRID, GRID, indexing="ij"))
        g3, g4, g5 = (self.g[:, None, None, None, k] for k in (3, 4, 5))
        left = a3 @ g3 @ a4 @ g4 @ a5 @ g5 @ _ENDS  # (A, 3, 3, 3, 4, 2)
        quantities = _quantities(left)
        coef = np.einsum("ai,bj,ck,zijkn->zabcn", FROM_GRID, FROM_GRID, FROM_GRID, quantities)
        self.left = np.ascontiguousarray(np.moveaxis(coef.reshape(-1, 3, 9, 14), 3, 2))
        one, cos3, sin3 = (self.left[:, k] for k in range(3))
        shifted = []
        for delta in SHIFTS:
            c, s = math.cos(delta), math.sin(delta)
            shifted.append(np.stack([one, c * cos3 + s * sin3, -s * cos3 + c * sin3], axis=1))
        self.shifted = np.stack(shifted, axis=1)  # (A, shift, i3 of q3 - delta, 14, 9)
        cols = np.array([[a * 3 + b for a in range(3) for b in range(3)]])
        self._cols = (cols, cols + 3)
        # The deflation basis of the eigenproblem (compiled: general_6r_kernel.basis_of).
        a = self.g.shape[0]
        self.basis = np.empty((a, 24, 24))
        self.has_basis = np.empty(a, dtype=bool)
        for k in range(a):
            self.has_basis[k] = kernel.basis_of(self.left[k], self.basis[k])

    @classmethod
    def of(cls, chain: SerialChain, reverse: bool = False) -> Elimination:
        """The elimination of one chain (read from the tool with ``reverse``)."""
        return cls(chain_constants(chain, reverse))

    def right(self, targets: FloatArray) -> FloatArray:
        """``(M, 14, 9)`` coefficients of the right side over ``{1, cos, sin}`` of ``q1``
        times those of ``q2`` (index ``3 i1 + i2``)."""
        gi = self.g_inv
        x = gi[:, 0] @ targets @ gi[:, 6] @ _ENDS  # (M, 4, 2)
        turn = rz(-GRID)  # (3, 4, 4)
        y = gi[:, None, 1] @ (turn @ x[:, None])  # (M, 3, 4, 2)
        w = gi[:, None, None, 2] @ (turn[None, None] @ y[:, :, None])  # (M, 3, 3, 4, 2)
        coef = np.einsum("ai,bj,mijn->mabn", FROM_GRID, FROM_GRID, _quantities(w))
        return np.swapaxes(coef.reshape(-1, 9, 14), 1, 2)

    def roots(self, targets: FloatArray) -> tuple[FloatArray, np.ndarray, np.ndarray]:
        """Raw candidates: ``(q (M, 16, 6), ok (M, 16), degenerate (M,))``, columns in
        order of their eigenvalue's distance from the real axis."""
        m = targets.shape[0]
        q_right = self.right(targets)
        q8 = q_right[:, :, 1:]
        u, sigma, vt = np.linalg.svd(q8, full_matrices=True)
        null = np.swapaxes(u[:, :, 8:], 1, 2)  # (M, 6, 14): annihilates the 8 terms
        degenerate = sigma[:, -1] <= RANK_TOL * sigma[:, 0]
        left = np.broadcast_to(self.shifted, (m,) + self.shifted.shape[1:]).copy()
        left[:, :, 0, :, 0] -= q_right[:, None, :, 0]  # the right side's constant
        six = np.einsum("mrn,msinc->msirc", null, left)  # (M, shift, i3, 6, 9)
        e = np.einsum("ik,msirc->mskrc", HALF, six) @ HALF2  # powers of y
        big = np.zeros((m, len(SHIFTS), 3, 12, 12))
        rows = np.arange(6)[:, None]
        big[..., rows, self._cols[0]] = e
        big[..., rows + 6, self._cols[1]] = e
        # The first shift whose leading matrix is well conditioned (most targets: the
        # first), else the best of them.
        score = np.zeros((m, len(SHIFTS)))
        todo = np.arange(m)
        for k in range(len(SHIFTS)):
            sv = np.linalg.svd(big[todo, k, 2], compute_uv=False)
            score[todo, k] = sv[:, -1] / np.maximum(sv[:, 0], 1e-300)
            todo = todo[score[todo, k] <= LEAD_TOL]
            if not len(todo):
                break
        best = np.where(
            score.max(axis=1) > LEAD_TOL,
            np.argmax(score > LEAD_TOL, axis=1),
            np.argmax(score, axis=1),
        )
        degenerate |= score[np.arange(m), best] <= RANK_TOL
        mat = big[np.arange(m), best]  # (M, 3, 12, 12)
        a2 = np.where(degenerate[:, None, None], np.eye(12), mat[:, 2])
        comp = np.zeros((m, 24, 24))
        comp[:, :12, 12:] = np.eye(12)
        comp[:, 12:, :12] = -np.linalg.solve(a2, mat[:, 0])
        comp[:, 12:, 12:] = -np.linalg.solve(a2, mat[:, 1])
        ev, vec = np.linalg.eig(comp)
        realness = np.abs(ev.imag) / (1.0 + np.abs(ev))
        order = np.argsort(realness, axis=1, kind="stable")[:, :MAX_SOLUTIONS]
        y = np.take_along_axis(ev, order, axis=1)
        ok = (np.take_along_axis(realness, order, axis=1) <= REAL_TOL) & ~degenerate[:, None]
        v = np.take_along_axis(vec, order[:, None, :], axis=2)  # (M, 24, 16)
        v = np.where((np.abs(y) <= 1.0)[:, None, :], v[:, :12], v[:, 12:])
        v = np.swapaxes(v, 1, 2)  # (M, 16, 12)
        top = np.take_along_axis(v, np.argmax(np.abs(v), axis=2)[..., None], axis=2)
        w = (v / top).real.reshape(m, MAX_SOLUTIONS, 4, 3)
        delta = np.asarray(SHIFTS)[best][:, None]
        q3 = 2.0 * np.arctan(y.real) + delta
        q4 = _ratio_angle(w[:, :, :3, :], w[:, :, 1:, :])
        q5 = _ratio_angle(w[:, :, :, :2], w[:, :, :, 1:])
        trig45 = np.einsum("mki,mkj->mkij", _trig(q4), _trig(q5)).reshape(m, MAX_SOLUTIONS, 9)
        left0 = np.broadcast_to(self.left, (m,) + self.left.shape[1:])
        lhs = np.einsum("mki,minc,mkc->mkn", _trig(q3), left0, trig45)
        rhs = lhs - q_right[:, None, :, 0]
        # Least squares through the SVD above: terms = V S^-1 U^T rhs.
        proj = np.einsum("mnc,mkn->mkc", u[:, :, :8], rhs) / np.maximum(sigma[:, None], 1e-300)
        terms = np.einsum("mcj,mkc->mkj", vt, proj)  # (M, 16, 8)
        # terms: index 3 i1 + i2 - 1 over {1, cos, sin}: c2, s2, c1, c1c2, c1s2, s1, ...
        q1 = np.arctan2(terms[..., 5], terms[..., 2])
        q2 = np.arctan2(terms[..., 1], terms[..., 0])
        g = self.g[:, None]
        pre = g[:, :, 0] @ rz(q1) @ g[:, :, 1] @ rz(q2) @ g[:, :, 2] @ rz(q3) @ g[:, :, 3]
        pre = pre @ rz(q4) @ g[:, :, 4] @ rz(q5) @ g[:, :, 5]
        last = inverse(pre) @ targets[:, None] @ self.g_inv[:, None, 6]
        q6 = np.arctan2(last[..., 1, 0], last[..., 0, 0])
        q = np.stack([q1, q2, q3, q4, q5, q6], axis=-1)
        ok &= np.isfinite(q).all(axis=-1)
        q = np.where(ok[..., None], q, 0.0)
        return q, ok, degenerate


def _ratio_angle(den: FloatArray, num: FloatArray) -> FloatArray:
    """``2 atan(num / den)`` at the largest ``|den|`` over the last two axes: the angle
    whose half-angle tangent is the ratio of consecutive monomials."""
    shape = den.shape[:2]
    flat_den = den.reshape(shape + (-1,))
    k = np.argmax(np.abs(flat_den), axis=-1)[..., None]
    d = np.take_along_axis(flat_den, k, axis=-1)[..., 0]
    n = np.take_along_axis(num.reshape(shape + (-1,)), k, axis=-1)[..., 0]
    return np.asarray(2.0 * np.arctan2(n * np.sign(d), np.abs(d)))


def _distinct(q: FloatArray, ok: np.ndarray) -> np.ndarray:
    """``ok`` without the columns that repeat (modulo 2 pi) an earlier ``ok`` column of
    their target."""
    gap = q[:, :, None, :] - q[:, None, :, :]
    same = np.abs(np.remainder(gap + math.pi, 2.0 * math.pi) - math.pi).max(axis=-1)
    earlier = np.tril(np.ones((q.shape[1], q.shape[1]), dtype=bool), -1)
    repeat = (same <= DUPLICATE_TOL) & earlier & ok[:, None, :]
    out: np.ndarray = ok & ~repeat.any(axis=2)
    return out


def pack(q: FloatArray, ok: np.ndarray) -> tuple[FloatArray, np.ndarray]:
    """Distinct solutions first, at most :data:`MAX_SOLUTIONS` columns."""
    ok = _distinct(q, ok)
    order = np.argsort(~ok, axis=1, kind="stable")[:, :MAX_SOLUTIONS]
    return np.take_along_axis(q, order[..., None], axis=1), np.take_along_axis(ok, order, axis=1)


def _pose_and_jacobian(g: FloatArray, q: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Tool poses ``(N, 4, 4)`` and geometric Jacobians ``(N, 6, 6)`` (rows ``[v; w]``,
    world frame) of ``q (N, 6)`` for constants ``g (N or 1, 7, 4, 4)``."""
    frame = np.broadcast_to(g[:, 0], (q.shape[0], 4, 4))
    z = np.empty((q.shape[0], 6, 3))
    o = np.empty((q.shape[0], 6, 3))
    for i in range(6):
        z[:, i], o[:, i] = frame[:, :3, 2], frame[:, :3, 3]
        frame = frame @ rz(q[:, i]) @ g[:, i + 1]
    lin = np.cross(z, frame[:, None, :3, 3] - o)
    return frame, np.concatenate([lin, z], axis=-1).swapaxes(1, 2)


def newton(
    g: FloatArray, targets: FloatArray, q: FloatArray, steps: int = NEWTON_STEPS
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Damped Newton steps on the tool pose for ``q (N, 6)`` towards ``targets (N, 4, 4)``
    (constants ``g (N or 1, 7, 4, 4)``), each row until below :data:`NEWTON_STOP`:
    ``(q, position error [m], rotation error [rad])`` ``(N,)``. The rotation error is
    the skew part of ``R_t R^T`` (the candidates are already close)."""
    q = q.copy()
    pos = np.full(q.shape[0], np.inf)
    rot = np.full(q.shape[0], np.inf)
    todo = np.arange(q.shape[0])
    for step in range(steps + 1):
        gk = g if g.shape[0] == 1 else g[todo]
        frame, jac = _pose_and_jacobian(gk, q[todo])
        t = targets[todo]
        d = t[:, :3, 3] - frame[:, :3, 3]
        r = t[:, :3, :3] @ np.swapaxes(frame[:, :3, :3], 1, 2)
        w = 0.5 * np.stack(
            [r[:, 2, 1] - r[:, 1, 2], r[:, 0, 2] - r[:, 2, 0], r[:, 1, 0] - r[:, 0, 1]], axis=1
        )
        pos[todo], rot[todo] = np.linalg.norm(d, axis=1), np.linalg.norm(w, axis=1)
        more = (pos[todo] > NEWTON_STOP) | (rot[todo] > NEWTON_STOP)
        if step == steps or not more.any():
            break
        todo, jac = todo[more], jac[more]
        e = np.concatenate([d[more], w[more]], axis=1)
        jt = np.swapaxes(jac, 1, 2)
        normal = jt @ jac + NEWTON_DAMPING * np.eye(6)
        q[todo] += np.linalg.solve(normal, jt @ e[..., None])[..., 0]
    return q, pos, rot


def complete(
    elimination: Elimination, targets: FloatArray
) -> tuple[FloatArray, np.ndarray, np.ndarray]:
    """Every solution the elimination finds, polished and distinct:
    ``(q (M, 16, 6), ok (M, 16), degenerate (M,))``, ``ok`` columns first (no numeric
    fallback; :class:`kinsim.ik.general_6r.solver.General6R` orders them by ``q3``). Compiled
    (:func:`kinsim.ik.general_6r.kernel.complete_many`)."""
    t = np.ascontiguousarray(targets, dtype=float)
    m = t.shape[0]
    q = np.empty((m, MAX_SOLUTIONS, 6))
    ok = np.empty((m, MAX_SOLUTIONS), dtype=bool)
    degenerate = np.empty(m, dtype=bool)
    e = elimination
    kernel.complete_many(
        e.g, e.g_inv, e.left, e.shifted, e.basis, e.has_basis, t, q, ok, degenerate
    )
    return q, ok, degenerate


def complete_reference(
    elimination: Elimination, targets: FloatArray
) -> tuple[FloatArray, np.ndarray, np.ndarray]:
    """:func:`complete` in numpy (the method before it was compiled: the reference its
    results are compared with, and the benchmark's baseline), eigenproblem 24 x 24."""
    q, ok, degenerate = elimination.roots(targets)
    mi, ki = np.nonzero(ok)
    g = elimination.g if elimination.g.shape[0] == 1 else elimination.g[mi]
    qp, pos, rot = newton(g, targets[mi], q[mi, ki])
    q[mi, ki] = qp
    ok[mi, ki] = (pos <= ACCEPT_TOL) & (rot <= ACCEPT_TOL) & np.isfinite(qp).all(axis=1)
    q = np.where(ok[..., None], q, 0.0)
    q, ok = pack(q, ok)
    return q, ok, degenerate
