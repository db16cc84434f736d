"""numba kernels of the serial chain (imported only by :mod:`kinsim.model.fastfk`).

Each kernel walks the modified-DH chain of one configuration with the frame in 12 scalars
(rotation columns x, y, z and origin p) and the operations of the numpy kernel
(:meth:`kinsim.model.chain.SerialChain._chain`) in the same order, including the
table-driven cos/sin of :mod:`kinsim.model.trig`; without ``fastmath`` numba fuses no
multiply-add, so the numbers are the numpy kernel's. Batches are split into blocks over
``prange`` (one block per thread at a time).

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


@numba.njit(cache=True, parallel=True)
def fk(q, links, fixed, base, tool, tool_identity, consts, cos_tab, sin_tab, out):
    """``out (N, 4, 4)`` (bottom row already set) = world_T_tool of ``q (N, n)``."""
    n = q.shape[0]
    nblocks = (n + _BLOCK - 1) // _BLOCK
    none = np.empty((0, 6))
    for b in numba.prange(nblocks):
        for i in range(b * _BLOCK, min(n, (b + 1) * _BLOCK)):
            f = _walk(q, i, links, fixed, base, consts, cos_tab, sin_tab, none)
            if not tool_identity:
                f = _tool(f, tool)
            for c in range(4):
                out[i, 0, c] = f[3 * c + 0]
                out[i, 1, c] = f[3 * c + 1]
                out[i, 2, c] = f[3 * c + 2]


@numba.njit(cache=True, parallel=True)
def positions(q, links, fixed, base, tool, tool_identity, consts, cos_tab, sin_tab, out):
    """``out (N, 3)`` = the tool positions of ``q (N, n)`` [m]."""
    n = q.shape[0]
    nblocks = (n + _BLOCK - 1) // _BLOCK
    none = np.empty((0, 6))
    for b in numba.prange(nblocks):
        for i in range(b * _BLOCK, min(n, (b + 1) * _BLOCK)):
            f = _walk(q, i, links, fixed, base, consts, cos_tab, sin_tab, none)
            if not tool_identity:
                f = _tool(f, tool)
            out[i, 0] = f[9]
            out[i, 1] = f[10]
            out[i, 2] = f[11]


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
