"""Kinematics traced once into a straight-line program that a compiled kernel runs.

A chain's forward kinematics (or its Jacobian) is the same sequence of floating-point
operations for every configuration; only the joint variables change. :func:`trace` runs a
kernel written for numpy (or for numba's scalar loop) once on symbolic joint variables and
records each operation that touches them; operations on constants alone are done there and
then, by Python in double precision, as the kernel does them. The compiled interpreter
(:func:`kinsim.model.fk_kernels.run`) then replays the program over blocks of
configurations, one vectorised loop an instruction, threaded over the batch.

Because the program holds exactly the traced kernel's operations in its order, with its
constants, and IEEE arithmetic without contraction gives the same bits whichever machine
code does it, the compiled results equal the traced kernel's bit for bit (signed zeros and
NaN included): the rules of the kernel (which exact zeros it skips, how it reduces angles)
live in one place, the kernel, and are not written a second time.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from types import ModuleType
from typing import Any

import numpy as np

from kinsim.model import trig
from kinsim.model.transforms import FloatArray

# Opcodes: kinsim.model.fk_kernels.OP_* (repeated here so that tracing never loads numba).
_LOAD_Q, _MUL, _MUL_C, _ADD, _ADD_C, _SUB, _SUB_C, _C_SUB, _NEG = range(9)
_COS_SIN, _COS_SIN_LIBM, _STORE, _STORE_C = 9, 10, 11, 12

Value = Any
"""A traced value: a :class:`Sym` (depends on the joint variables) or a Python float."""


class Sym:
    """A value that depends on the joint variables; arithmetic on it is recorded."""

    __slots__ = ("id", "tape")
    __array_ufunc__ = None  # numpy scalars defer to the reflected operators below

    def __init__(self, tape: _Tape) -> None:
        self.tape = tape
        self.id = len(tape.ops)

    def _op(self, op: int, other: object, const_op: int, swap: bool = False) -> Sym:
        if isinstance(other, Sym):
            a, b = (other, self) if swap else (self, other)
            return self.tape.emit(op, a.id, b.id, 0.0)
        return self.tape.emit(const_op, self.id, -1, float(other))  # type: ignore[arg-type]

    def __mul__(self, other: object) -> Sym:
        return self._op(_MUL, other, _MUL_C)

    def __rmul__(self, other: object) -> Sym:
        # IEEE multiplication commutes bit for bit.
        return self._op(_MUL, other, _MUL_C)

    def __add__(self, other: object) -> Sym:
        return self._op(_ADD, other, _ADD_C)

    def __radd__(self, other: object) -> Sym:
        return self._op(_ADD, other, _ADD_C)

    def __sub__(self, other: object) -> Sym:
        return self._op(_SUB, other, _SUB_C)

    def __rsub__(self, other: object) -> Sym:
        return self._op(_SUB, other, _C_SUB, swap=True)

    def __neg__(self) -> Sym:
        return self.tape.emit(_NEG, self.id, -1, 0.0)


class _Tape:
    """The recorded operations in SSA form: ``(op, a, b, const)``, one value each."""

    def __init__(self) -> None:
        self.ops: list[tuple[int, int, int, float]] = []

    def emit(self, op: int, a: int, b: int, const: float) -> Sym:
        sym = Sym(self)
        self.ops.append((op, a, b, const))
        return sym


CosSin = Callable[[Value], tuple[Value, Value]]


@dataclass(frozen=True, eq=False)
class Program:
    """A traced kinematics program for :func:`kinsim.model.fk_kernels.run`.

    Attributes:
        code: ``(K, 4)`` read-only int64 instructions ``[op, dst, a, b]``.
        const: ``(K,)`` read-only float64 constant operand of each instruction.
        nreg: Registers (rows of ``SUB`` configurations) the program needs.
        widths: Columns of each of the (up to two) outputs.
    """

    code: np.ndarray
    const: FloatArray
    nreg: int
    widths: tuple[int, int]

    def run(
        self, k: ModuleType, q: FloatArray, out1: FloatArray, out2: FloatArray | None = None
    ) -> None:
        """Fill ``out1 (N, widths[0])`` (and ``out2``) for ``q (N, n)`` (C-contiguous)."""
        n = q.shape[0]
        if out1.shape != (n, self.widths[0]) or (
            (n, self.widths[1]) != ((n, 0) if out2 is None else out2.shape)
        ):
            raise ValueError("the outputs do not match the program's widths")
        k.run(
            q,
            self.code,
            self.const,
            self.nreg,
            _TRIG,
            trig.COS_TABLE,
            trig.SIN_TABLE,
            out1,
            _NONE if out2 is None else out2,
        )


_NONE = np.empty((0, 0))
# (writable: numba types a read-only array apart, which would mean a second compilation)
_TRIG = np.array([trig.INV_H, trig.H_HI, trig.H_LO, float(trig.MASK), trig.S3, trig.C2, trig.C4])
_TRIG.setflags(write=False)


def trace(
    dof: int,
    kernel: Callable[[list[Sym], CosSin], Sequence[Sequence[Value]]],
    libm: bool = False,
) -> Program:
    """The program of ``kernel(q, cos_sin)``, which returns one or two output rows (each a
    sequence of values, column by column) from ``dof`` symbolic joint variables ``q``.

    Args:
        dof: Number of joint variables.
        kernel: The computation, written once for arrays and floats.
        libm: ``cos_sin`` falls back to the C library beyond the table's reach, as
            :func:`kinsim.model.fk_kernels._cos_sin` does (else: as
            :func:`kinsim.model.trig.cos_sin`, NaN there).
    """
    tape = _Tape()
    q = [tape.emit(_LOAD_Q, j, -1, 0.0) for j in range(dof)]
    sines: dict[int, int] = {}  # cosine's value id -> sine's value id

    def cos_sin(x: Value) -> tuple[Value, Value]:
        if not isinstance(x, Sym):
            raise TypeError("a traced cos_sin takes a joint-dependent value")
        c = tape.emit(_COS_SIN_LIBM if libm else _COS_SIN, x.id, -1, 0.0)
        s = tape.emit(-1, c.id, -1, 0.0)  # the sine: written by the cosine's instruction
        sines[c.id] = s.id
        return c, s

    outputs = kernel(q, cos_sin)
    if not 1 <= len(outputs) <= 2:
        raise ValueError("a traced kernel returns one or two outputs")
    return _assemble(tape, [list(o) for o in outputs], sines)


def _assemble(tape: _Tape, outputs: list[list[Value]], sines: dict[int, int]) -> Program:
    """Allocate registers (a value's register is reused after its last use) and append
    each output store right after the value it stores is computed."""
    ops = tape.ops
    stores: dict[int, list[tuple[int, int]]] = {}
    const_stores: list[tuple[int, int, float]] = []
    for which, row in enumerate(outputs):
        for col, v in enumerate(row):
            if isinstance(v, Sym):
                stores.setdefault(v.id, []).append((which, col))
            else:
                const_stores.append((which, col, float(v)))
    last: dict[int, int] = {}
    for i, (op, a, b, _) in enumerate(ops):
        if op in (_MUL, _ADD, _SUB):
            last[a] = last[b] = i
        elif op not in (_LOAD_Q, -1):
            last[a] = i
    for v in stores:
        last[v] = max(last.get(v, -1), v)
    code: list[tuple[int, int, int, int]] = []
    const: list[float] = []
    where: dict[int, int] = {}
    free: list[int] = []
    nreg = 0

    def take() -> int:
        nonlocal nreg
        if free:
            return free.pop()
        nreg += 1
        return nreg - 1

    def release(v: int, i: int) -> None:
        if last.get(v, v) <= i and v in where:
            free.append(where.pop(v))

    for which, col, c in const_stores:
        code.append((_STORE_C, which, 0, col))
        const.append(c)
    for i, (op, a, b, c) in enumerate(ops):
        if op == -1:
            continue  # a sine, placed with its cosine
        if op == _LOAD_Q:
            dst = take()
            where[i] = dst
            code.append((op, dst, 0, a))
            const.append(0.0)
        else:
            # The result never shares a register with an operand: a loop whose output
            # is its input fails LLVM's overlap check and is not vectorised.
            dst = take()
            where[i] = dst
            if op in (_COS_SIN, _COS_SIN_LIBM):
                rs = take()
                where[sines[i]] = rs
                code.append((op, dst, where[a], rs))
            else:
                code.append((op, dst, where[a], where[b] if op in (_MUL, _ADD, _SUB) else 0))
            const.append(c)
            release(a, i)
            if op in (_MUL, _ADD, _SUB):
                release(b, i)
        for v in [i] + ([sines[i]] if i in sines else []):
            for which, col in stores.get(v, []):
                code.append((_STORE, which, where[v], col))
                const.append(0.0)
            release(v, v)  # a value only stored (or an unused sine) frees its register
    code_arr = np.array(code, dtype=np.int64).reshape(-1, 4)
    const_arr = np.array(const, dtype=np.float64)
    code_arr.setflags(write=False)
    const_arr.setflags(write=False)
    widths = (len(outputs[0]), len(outputs[1]) if len(outputs) > 1 else 0)
    return Program(code_arr, const_arr, max(nreg, 2), widths)
