"""A serial kinematic chain: forward kinematics, every DH frame, the geometric Jacobian.

:class:`SerialChain` is the kinematics of a DH table; :class:`kinsim.ik.robot.Robot` adds
inverse kinematics on top of it (one layer up, so that IK builds on this and not the
other way round).

Internally every table is brought to the modified convention (an exact regrouping, see
:meth:`DHTable.to_modified`), so one kernel serves both; frames of a standard-convention
table are recovered with a constant transform per frame. The kernel works on columns of
rotation matrices as separate 1-D arrays over the batch ("structure of arrays"), which
numpy evaluates far faster than stacks of small 4x4 matrix products. Large batches of
:meth:`SerialChain.fk` and :meth:`SerialChain.jacobian` go through compiled programs
(:mod:`kinsim.model.fastfk`: the same numbers, the Jacobian's traced from this kernel, ~3x
faster on one core and threaded); this kernel is the fallback and serves small batches.

Past the ~500-line guide on purpose: FK, every frame, the Jacobian and the accelerations
are one kernel's (the frame columns of :meth:`SerialChain._chain`, the chain's
constants); apart, each would reach into the others' internals.
"""

from __future__ import annotations

import numbers
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from kinsim.errors import ParameterError, ShapeError
from kinsim.model import fastfk, fkprogram
from kinsim.model.bounds import MAX_JOINT_VALUE
from kinsim.model.dh import Convention, DHTable
from kinsim.model.dh_text import dh_html, dh_text
from kinsim.model.fkprogram import CosSin, Program
from kinsim.model.transforms import FloatArray, exact_cos_sin, x_screw
from kinsim.model.trig import cos_sin

# Batches are processed in blocks of this many configurations so the working arrays stay
# in cache and under malloc's mmap threshold (larger temporaries are mapped and unmapped
# on every call, and the page faults cost more than the arithmetic); larger blocks
# amortise numpy's per-call overhead.
_BLOCK = 8192

_Vec = Any  # a 1-D float array over the batch, or a Python float while still constant
_Frame = tuple[
    tuple[_Vec, _Vec, _Vec],
    tuple[_Vec, _Vec, _Vec],
    tuple[_Vec, _Vec, _Vec],
    tuple[_Vec, _Vec, _Vec],
]


def real_array(value: ArrayLike, name: str, what: str) -> FloatArray:
    """``value`` as a float array, refusing what numpy would convert silently: complex
    numbers (their imaginary part dropped), ``None`` (NaN), booleans, text.

    Args:
        value: The argument as given.
        name: Its name, for the message (``q``, ``target``).
        what: What it holds, in words (``joint values [rad, m]``).

    Raises:
        ParameterError: naming ``name``, what was expected and what was given.
    """
    if isinstance(value, np.ndarray) and value.dtype == np.float64:
        return value
    try:
        arr = np.asarray(value)
    except ValueError:  # ragged nested lists
        raise ParameterError(name, f"expected an array of {what}, got ragged sequences") from None
    kind = arr.dtype.kind
    if kind in "iuf":
        return arr.astype(float, copy=False)
    if kind == "O":
        for index, item in np.ndenumerate(arr):
            if not isinstance(item, numbers.Real) or isinstance(item, bool):
                where = name + (str(list(index)) if index else "")
                raise ParameterError(name, f"expected real {what}, got {item!r} at {where}")
        return arr.astype(float)
    got = {"c": f"{arr.dtype} (complex numbers)", "b": "bool", "U": "text", "S": "bytes"}
    raise ParameterError(name, f"expected real {what}, got {got.get(kind, str(arr.dtype))}")


def _frame_from_matrix(m: FloatArray) -> _Frame:
    return tuple(tuple(float(m[r, c]) for r in range(3)) for c in range(4))  # type: ignore[return-value]


def _mul(a: _Vec, b: _Vec) -> _Vec:
    """``a * b`` that keeps exact constants symbolic (0.0 absorbs, 1.0 passes through)."""
    if isinstance(a, float):
        if a == 0.0:
            return 0.0
        if a == 1.0:
            return b
        if a == -1.0:
            return -b
    if isinstance(b, float):
        if b == 0.0:
            return 0.0
        if b == 1.0:
            return a
        if b == -1.0:
            return -a
    return a * b


