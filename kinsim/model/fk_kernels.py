"""numba kernels of the serial chain (imported only by :mod:`kinsim.model.fastfk`).

The workspace kernels walk the modified-DH chain of one configuration with the frame in 12
scalars (rotation columns x, y, z and origin p) and the operations of the numpy kernel
(:meth:`kinsim.model.chain.SerialChain._chain`) in the same order, including the
table-driven cos/sin of :mod:`kinsim.model.trig`; without ``fastmath`` numba fuses no
multiply-add, so the numbers are the numpy kernel's. Batches are split into blocks over
``prange`` (one block per thread at a time).

FK and the Jacobian run as programs (:func:`run`): the kinematics traced once per chain
(:mod:`kinsim.model.fkprogram`) and replayed an instruction at a time over a block of
configurations, each instruction a loop that LLVM vectorises.

Arguments shared by the kernels (built by :class:`kinsim.model.fastfk.Tables`):
``links (n, 6)`` rows ``[cos alpha, sin alpha, a, d, theta, prismatic]``; ``fixed (n, 2)``
the exact ``cos, sin`` of a prismatic row's constant theta; ``base, tool (4, 4)``;
``consts`` the reduction constants of :mod:`kinsim.model.trig`; ``cos_tab, sin_tab`` its
tables. Every constant is an argument, never a global, so that numba's on-disk cache
(keyed by this file) never holds a stale value.
"""

from __future__ import annotations

import math

import numba
import numpy as np

_BLOCK = 1024  # configurations a thread takes at a time


@numba.njit(cache=True, inline="always")
def _cos_sin(x, consts, cos_tab, sin_tab):
    kf = np.rint(x * consts[0])
    if not abs(kf) < 9.0e18:  # NaN, inf, or beyond int64: libm (NaN for NaN and inf)
        return math.cos(x), math.sin(x)
    r = x - kf * consts[1]
    r -= kf * consts[2]
    idx = np.int64(kf) & np.int64(consts[3])
    ck = cos_tab[idx]
    sk = sin_tab[idx]
    r2 = r * r
    sr = r2 * consts[4]
    sr *= r
    sr += r
    em = r2 * consts[6]
    em += consts[5]
    em *= r2
    c = ck * em
    c += ck
    c -= sk * sr
    s = sk * em
    s += sk
    s += ck * sr
    return c, s


@numba.njit(cache=True, inline="always")
def _walk(q, i, links, fixed, base, consts, cos_tab, sin_tab, frames):
    """Frame n of ``q[i]`` as 12 scalars; frames 1..n into ``frames (n, 4)`` rows
    ``[z0, z1, z2, -]`` and origins when ``frames.shape[0] > 0`` (z axes and origins)."""
    x0, x1, x2 = base[0, 0], base[1, 0], base[2, 0]
    y0, y1, y2 = base[0, 1], base[1, 1], base[2, 1]
    z0, z1, z2 = base[0, 2], base[1, 2], base[2, 2]
    p0, p1, p2 = base[0, 3], base[1, 3], base[2, 3]
    keep = frames.shape[0] > 0
    for j in range(links.shape[0]):
        ca = links[j, 0]
        sa = links[j, 1]
        a = links[j, 2]
        if a != 0.0:
            p0 = p0 + x0 * a
            p1 = p1 + x1 * a
            p2 = p2 + x2 * a
        u0 = y0 * ca + z0 * sa
        u1 = y1 * ca + z1 * sa
        u2 = y2 * ca + z2 * sa
        w0 = y0 * -sa + z0 * ca
        w1 = y1 * -sa + z1 * ca
        w2 = y2 * -sa + z2 * ca
        if links[j, 5] != 0.0:
            ct = fixed[j, 0]
            st = fixed[j, 1]
            dd = q[i, j] + links[j, 3]
        else:
            ct, st = _cos_sin(q[i, j] + links[j, 4], consts, cos_tab, sin_tab)
            dd = links[j, 3]
        nx0 = x0 * ct + u0 * st
        nx1 = x1 * ct + u1 * st
        nx2 = x2 * ct + u2 * st
        y0 = u0 * ct - x0 * st
        y1 = u1 * ct - x1 * st
        y2 = u2 * ct - x2 * st
        x0, x1, x2 = nx0, nx1, nx2
        z0, z1, z2 = w0, w1, w2
        if links[j, 5] != 0.0 or dd != 0.0:
            p0 = p0 + w0 * dd
            p1 = p1 + w1 * dd
            p2 = p2 + w2 * dd
        if keep:
            frames[j, 0] = z0
            frames[j, 1] = z1
            frames[j, 2] = z2
            frames[j, 3] = p0
            frames[j, 4] = p1
            frames[j, 5] = p2
    return x0, x1, x2, y0, y1, y2, z0, z1, z2, p0, p1, p2


