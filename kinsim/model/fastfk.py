"""Compiled forward kinematics: the chain's kinematics traced once into a program
(:mod:`kinsim.model.fkprogram`) that one numba kernel replays over the batch, threaded over
the machine's cores (the loops: :mod:`.fk_kernels`).

FK gives the numbers of the scalar compiled walk of earlier releases (:meth:`Tables.walk_fk`,
the workspace kernels' walk) bit for bit; the Jacobian those of the numpy kernel of
:mod:`kinsim.model.chain`. numba is imported only when a kernel is first wanted
(:func:`kernels`): ``import kinsim`` and small batches (``kinsim fk``) never load it.
Compiled code is cached on disk by numba (``cache=True``), so a process pays the import and
the cache load once (~0.65 s, :data:`LOAD_BATCH`); the first compilation on a machine takes
seconds. Without numba (or with :data:`DISABLE_ENV` set) every batch goes through the numpy
kernel. Threads: numba's (``NUMBA_NUM_THREADS``, by default every core); a batch of at most
4,096 configurations stays on the calling thread.

:class:`~kinsim.model.chain.SerialChain` switches to the compiled kernel for a batch of at
least :data:`LOAD_BATCH` configurations, and for every batch once the kernels are loaded
(by a large batch, by IK, or by :func:`kernels` from code that knows it will need them,
such as the workspace maps and a run's measures); a command that loads no numba (``kinsim
fk`` of one pose) keeps the numpy kernel.
"""

from __future__ import annotations

import os
import threading
from collections.abc import Sequence
from dataclasses import dataclass
from functools import cached_property
from importlib import import_module
from types import ModuleType

import numpy as np

from kinsim.model import fkprogram, jit, trig
from kinsim.model.dh import DHTable
from kinsim.model.fkprogram import CosSin, Program, Value
from kinsim.model.transforms import FloatArray, exact_cos_sin

DISABLE_ENV = "KINSIM_NO_NUMBA"
"""Set this environment variable (to anything but ``""`` or ``"0"``) to keep numba unloaded:
every batch then goes through the numpy kernel."""
USE_BATCH = 1
"""Batches of at least this many configurations use compiled code once it is loaded: every
one. Below :data:`WALK_BATCH` FK runs the numpy kernel traced into a program (the same
bits, signs of zeros included; on the calling thread, so one configuration costs the
dispatch, ~5 us, against ~250-500 us through the numpy kernel's many small operations:
``benchmarks/fk.py``)."""
WALK_BATCH = 512
"""Batches of at least this many configurations take FK's compiled walk (threaded; equal
values, a zero's sign may differ from the numpy kernel's)."""
LOAD_BATCH = 4_000_000
"""A batch this large loads the compiled kernel: loading costs about 0.65 s in a fresh
process (numba's import ~0.25 s, then ~0.4 s to bring the cached machine code in on the
first call), about what the numpy kernel takes for 4,000,000 PUMA configurations."""

_lock = threading.Lock()
_loaded: list[ModuleType | None] = []


def disabled() -> bool:
    """True when :data:`DISABLE_ENV` asks for the numpy kernel only."""
    return os.environ.get(DISABLE_ENV, "") not in ("", "0")


def kernels() -> ModuleType | None:
    """The compiled kernels (importing numba on the first call), or None without numba."""
    if disabled():
        return None
    if not _loaded:
        with _lock:
            if not _loaded:
                try:
                    # numba is heavy: imported here, when a large batch first needs it.
                    _loaded.append(import_module("kinsim.model.fk_kernels"))
                    jit.watch()  # a first compile is said once (kinsim.model.jit)
                except ImportError:
                    _loaded.append(None)
    return _loaded[0]


def wanted(n: int) -> ModuleType | None:
    """The kernels if a batch of ``n`` configurations should use them, else None."""
    if n >= LOAD_BATCH or (n >= USE_BATCH and _loaded):
        return kernels()
    return None


_CONSTS = np.array([trig.INV_H, trig.H_HI, trig.H_LO, float(trig.MASK), trig.S3, trig.C2, trig.C4])
_CONSTS.setflags(write=False)