def _add(a: _Vec, b: _Vec) -> _Vec:
    if isinstance(a, float) and a == 0.0:
        return b
    if isinstance(b, float) and b == 0.0:
        return a
    return a + b


def _sub(a: _Vec, b: _Vec) -> _Vec:
    if isinstance(b, float) and b == 0.0:
        return a
    if isinstance(a, float) and a == 0.0:
        return -b
    return a - b


def _lincomb(
    u: tuple[_Vec, _Vec, _Vec], cu: float, v: tuple[_Vec, _Vec, _Vec], cv: float
) -> tuple[_Vec, _Vec, _Vec]:
    """``cu*u + cv*v`` component-wise, skipping exact zeros and ones."""

    def one(a: _Vec, b: _Vec) -> _Vec:
        return _add(_mul(a, cu), _mul(b, cv))

    return (one(u[0], v[0]), one(u[1], v[1]), one(u[2], v[2]))


def _apply_fixed(frame: _Frame, m: FloatArray) -> _Frame:
    """``frame @ m`` for a constant 4x4 transform ``m``."""
    x, y, z, p = frame

    def col(c0: float, c1: float, c2: float) -> tuple[_Vec, _Vec, _Vec]:
        out = []
        for k in range(3):
            acc: _Vec = 0.0
            for coef, axis in ((c0, x), (c1, y), (c2, z)):
                acc = _add(acc, _mul(axis[k], coef))
            out.append(acc)
        return (out[0], out[1], out[2])

    nx = col(m[0, 0], m[1, 0], m[2, 0])
    ny = col(m[0, 1], m[1, 1], m[2, 1])
    nz = col(m[0, 2], m[1, 2], m[2, 2])
    dp = col(m[0, 3], m[1, 3], m[2, 3])
    np_ = (_add(p[0], dp[0]), _add(p[1], dp[1]), _add(p[2], dp[2]))
    return (nx, ny, nz, np_)