@numba.njit(cache=True, inline="always")
def _tool(f, tool):
    """``frame @ tool`` in the numpy kernel's order (``_apply_fixed``)."""
    x0, x1, x2, y0, y1, y2, z0, z1, z2, p0, p1, p2 = f
    t = tool
    return (
        (x0 * t[0, 0] + y0 * t[1, 0]) + z0 * t[2, 0],
        (x1 * t[0, 0] + y1 * t[1, 0]) + z1 * t[2, 0],
        (x2 * t[0, 0] + y2 * t[1, 0]) + z2 * t[2, 0],
        (x0 * t[0, 1] + y0 * t[1, 1]) + z0 * t[2, 1],
        (x1 * t[0, 1] + y1 * t[1, 1]) + z1 * t[2, 1],
        (x2 * t[0, 1] + y2 * t[1, 1]) + z2 * t[2, 1],
        (x0 * t[0, 2] + y0 * t[1, 2]) + z0 * t[2, 2],
        (x1 * t[0, 2] + y1 * t[1, 2]) + z1 * t[2, 2],
        (x2 * t[0, 2] + y2 * t[1, 2]) + z2 * t[2, 2],
        p0 + ((x0 * t[0, 3] + y0 * t[1, 3]) + z0 * t[2, 3]),
        p1 + ((x1 * t[0, 3] + y1 * t[1, 3]) + z1 * t[2, 3]),
        p2 + ((x2 * t[0, 3] + y2 * t[1, 3]) + z2 * t[2, 3]),
    )


@numba.njit(cache=True, inline="always")
def _det(g, m):
    """Determinant of the leading ``m x m`` block of ``g`` (destroyed): Gaussian
    elimination with partial pivoting."""
    det = 1.0
    for k in range(m):
        piv = k
        best = abs(g[k, k])
        for r in range(k + 1, m):
            if abs(g[r, k]) > best:
                best = abs(g[r, k])
                piv = r
        if best == 0.0:
            return 0.0
        if piv != k:
            for c in range(m):
                g[k, c], g[piv, c] = g[piv, c], g[k, c]
            det = -det
        det *= g[k, k]
        inv = 1.0 / g[k, k]
        for r in range(k + 1, m):
            f = g[r, k] * inv
            if f != 0.0:
                for c in range(k + 1, m):
                    g[r, c] -= f * g[k, c]
    return det


@numba.njit(cache=True, inline="always")
def _manipulability(links, frames, jac, gram, px, py, pz):
    """Yoshikawa's measure at tool point ``p`` from frames 1..n (z axes, origins)."""
    dof = links.shape[0]
    for j in range(dof):
        zx, zy, zz = frames[j, 0], frames[j, 1], frames[j, 2]
        if links[j, 5] != 0.0:
            jac[0, j], jac[1, j], jac[2, j] = zx, zy, zz
            jac[3, j] = jac[4, j] = jac[5, j] = 0.0
        else:
            rx, ry, rz = px - frames[j, 3], py - frames[j, 4], pz - frames[j, 5]
            jac[0, j] = zy * rz - zz * ry
            jac[1, j] = zz * rx - zx * rz
            jac[2, j] = zx * ry - zy * rx
            jac[3, j], jac[4, j], jac[5, j] = zx, zy, zz
    if dof == 6:
        # Square: |det J| directly (better conditioned than the Gram matrix).
        for r in range(6):
            for c in range(6):
                gram[r, c] = jac[r, c]
        return abs(_det(gram, 6))
    m = min(dof, 6)
    for r in range(m):
        for c in range(r, m):
            acc = 0.0
            if dof < 6:
                for k in range(6):
                    acc += jac[k, r] * jac[k, c]
            else:
                for k in range(dof):
                    acc += jac[r, k] * jac[c, k]
            gram[r, c] = acc
            gram[c, r] = acc
    det = _det(gram, m)
    return math.sqrt(det) if det > 0.0 else 0.0


@numba.njit(cache=True, parallel=True)
def positions_manipulability(
    q, links, fixed, base, tool, tool_identity, consts, cos_tab, sin_tab, out, manip
):
    """Tool positions ``out (N, 3)`` [m] and Yoshikawa's measure ``manip (N,)``.

    The measure is the product of the singular values of the geometric Jacobian
    (``6 x n``, rows ``[v; w]`` at the tool point): ``|det J|`` for ``n = 6``, else
    ``sqrt(det(J^T J))`` (``n < 6``) or ``sqrt(det(J J^T))`` (``n > 6``), clamped at 0.
    """
    n = q.shape[0]
    dof = links.shape[0]
    nblocks = (n + _BLOCK - 1) // _BLOCK
    for b in numba.prange(nblocks):
        frames = np.empty((dof, 6))
        jac = np.empty((6, dof))
        gram = np.empty((6, 6))
        for i in range(b * _BLOCK, min(n, (b + 1) * _BLOCK)):
            f = _walk(q, i, links, fixed, base, consts, cos_tab, sin_tab, frames)
            if not tool_identity:
                f = _tool(f, tool)
            out[i, 0], out[i, 1], out[i, 2] = f[9], f[10], f[11]
            manip[i] = _manipulability(links, frames, jac, gram, f[9], f[10], f[11])