@dataclass(frozen=True, eq=False)
class Tables:
    """A chain's constants as the kernels take them (arrays are read-only).

    Attributes:
        links: ``(n, 6)`` rows ``[cos alpha, sin alpha, a, d, theta, prismatic]`` of the
            table in the modified convention.
        fixed: ``(n, 2)`` exact ``cos, sin`` of each prismatic row's constant theta.
        base: ``(4, 4)`` world_T_frame0.
        tool: ``(4, 4)`` frameN_T_tool.
        tool_identity: The tool transform is the identity (skipped).
    """

    links: FloatArray
    fixed: FloatArray
    base: FloatArray
    tool: FloatArray
    tool_identity: bool

    @classmethod
    def of(cls, modified: DHTable) -> Tables:
        """The tables of a DH table already in the modified convention."""
        links = np.zeros((modified.dof, 6))
        fixed = np.zeros((modified.dof, 2))
        for j, r in enumerate(modified.rows):
            ca, sa = exact_cos_sin(r.alpha)
            links[j] = (ca, sa, r.a, r.d, r.theta, 1.0 if r.is_prismatic else 0.0)
            if r.is_prismatic:
                fixed[j] = exact_cos_sin(r.theta)
        arrays = (links, fixed, modified.base.matrix.copy(), modified.tool.matrix.copy())
        for a in arrays:
            a.setflags(write=False)
        return cls(*arrays, tool_identity=modified.tool.is_identity)

    @cached_property
    def walk(self) -> Program:
        """The program of :meth:`walk_fk`: the scalar kernels' pose of the tool, row-major
        ``(N, 16)``."""
        return fkprogram.trace(self.links.shape[0], self.walk_fk, libm=True)

    def walk_fk(self, q: Sequence[Value], cos_sin: CosSin) -> list[list[Value]]:
        """world_T_tool as :func:`kinsim.model.fk_kernels._walk` and ``_tool`` compute it
        (the same operations in the same order), row-major: the compiled FK's numbers."""
        b = self.base
        x: list[Value] = [float(b[0, 0]), float(b[1, 0]), float(b[2, 0])]
        y: list[Value] = [float(b[0, 1]), float(b[1, 1]), float(b[2, 1])]
        z: list[Value] = [float(b[0, 2]), float(b[1, 2]), float(b[2, 2])]
        p: list[Value] = [float(b[0, 3]), float(b[1, 3]), float(b[2, 3])]
        for j, (ca, sa, a, d, theta, prismatic) in enumerate(self.links.tolist()):
            if a != 0.0:
                p = [p[k] + x[k] * a for k in range(3)]
            u = [y[k] * ca + z[k] * sa for k in range(3)]
            w = [y[k] * -sa + z[k] * ca for k in range(3)]
            if prismatic != 0.0:
                ct, st = float(self.fixed[j, 0]), float(self.fixed[j, 1])
                dd: Value = q[j] + d
            else:
                ct, st = cos_sin(q[j] + theta)
                dd = d
            x, y = (
                [x[k] * ct + u[k] * st for k in range(3)],
                [u[k] * ct - x[k] * st for k in range(3)],
            )
            z = w
            if prismatic != 0.0 or dd != 0.0:
                p = [p[k] + w[k] * dd for k in range(3)]
        if not self.tool_identity:
            t = self.tool.tolist()

            def col(c: int) -> list[Value]:
                return [(x[k] * t[0][c] + y[k] * t[1][c]) + z[k] * t[2][c] for k in range(3)]

            x, y, z, dp = col(0), col(1), col(2), col(3)
            p = [p[k] + dp[k] for k in range(3)]
        rows = [[x[r], y[r], z[r], p[r]] for r in range(3)]
        return [[*rows[0], *rows[1], *rows[2], 0.0, 0.0, 0.0, 1.0]]

    def args(self) -> tuple[object, ...]:
        """The leading kernel arguments (chain constants, trig tables)."""
        return (
            self.links,
            self.fixed,
            self.base,
            self.tool,
            self.tool_identity,
            _CONSTS,
            trig.COS_TABLE,
            trig.SIN_TABLE,
        )


def fk(k: ModuleType, tables: Tables, q: FloatArray) -> FloatArray:
    """``(N, 4, 4)`` world_T_tool of ``q (N, n)`` (C-contiguous float64) by kernel module ``k``."""
    out = np.empty((q.shape[0], 4, 4))
    tables.walk.run(k, q, out.reshape(-1, 16))
    return out


def positions_manipulability(
    k: ModuleType, tables: Tables, q: FloatArray
) -> tuple[FloatArray, FloatArray]:
    """``(N, 3)`` tool positions [m] and ``(N,)`` Yoshikawa manipulability of ``q (N, n)``."""
    out = np.empty((q.shape[0], 3))
    manip = np.empty(q.shape[0])
    k.positions_manipulability(q, *tables.args(), out, manip)
    return out, manip


def cells_manipulability(
    k: ModuleType,
    tables: Tables,
    q: FloatArray,
    origin: FloatArray,
    voxel: float,
    shape: tuple[int, int, int],
    centre: FloatArray,
) -> tuple[np.ndarray, FloatArray, FloatArray]:
    """For ``q (N, n)``: the flat index ``(N,)`` of the grid cell holding each tool point
    (-1 outside the grid with corner ``origin`` [m], cubic cells of edge ``voxel`` [m],
    ``shape`` cells), Yoshikawa's manipulability ``(N,)`` and the distance ``(N,)`` [m] of
    the tool point from ``centre``."""
    n = q.shape[0]
    cell = np.empty(n, dtype=np.int64)
    manip = np.empty(n)
    dist = np.empty(n)
    k.cells_manipulability(
        q,
        *tables.args(),
        np.asarray(origin, dtype=float),
        float(voxel),
        np.asarray(shape, dtype=np.int64),
        np.asarray(centre, dtype=float),
        cell,
        manip,
        dist,
    )
    return cell, manip, dist