class SerialChain:
    """The kinematics of a serial robot described by a DH table.

    Attributes:
        table: The DH table as written (its own convention).
        name: Robot name.
        dof: Number of joints.
        joint_types: e.g. ``"RRRRRR"``; ``"P"`` marks a prismatic joint.
        joint_names: Joint names base to tip.
        limits: ``(dof, 2)`` read-only array of joint limits [rad] or strokes [m].
        prismatic: ``(dof,)`` read-only, True for a prismatic joint.
        kernel_tables: The chain's constants for the compiled kernels
            (:class:`kinsim.model.fastfk.Tables`).
    """

    def __init__(self, table: DHTable, source: Path | None = None) -> None:
        self.table = table
        self.source = source
        self.name = table.name
        self.dof = table.dof
        self.joint_types = table.joint_types
        self.joint_names = table.joint_names
        limits = np.array([[r.lower, r.upper] for r in table.rows], dtype=float)
        limits.setflags(write=False)
        self.limits = limits
        prismatic = np.array([r.is_prismatic for r in table.rows])
        prismatic.setflags(write=False)
        self.prismatic = prismatic
        self._modified = table.to_modified()
        rows = self._modified.rows
        self._links = [(*exact_cos_sin(r.alpha), r.a, r.d, r.theta, r.is_prismatic) for r in rows]
        self._base = self._modified.base.matrix
        self._tool = self._modified.tool.matrix
        self._tool_identity = self._modified.tool.is_identity
        self._accel: tuple[FloatArray, FloatArray, FloatArray, FloatArray] | None = None
        self._jac_programs: dict[bool, Program] = {}
        self._fk_prog: Program | None = None
        self._fk_all_prog: Program | None = None
        self.kernel_tables = fastfk.Tables.of(self._modified)
        # Standard-convention DH frame k = modified frame k @ Dx(a_k) Rx(alpha_k).
        self._frame_post: list[FloatArray | None] = [None] * (self.dof + 1)
        if table.convention is Convention.STANDARD:
            for k, r in enumerate(table.rows, start=1):
                if r.a != 0.0 or r.alpha != 0.0:
                    self._frame_post[k] = x_screw(r.alpha, r.a)

    def __repr__(self) -> str:
        kind = type(self).__name__
        return f"{kind}({self.name!r}, dof={self.dof}, joint_types={self.joint_types!r})"

    def __str__(self) -> str:
        """The DH table (``print(robot)``): its convention, a row per joint with its type,
        parameters and limits in mm and degrees, then the base and tool transforms."""
        return dh_text(self.table)

    def _repr_html_(self) -> str:
        """The DH table as an HTML table (Jupyter shows it for a robot on its own)."""
        return dh_html(self.table)

    # -----------------------------------------------------------------------------------
    # Batched kinematics

    def _q(
        self, q: ArrayLike, name: str = "q", bounded: bool = True
    ) -> tuple[FloatArray, tuple[int, ...]]:
        """``q`` as ``(N, dof)`` floats and its batch shape; real numbers only and, with
        ``bounded``, within ``MAX_JOINT_VALUE`` (NaN passes and gives NaN poses)."""
        if bounded:
            arr = real_array(q, name, "joint values [rad, m]")
        else:
            arr = np.asarray(q, dtype=float)
        if arr.ndim == 0 or arr.shape[-1] != self.dof:
            raise ShapeError(name, f"(..., {self.dof}) for {self.name}", arr.shape)
        if bounded:
            self._within_bounds(arr, name)
        return arr.reshape(-1, self.dof), arr.shape[:-1]

    def checked_q(self, q: ArrayLike, name: str = "q") -> FloatArray:
        """``q`` ``(..., dof)`` as floats, checked as every public call checks its joint
        values (see :meth:`fk`); ``name`` is the argument's name in the messages."""
        flat, batch = self._q(q, name)
        return flat.reshape(batch + (self.dof,))

    def _within_bounds(self, q: FloatArray, name: str) -> None:
        """Refuse a finite or infinite value of ``q`` ``(..., dof)`` beyond
        ``MAX_JOINT_VALUE`` (ParameterError naming the element).

        A minimum and a maximum over the whole batch (~4 ns a configuration) settle it;
        only when they fail (a value beyond, or NaN: it fails every comparison) does an
        elementwise test look for the value to name.
        """
        if q.size == 0:
            return
        bound = MAX_JOINT_VALUE
        v = q.ravel()
        if v.size <= 64:
            # Python's min and max skip a NaN unless it comes first, and then return it:
            # either way a value beyond the bound is not missed.
            values = v.tolist()
            if min(values) >= -bound and max(values) <= bound:
                return
        elif np.minimum.reduce(v) >= -bound and np.maximum.reduce(v) <= bound:
            return
        beyond = np.abs(q) > bound
        if not beyond.any():
            return
        index = tuple(int(i) for i in np.unravel_index(int(np.argmax(beyond)), q.shape))
        joint = index[-1]
        unit = "m (prismatic" if self.prismatic[joint] else "rad (revolute"
        raise ParameterError(
            name,
            f"expected values within [-{bound:g}, {bound:g}] {unit}, MAX_JOINT_VALUE), got "
            f"{float(q[index]):g} at {name}{list(index)} ({self.joint_names[joint]})",
        )

    def _chain(self, qt: Any, keep: bool, cos_sin: CosSin = cos_sin) -> list[_Frame]:
        """Walk the modified-DH chain for a block; ``qt`` is ``(dof, B)``.

        Returns frames 0..n (``keep``) or only frame n, each as columns x, y, z, p.
        Components that are still exact constants (0.0, 1.0) stay Python floats and cost
        nothing, which spares most of the work of the first joints. (Also run once on
        symbolic joint variables, ``qt`` a list, to trace the compiled programs.)
        """
        frame: _Frame = _frame_from_matrix(self._base)
        frames = [frame]
        for i, (ca, sa, a, d, theta, prismatic) in enumerate(self._links):
            x, y, z, p = frame
            if a != 0.0:
                p = (
                    _add(p[0], _mul(x[0], a)),
                    _add(p[1], _mul(x[1], a)),
                    _add(p[2], _mul(x[2], a)),
                )
            u = _lincomb(y, ca, z, sa)
            w = _lincomb(y, -sa, z, ca)
            ct: _Vec
            st: _Vec
            if prismatic:
                ct, st = exact_cos_sin(theta)
                dd: _Vec = qt[i] + d
            else:
                ct, st = cos_sin(qt[i] + theta if theta != 0.0 else qt[i])
                dd = d
            nx = tuple(_add(_mul(x[j], ct), _mul(u[j], st)) for j in range(3))
            ny = tuple(_sub(_mul(u[j], ct), _mul(x[j], st)) for j in range(3))
            if prismatic or dd != 0.0:
                p = (
                    _add(p[0], _mul(w[0], dd)),
                    _add(p[1], _mul(w[1], dd)),
                    _add(p[2], _mul(w[2], dd)),
                )
            frame = (nx, ny, w, p)
            if keep:
                frames.append(frame)
        return frames if keep else [frame]

    @staticmethod
    def _write(out: FloatArray, frame: _Frame) -> None:
        """Write a frame's columns into ``out[..., 4, 4]`` (already holding [0 0 0 1])."""
        for c in range(4):
            for r in range(3):
                out[:, r, c] = frame[c][r]

    def fk(self, q: ArrayLike) -> FloatArray:
        """Tool pose in the world frame, ``world_T_tool``.

        The compiled kernel answers once it is loaded, or for a huge batch
        (:func:`kinsim.model.fastfk.wanted` says when); the numbers are the same.

        Args:
            q: Joint variables ``(..., dof)`` [rad for R, m for P], real numbers within
                ``MAX_JOINT_VALUE`` (:mod:`kinsim.model.bounds`; NaN gives NaN).

        Returns:
            ``(..., 4, 4)`` homogeneous transforms.

        Raises:
            ShapeError: ``q`` is not ``(..., dof)``.
            ParameterError: a value beyond ``MAX_JOINT_VALUE`` (inf included), or not a
                real number (complex, None, text); the same for every call below.
        """
        flat, batch = self._q(q)
        return self._fk_rows(flat).reshape(batch + (4, 4))

    def _fk_rows(self, flat: FloatArray) -> FloatArray:
        """:meth:`fk` of ``(N, dof)`` floats, unchecked: any value, the kernels' own
        behaviour (what the bit-for-bit tests of the kernels feed)."""
        n = flat.shape[0]
        compiled = fastfk.wanted(n)
        if compiled is not None and n >= fastfk.WALK_BATCH:
            out: FloatArray = fastfk.fk(compiled, self.kernel_tables, np.ascontiguousarray(flat))
            return out
        if compiled is not None:  # the numpy kernel below, traced: the same bits, ~5 us a call
            out = np.empty((n, 4, 4))
            self._fk_program().run(compiled, np.ascontiguousarray(flat), out.reshape(n, 16))
            return out
        out = np.empty((n, 4, 4))
        out[:, 3, :3] = 0.0
        out[:, 3, 3] = 1.0
        qt = np.ascontiguousarray(flat.T)
        for s in range(0, n, _BLOCK):
            (frame,) = self._chain(qt[:, s : s + _BLOCK], keep=False)
            if not self._tool_identity:
                frame = _apply_fixed(frame, self._tool)
            self._write(out[s : s + _BLOCK], frame)
        return out

    def fk_all(self, q: ArrayLike) -> FloatArray:
        """Every DH frame 0..n in the world frame (frame 0 is the base frame).

        Frames follow the table's own convention: for a standard table frame *k* sits at
        the end of link *k*; for a modified table at joint *k*.

        Returns:
            ``(..., dof + 1, 4, 4)`` homogeneous transforms.
        """
        flat, batch = self._q(q)
        return self._fk_all_rows(flat).reshape(batch + (self.dof + 1, 4, 4))

    def _fk_all_rows(self, flat: FloatArray) -> FloatArray:
        """:meth:`fk_all` of ``(N, dof)`` floats, unchecked (as :meth:`_fk_rows`): the
        numpy kernel, or once the compiled kernels are loaded that kernel traced (the same
        bits, ~2x faster: ~200 against ~410 ns a PUMA configuration)."""
        n = flat.shape[0]
        compiled = fastfk.wanted(n)
        if compiled is not None:
            traced = np.empty((n, self.dof + 1, 4, 4))
            program = self._fk_all_program()
            program.run(compiled, np.ascontiguousarray(flat), traced.reshape(n, -1))
            return traced
        out = np.empty((n, self.dof + 1, 4, 4))
        out[:, :, 3, :3] = 0.0
        out[:, :, 3, 3] = 1.0
        qt = np.ascontiguousarray(flat.T)
        for s in range(0, n, _BLOCK):
            frames = self._chain(qt[:, s : s + _BLOCK], keep=True)
            for k, frame in enumerate(frames):
                post = self._frame_post[k]
                if post is not None:
                    frame = _apply_fixed(frame, post)
                self._write(out[s : s + _BLOCK, k], frame)
        return out

    @property
    def chain(self) -> SerialChain:
        """The serial chain this mechanism is: itself (see
        :attr:`kinsim.model.mechanism.Mechanism.chain`)."""
        return self

    @property
    def model_text(self) -> str | None:
        """Its DH table, exactly (``repr`` of plain floats; see
        :attr:`kinsim.model.mechanism.Mechanism.model_text`)."""
        return repr(self.table)

    @property
    def rate_limits(self) -> FloatArray:
        """``(dof, 3)`` the joints' published velocity, acceleration and jerk limits
        [rad/s, rad/s^2, rad/s^3 or m/s, ...]; ``inf`` where the model file gives none."""
        return np.array([[r.velocity, r.acceleration, r.jerk] for r in self.table.rows])

    def frame_offsets(self) -> list[FloatArray]:
        """``frame k of the table = modified frame k @ offset_k``, ``k = 0..n`` (identity
        for a modified table; ``Dx(a_k) Rx(alpha_k)`` for a standard one)."""
        return [np.eye(4) if p is None else p for p in self._frame_post]

    def accelerations(self, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike) -> FloatArray:
        """Classical acceleration of every DH frame and of the tool, world frame.

        Rows ``[ax ay az dwx dwy dwz]``: the origin's linear acceleration [m/s^2] and the
        angular acceleration [rad/s^2]; for the tool (last) ``J qdd + Jdot qd``.

        Args:
            q: Joint variables ``(..., dof)`` [rad, m].
            qd: Joint rates ``(..., dof)`` [rad/s, m/s].
            qdd: Joint accelerations ``(..., dof)`` [rad/s^2, m/s^2].

        Returns:
            ``(..., dof + 2, 6)``: frames ``0..n`` as :meth:`fk_all`, then the tool.
        """
        # Imported here: the kernel loads numba (about half a second), which FK never needs.
        from kinsim.model import acceleration

        q_r = real_array(q, "q", "joint values [rad, m]")
        if q_r.ndim and q_r.shape[-1] == self.dof:
            self._within_bounds(q_r, "q")
        qd_r = real_array(qd, "qd", "joint rates [rad/s, m/s]")
        qdd_r = real_array(qdd, "qdd", "joint accelerations [rad/s^2, m/s^2]")
        if self._accel is None:
            self._accel = acceleration.constants(self._modified, self.frame_offsets())
        return acceleration.accelerations(self._accel, self.name, q_r, qd_r, qdd_r)

    def jacobian(self, q: ArrayLike, frame: str = "world") -> FloatArray:
        """Geometric Jacobian at the tool point.

        Rows are ``[vx vy vz wx wy wz]``: the tool point's linear velocity [m/s] and the
        tool's angular velocity [rad/s] per unit joint rate.

        Args:
            q: Joint variables ``(..., dof)`` [rad, m].
            frame: ``"world"`` (the default; Robotics Toolbox's ``jacob0``, pinocchio's
                ``LOCAL_WORLD_ALIGNED``) or ``"tool"``: the same velocities expressed in
                the tool's axes, ``blockdiag(R^T, R^T) J_world`` with ``R = world_R_tool``
                (``jacobe``, pinocchio's ``LOCAL``).

        Returns:
            ``(..., 6, dof)``.

        Raises:
            ParameterError: ``frame`` is neither ``"world"`` nor ``"tool"``.
        """
        if frame == "world":
            return self._jacobian(q, with_pose=False)[1]
        if frame != "tool":
            raise ParameterError("frame", f"expected 'world' or 'tool', got {frame!r}")
        pose, jac = self._jacobian(q, with_pose=True)
        assert pose is not None
        tool_R_world = np.swapaxes(pose[..., :3, :3], -1, -2)
        out = np.empty_like(jac)
        out[..., :3, :] = tool_R_world @ jac[..., :3, :]
        out[..., 3:, :] = tool_R_world @ jac[..., 3:, :]
        return out

    def fk_jacobian(self, q: ArrayLike) -> tuple[FloatArray, FloatArray]:
        """``(fk(q), jacobian(q))`` from one walk of the chain (what Newton-type IK needs).

        Returns:
            ``(..., 4, 4)`` tool poses and ``(..., 6, dof)`` Jacobians.
        """
        pose, jac = self._jacobian(q, with_pose=True)
        assert pose is not None
        return pose, jac

    def _jacobian_entries(self, frames: list[_Frame]) -> tuple[_Frame, list[tuple[int, int, _Vec]]]:
        """The tool frame and the Jacobian's entries ``(row, joint, value)`` from frames
        0..n (entries not listed are zero)."""
        tip = frames[-1]
        if not self._tool_identity:
            tip = _apply_fixed(tip, self._tool)
        pt = tip[3]
        entries: list[tuple[int, int, _Vec]] = []
        for j in range(self.dof):
            z, o = frames[j + 1][2], frames[j + 1][3]
            if self._links[j][5]:
                entries += [(0, j, z[0]), (1, j, z[1]), (2, j, z[2])]
                continue
            rx, ry, rz = pt[0] - o[0], pt[1] - o[1], pt[2] - o[2]
            entries += [
                (0, j, z[1] * rz - z[2] * ry),
                (1, j, z[2] * rx - z[0] * rz),
                (2, j, z[0] * ry - z[1] * rx),
                (3, j, z[0]),
                (4, j, z[1]),
                (5, j, z[2]),
            ]
        return tip, entries

    def _fk_program(self) -> Program:
        """:meth:`_fk_rows`' numpy kernel traced: outputs the ``(4, 4)`` tool pose,
        row-major."""
        program = self._fk_prog
        if program is None:

            def kernel(q: list[fkprogram.Sym], cs: CosSin) -> list[list[fkprogram.Value]]:
                (tip,) = self._chain(q, keep=False, cos_sin=cs)
                if not self._tool_identity:
                    tip = _apply_fixed(tip, self._tool)
                return [[tip[c][r] for r in range(3) for c in range(4)] + [0.0, 0.0, 0.0, 1.0]]

            program = self._fk_prog = fkprogram.trace(self.dof, kernel)
        return program

    def _fk_all_program(self) -> Program:
        """:meth:`_fk_all_rows`' numpy kernel traced: outputs frames ``0..n``, each ``(4,
        4)`` row-major, one after the other."""
        program = self._fk_all_prog
        if program is None:

            def kernel(q: list[fkprogram.Sym], cs: CosSin) -> list[list[fkprogram.Value]]:
                row: list[fkprogram.Value] = []
                for k, frame in enumerate(self._chain(q, keep=True, cos_sin=cs)):
                    post = self._frame_post[k]
                    if post is not None:
                        frame = _apply_fixed(frame, post)
                    row += [frame[c][r] for r in range(3) for c in range(4)]
                    row += [0.0, 0.0, 0.0, 1.0]
                return [row]

            program = self._fk_all_prog = fkprogram.trace(self.dof, kernel)
        return program

    def _jacobian_program(self, with_pose: bool) -> Program:
        """:meth:`_jacobian`'s numpy kernel traced: outputs the ``(6, dof)`` Jacobian (and
        the ``(4, 4)`` tool pose), row-major."""
        program = self._jac_programs.get(with_pose)
        if program is None:

            def kernel(q: list[fkprogram.Sym], cs: CosSin) -> list[list[fkprogram.Value]]:
                tip, entries = self._jacobian_entries(self._chain(q, keep=True, cos_sin=cs))
                jac: list[fkprogram.Value] = [0.0] * (6 * self.dof)
                for r, j, v in entries:
                    jac[r * self.dof + j] = v
                if not with_pose:
                    return [jac]
                pose = [tip[c][r] for r in range(3) for c in range(4)] + [0.0, 0.0, 0.0, 1.0]
                return [jac, pose]

            program = self._jac_programs[with_pose] = fkprogram.trace(self.dof, kernel)
        return program

    def _jacobian(self, q: ArrayLike, with_pose: bool) -> tuple[FloatArray | None, FloatArray]:
        flat, batch = self._q(q)
        pose, jac = self._jacobian_rows(flat, with_pose)
        shaped = None if pose is None else pose.reshape(batch + (4, 4))
        return shaped, jac.reshape(batch + (6, self.dof))

    def _jacobian_rows(
        self, flat: FloatArray, with_pose: bool
    ) -> tuple[FloatArray | None, FloatArray]:
        """``(N, 4, 4)`` poses (``with_pose``) and ``(N, 6, dof)`` Jacobians of ``(N, dof)``
        floats, unchecked (as :meth:`_fk_rows`)."""
        n = flat.shape[0]
        compiled = fastfk.wanted(n)
        if compiled is not None:
            # The numpy kernel below, traced and compiled: the same numbers, threaded.
            jac_c = np.empty((n, 6, self.dof))
            pose_c = np.empty((n, 4, 4)) if with_pose else None
            self._jacobian_program(with_pose).run(
                compiled,
                np.ascontiguousarray(flat),
                jac_c.reshape(n, -1),
                None if pose_c is None else pose_c.reshape(n, 16),
            )
            return pose_c, jac_c
        out = np.zeros((n, 6, self.dof))
        pose = None
        if with_pose:
            pose = np.empty((n, 4, 4))
            pose[:, 3, :3] = 0.0
            pose[:, 3, 3] = 1.0
        qt = np.ascontiguousarray(flat.T)
        for s in range(0, n, _BLOCK):
            blk = out[s : s + _BLOCK]
            tip, entries = self._jacobian_entries(self._chain(qt[:, s : s + _BLOCK], keep=True))
            if pose is not None:
                self._write(pose[s : s + _BLOCK], tip)
            for r, j, v in entries:
                blk[:, r, j] = v
        return pose, out

    # -----------------------------------------------------------------------------------
    # Limits and IK

    def within_limits(self, q: ArrayLike, tol: float = 0.0) -> np.ndarray:
        """Boolean ``(...)``: every joint of ``q`` within its limits (``tol`` of slack)."""
        flat, batch = self._q(q, bounded=False)
        inside = (flat >= self.limits[:, 0] - tol) & (flat <= self.limits[:, 1] + tol)
        return np.all(inside, axis=-1).reshape(batch)

    def random_q(self, n: int, rng: np.random.Generator) -> FloatArray:
        """``(n, dof)`` configurations drawn uniformly within the joint limits."""
        return rng.uniform(self.limits[:, 0], self.limits[:, 1], size=(n, self.dof))

    @property
    def reach(self) -> float:
        """An upper bound of the distance [m] from frame 0 to any DH frame or the tool:
        the chain's length scale (``sum |a| + |d|`` plus strokes and the tool offset)."""
        m = self._modified
        total = sum(
            abs(r.a) + abs(r.d) + (max(abs(r.lower), abs(r.upper)) if r.is_prismatic else 0)
            for r in m.rows
        )
        return float(total + np.linalg.norm(m.tool.translation))

    def manipulability(self, q: ArrayLike) -> FloatArray:
        """Yoshikawa's measure ``(...)``: the product of the Jacobian's singular values.

        Once the compiled acceleration kernel is loaded (a run's rates load it), the
        Jacobians come from it, a column per unit joint acceleration at rest (``J e_k``,
        equal to :meth:`jacobian` to ~1e-16, ~4x faster for the few samples a recording
        keeps); before, from :meth:`jacobian` (no numba loaded for it).
        """
        if self._accel is None:
            return manipulability(self.jacobian(q))
        flat, batch = self._q(q)
        n, dof = flat.shape[0], self.dof
        if n == 0:
            return np.zeros(batch)
        cols = self.accelerations(
            np.repeat(flat, dof, axis=0), np.zeros((n * dof, dof)), np.tile(np.eye(dof), (n, 1))
        )[:, -1, :]
        jac = cols.reshape(n, dof, 6).transpose(0, 2, 1)
        return manipulability(jac).reshape(batch)


def manipulability(jac: FloatArray) -> FloatArray:
    """Yoshikawa's measure of Jacobians ``(..., 6, n)``: the product of their singular values
    (NaN for a Jacobian with a NaN, as from NaN joint values, where LAPACK would raise)."""
    finite = np.isfinite(jac).all(axis=(-1, -2))
    if finite.all():
        return np.prod(np.linalg.svd(jac, compute_uv=False), axis=-1)
    out = np.full(jac.shape[:-2], np.nan)
    out[finite] = np.prod(np.linalg.svd(jac[finite], compute_uv=False), axis=-1)
    return out