@numba.njit(cache=True, parallel=True)
def cells_manipulability(
    q,
    links,
    fixed,
    base,
    tool,
    tool_identity,
    consts,
    cos_tab,
    sin_tab,
    origin,
    voxel,
    shape,
    centre,
    cell,
    manip,
    dist,
):
    """For each configuration: the flat (C-order) index ``cell (N,)`` of the grid cell
    holding the tool point (-1 outside the grid ``origin (3,)``, ``voxel``, ``shape (3,)``;
    the far face counts as inside, as in :meth:`kinsim.workspace.grid.Grid.cells`),
    Yoshikawa's measure ``manip (N,)`` and the distance ``dist (N,)`` [m] of the tool point
    from ``centre (3,)``."""
    n = q.shape[0]
    dof = links.shape[0]
    nblocks = (n + _BLOCK - 1) // _BLOCK
    for b in numba.prange(nblocks):
        frames = np.empty((dof, 6))
        jac = np.empty((6, dof))
        gram = np.empty((6, 6))
        ijk = np.empty(3, dtype=np.int64)
        for i in range(b * _BLOCK, min(n, (b + 1) * _BLOCK)):
            f = _walk(q, i, links, fixed, base, consts, cos_tab, sin_tab, frames)
            if not tool_identity:
                f = _tool(f, tool)
            inside = True
            for a in range(3):
                rel = (f[9 + a] - origin[a]) / voxel
                k = np.int64(math.floor(rel)) if abs(rel) < 9.0e18 else np.int64(-1)
                if k == shape[a] and rel <= shape[a] + 1e-9:
                    k = shape[a] - 1
                if k < 0 or k >= shape[a] or rel != rel:
                    inside = False
                ijk[a] = k
            cell[i] = (ijk[0] * shape[1] + ijk[1]) * shape[2] + ijk[2] if inside else -1
            dx, dy, dz = f[9] - centre[0], f[10] - centre[1], f[11] - centre[2]
            dist[i] = math.sqrt(dx * dx + dy * dy + dz * dz)
            manip[i] = _manipulability(links, frames, jac, gram, f[9], f[10], f[11])


# ---------------------------------------------------------------------------------------
# Straight-line programs over blocks of configurations (kinsim.model.fkprogram traces them)

OP_LOAD_Q = 0  # r[dst] = q[:, b]
OP_MUL = 1  # r[dst] = r[a] * r[b]
OP_MUL_C = 2  # r[dst] = r[a] * c
OP_ADD = 3  # r[dst] = r[a] + r[b]
OP_ADD_C = 4  # r[dst] = r[a] + c
OP_SUB = 5  # r[dst] = r[a] - r[b]
OP_SUB_C = 6  # r[dst] = r[a] - c
OP_C_SUB = 7  # r[dst] = c - r[a]
OP_NEG = 8  # r[dst] = -r[a]
OP_COS_SIN = 9  # r[dst], r[b] = cos, sin of r[a] (trig.cos_sin: NaN, inf give NaN)
OP_COS_SIN_LIBM = 10  # the same, libm beyond the table's reach (as _cos_sin)
OP_STORE = 11  # out[:, b] = r[a] (out1 if dst == 0 else out2)
OP_STORE_C = 12  # out[:, b] = c

SUB = 128
"""Configurations a program's block holds (its registers stay in the first-level caches)."""
_CHUNK = 8  # blocks a thread takes at a time
_SERIAL = 32  # a batch of at most this many blocks runs on the calling thread alone
_TWO63 = 9.223372036854775808e18


@numba.njit(cache=True)
def _block(q, s, m, code, const, consts, cos_tab, sin_tab, reg, idx, xs, out1, out2):
    """Run ``code`` on configurations ``s .. s + m`` (``m <= SUB``) with registers ``reg``
    (``LOAD_Q`` and ``STORE`` keep the joint or column in ``b``, ``STORE`` its output in
    ``dst``).

    Every arithmetic instruction is one loop over the block, which LLVM vectorises; the
    table look-ups of the cosines run as a loop of their own, since a gather through a
    computed index keeps a loop from being vectorised.
    """
    inv_h, h_hi, h_lo = consts[0], consts[1], consts[2]
    mask = np.int64(consts[3])
    s3, c2, c4 = consts[4], consts[5], consts[6]
    for k in range(code.shape[0]):
        # Rows are indexed in place, never taken as views: a view costs a reference
        # count (two atomic operations), as much as a short loop's arithmetic.
        op = code[k, 0]
        d = code[k, 1]
        a = code[k, 2]
        b = code[k, 3]
        c = const[k]
        if op == OP_MUL:
            for i in range(m):
                reg[d, i] = reg[a, i] * reg[b, i]
        elif op == OP_MUL_C:
            for i in range(m):
                reg[d, i] = reg[a, i] * c
        elif op == OP_ADD:
            for i in range(m):
                reg[d, i] = reg[a, i] + reg[b, i]
        elif op == OP_ADD_C:
            for i in range(m):
                reg[d, i] = reg[a, i] + c
        elif op == OP_SUB:
            for i in range(m):
                reg[d, i] = reg[a, i] - reg[b, i]
        elif op == OP_SUB_C:
            for i in range(m):
                reg[d, i] = reg[a, i] - c
        elif op == OP_C_SUB:
            for i in range(m):
                reg[d, i] = c - reg[a, i]
        elif op == OP_NEG:
            for i in range(m):
                reg[d, i] = -reg[a, i]
        elif op == OP_LOAD_Q:
            for i in range(m):
                reg[d, i] = q[s + i, b]
        elif op in (OP_COS_SIN, OP_COS_SIN_LIBM):
            # xs: the reduced angle r (and the angle); the cos and sin registers hold the
            # table's cos k h, sin k h until the series finishes them.
            limit = _TWO63 if op == OP_COS_SIN else 9.0e18
            bad = 0
            for i in range(m):
                x = reg[a, i]
                kf = np.rint(x * inv_h)
                big = not abs(kf) < limit  # NaN too (written so that LLVM vectorises)
                bad += big
                r = x - kf * h_hi
                r -= kf * h_lo
                # numpy's astype(int64) of NaN or |k| >= 2**63 gives -2**63: index 0
                idx[i] = np.int64(0.0 if big else kf) & mask
                xs[SUB + i] = x
                xs[i] = r
            for i in range(m):
                reg[d, i] = cos_tab[idx[i]]
                reg[b, i] = sin_tab[idx[i]]
            for i in range(m):
                r = xs[i]
                ck = reg[d, i]
                sk = reg[b, i]
                r2 = r * r
                sr = r2 * s3
                sr *= r
                sr += r
                em = r2 * c4
                em += c2
                em *= r2
                cc = ck * em
                cc += ck
                cc -= sk * sr
                ss = sk * em
                ss += sk
                ss += ck * sr
                reg[d, i] = cc
                reg[b, i] = ss
            if op == OP_COS_SIN_LIBM and bad > 0:
                for i in range(m):
                    x = xs[SUB + i]
                    if not abs(np.rint(x * inv_h)) < limit:
                        reg[d, i] = math.cos(x)
                        reg[b, i] = math.sin(x)
        elif op == OP_STORE:
            if d == 0:
                for i in range(m):
                    out1[s + i, b] = reg[a, i]
            else:
                for i in range(m):
                    out2[s + i, b] = reg[a, i]
        elif op == OP_STORE_C:
            if d == 0:
                for i in range(m):
                    out1[s + i, b] = c
            else:
                for i in range(m):
                    out2[s + i, b] = c


@numba.njit(cache=True, parallel=True)
def run(q, code, const, nreg, consts, cos_tab, sin_tab, out1, out2):
    """Run the program ``code (K, 4)`` ``[op, dst, a, b]`` with constants ``const (K,)``
    on every configuration of ``q (N, n)``, writing ``out1 (N, k1)`` and ``out2 (N, k2)``.

    A batch of more than ``_SERIAL`` blocks is spread over numba's threads
    (``NUMBA_NUM_THREADS``, by default every core) in chunks taken as threads come free;
    a smaller one runs on the calling thread, paying no thread start-up.
    """
    n = q.shape[0]
    nblocks = (n + SUB - 1) // SUB
    if nblocks <= _SERIAL:
        reg = np.empty((nreg, SUB))
        idx = np.empty(2 * SUB, dtype=np.int64)
        xs = np.empty(2 * SUB)
        for blk in range(nblocks):
            s = blk * SUB
            m = min(n, s + SUB) - s
            _block(q, s, m, code, const, consts, cos_tab, sin_tab, reg, idx, xs, out1, out2)
        return
    nchunks = (nblocks + _CHUNK - 1) // _CHUNK
    for ch in numba.prange(nchunks):
        reg = np.empty((nreg, SUB))
        idx = np.empty(2 * SUB, dtype=np.int64)
        xs = np.empty(2 * SUB)
        for blk in range(ch * _CHUNK, min(nblocks, (ch + 1) * _CHUNK)):
            s = blk * SUB
            m = min(n, s + SUB) - s
            _block(q, s, m, code, const, consts, cos_tab, sin_tab, reg, idx, xs, out1, out2)
