"""What IK returns: every verified solution of one target (:class:`IKSolution`), or of a
batch as fixed-shape arrays with masks (:class:`IKBatch`), built by :mod:`kinsim.ik.solve`;
or the one answer nearest to a reference, with a ``success`` flag (:class:`IKResult`).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, fields
from typing import Any, TypeVar

import numpy as np

from kinsim.model.transforms import FloatArray


def readonly(a: np.ndarray) -> np.ndarray:
    a.setflags(write=False)
    return a


_Frozen = TypeVar("_Frozen")


def built(cls: type[_Frozen], **fields: Any) -> _Frozen:
    """A frozen dataclass ``cls`` of every field, built without its ``__init__`` (one
    ``object.__setattr__`` a field: ~10 us of a ~30 us single-pose IK call on 2 cores).
    Still frozen: assigning a field afterwards raises."""
    names = getattr(cls, "__dataclass_fields__").keys()  # noqa: B009 (not on type[T])
    if fields.keys() != names:
        raise TypeError(f"{cls.__name__} fields: expected {sorted(names)}, got {sorted(fields)}")
    made = object.__new__(cls)
    made.__dict__.update(fields)
    return made


@dataclass(frozen=True)
class IKSolution:
    """Every verified solution of one target pose (arrays are read-only)."""

    q: FloatArray
    """``(m, dof)`` solutions within the joint limits, nearest to ``q_ref`` first."""
    branches: tuple[str, ...]
    """Branch label of each row of ``q`` (e.g. ``"left/up/noflip"``, ``"numeric"``)."""
    reachable: bool
    """False when no verified solution lies within the joint limits (the pose is outside the
    workspace); exactly when ``q`` is empty. ``all_q`` may still hold solutions outside the
    limits. For the numeric method False means that no seed converged."""
    singular: bool
    """True at a singular or workspace-boundary pose (a representative set is returned)."""
    all_q: FloatArray
    """``(k, dof)`` every verified solution, within limits or not."""
    all_branches: tuple[str, ...]
    """Branch label of each row of ``all_q``."""
    within_limits: np.ndarray
    """``(k,)`` bool mask over ``all_q``."""
    position_error: FloatArray
    """``(m,)`` tool position residual of each row of ``q`` [m]."""
    rotation_error: FloatArray
    """``(m,)`` tool rotation residual of each row of ``q`` [rad]."""
    method: str
    """``"closed-form:<family>"``, ``"algebraic:general_6r"`` (the complete method of a
    general 6R arm) or ``"numeric"``."""
    reason: str = ""
    """Why there is no solution within the limits (``""`` when ``reachable``): outside the
    workspace (farther than the arm reaches, or no real solution of the closed form's
    equations), outside the joint limits (solutions exist, all beyond them), or not
    found by the numeric seeds; prefixed with "singular pose" at a singular target."""


@dataclass(frozen=True)
class IKBatch:
    """Solutions of ``M`` targets as fixed-shape arrays over ``K`` branch columns."""

    q: FloatArray
    """``(M, K, dof)``; 0.0 where no verified solution exists (never NaN)."""
    valid: np.ndarray
    """``(M, K)`` bool: verified solution within the joint limits."""
    exists: np.ndarray
    """``(M, K)`` bool: verified solution, limits ignored."""
    branches: tuple[str, ...]
    """``K`` labels; for a closed form column ``k`` is one branch for every target (the
    general 6R method's ``root1 ... root16`` are its solutions in order of ``q3``)."""
    reachable: np.ndarray
    """``(M,)`` bool: at least one valid solution (verified and within the limits)."""
    singular: np.ndarray
    """``(M,)`` bool: singular or workspace-boundary pose."""
    position_error: FloatArray
    """``(M, K)`` tool position residual [m] (0.0 where no solution exists)."""
    rotation_error: FloatArray
    """``(M, K)`` tool rotation residual [rad] (0.0 where no solution exists)."""
    method: str
    """``"closed-form:<family>"``, ``"algebraic:general_6r"`` (the complete method of a
    general 6R arm) or ``"numeric"``."""


@dataclass(frozen=True)
class IKResult:
    """One answer to one target (:meth:`kinsim.ik.robot.Robot.ik_one`): the solution
    nearest to the reference, or, when there is none, the reference itself with
    ``success`` False (never an exception, never NaN joint values). ``q`` is read-only."""

    q: FloatArray
    """``(dof,)`` the solution nearest to ``q_ref`` [rad, m]; ``q_ref`` when not ``success``."""
    success: bool
    """True when ``q`` is verified by FK (within :data:`kinsim.ik.rules.POSITION_TOL` and
    :data:`kinsim.ik.rules.ROTATION_TOL`) and within the joint limits."""
    position_error: float
    """Tool position residual of ``fk(q)`` to the target [m]."""
    rotation_error: float
    """Tool rotation residual of ``fk(q)`` to the target [rad]; NaN for a position-only
    target (the orientation is free)."""
    solutions: int
    """How many distinct solutions within the limits IK found (``q`` is the nearest); 1
    for a position-only answer (one of a family), 0 without ``success``."""
    branch: str
    """The closed form's branch label of ``q`` (``"numeric"``, ``"position"``), or ``""``."""
    method: str
    """As :attr:`IKSolution.method`; ``"numeric:position"`` for a position-only target."""
    reason: str = ""
    """Why there is no answer (``""`` when ``success``), as :attr:`IKSolution.reason`."""


_WITHIN = tuple(
    tuple(readonly(np.arange(n) < inside) for inside in range(n + 1)) for n in range(17)
)
"""``_WITHIN[rows][inside]``: the rows' within-limits mask (they come within the limits
first), shared read-only."""


_new = object.__new__


def packed(count: int, inside: int, singular: bool) -> int:
    """A solver's answer as one int: ``count | inside << 5 | singular << 10`` (``count``
    and ``inside`` at most 16), as the compiled closed forms return it; theirs also holds
    each row's branch index, 3 bits a row, ``<< 11`` (:class:`Labels`)."""
    return count | inside << 5 | (1024 if singular else 0)


_ORDER = 11
"""Where the row's branch indices start in a compiled closed form's :func:`packed` int."""


class Labels(dict[int, tuple[str, ...]]):
    """The branch labels of an arm's rows, by the rows' count and branch indices as
    :func:`packed` holds them (kept for the first ``LIMIT`` orders met: a tuple from the
    int costs ~0.5 us, a lookup ~0.05)."""

    LIMIT = 4096

    def __init__(self, labels: tuple[str, ...]) -> None:
        super().__init__()
        self.labels = labels

    def of(self, got: int, rows: int) -> tuple[str, ...]:
        """The labels of the first ``rows`` rows of ``got`` (a :func:`packed` int with
        branch indices)."""
        key = got & ~2047 | rows
        made = self.get(key)
        if made is None:
            labels = self.labels
            made = tuple([labels[got >> s & 7] for s in range(_ORDER, _ORDER + 3 * rows, 3)])
            if len(self) < self.LIMIT:
                self[key] = made
        return made


_Q_COLUMNS = slice(None, 6)  # a slice built once: ~0.15 us a field read


class _MadeOnce:
    """A field of :class:`SortedRows` made by ``make`` on first access and kept in the
    instance's ``__dict__`` under its own name, as a dataclass keeps it: a descriptor
    without ``__set__``, so that every later read is a plain attribute read (~30 ns, not
    a Python call), and the dataclass ``__init__`` of :func:`dataclasses.replace` sets it
    like any field."""

    def __init__(self, make: Callable[[SortedRows], Any]) -> None:
        self.make, self.name, self.__doc__ = make, make.__name__, make.__doc__

    def __get__(self, obj: SortedRows | None, cls: type | None = None) -> Any:
        if obj is None:
            return self
        value = obj.__dict__[self.name] = self.make(obj)
        return value


class _Q:
    """:attr:`IKSolution.q` of a :class:`SortedRows`, made on first access (the field read
    most: its code here, one Python call, not two)."""

    __slots__ = ()

    def __get__(self, obj: SortedRows | None, cls: type | None = None) -> Any:
        if obj is None:
            return self
        block, slot, got, _ = obj._raw
        value = obj.__dict__["q"] = block[slot, 0, : got >> 5 & 31, _Q_COLUMNS]
        return value


class _Branches:
    """:attr:`IKSolution.branches` of a :class:`SortedRows`, made on first access (as
    :class:`_Q`)."""

    __slots__ = ()

    def __get__(self, obj: SortedRows | None, cls: type | None = None) -> Any:
        if obj is None:
            return self
        _, _, got, (labels, _) = obj._raw
        rows = got >> 5 & 31
        value = labels.of(got, rows) if isinstance(labels, Labels) else obj.all_branches[:rows]
        obj.__dict__["branches"] = value
        return value


class SortedRows(IKSolution):
    """An :class:`IKSolution` of one target read from a compiled closed form's sorted rows
    (:func:`kinsim.ik.closed_form.six_dof.solve_sorted`): the same fields, each made on first
    access from the rows (made eagerly, the eleven fields cost as much as the solve: ~2 of
    ~6 us; a caller reading ``q[0]`` needs one of them). The rows are read-only, and so
    every view of them. Frozen like its base; printed, compared and pickled field by
    field the same way."""

    __slots__ = ("_raw",)
    # (a block of results (rows nobody else writes, flagged read-only), the slot of this
    # one: the sorted rows are block[slot, 0], the solver's rows | within << 5 | singular
    # << 10 (| the rows' branch indices << 11 where the labels are Labels; see
    # :func:`packed`), (the branch labels by index, or their Labels, method)): set by
    # :meth:`of` or :data:`SET_RAW` only; a reason, where there is one, set as the field.
    _raw: tuple[FloatArray, int, int, tuple[tuple[str, ...] | Labels, str]]

    q = _Q()

    @_MadeOnce
    def all_q(self) -> FloatArray:
        block, slot, got, _ = self._raw
        return block[slot, 0, : got & 31, _Q_COLUMNS]

    @_MadeOnce
    def all_branches(self) -> tuple[str, ...]:
        block, slot, got, (labels, _) = self._raw
        if isinstance(labels, Labels):
            return labels.of(got, got & 31)
        return tuple(map(labels.__getitem__, block[slot, 0, : got & 31, 8].astype(int).tolist()))

    branches = _Branches()

    @_MadeOnce
    def within_limits(self) -> np.ndarray:
        got = self._raw[2]
        return _WITHIN[got & 31][got >> 5 & 31]

    @_MadeOnce
    def position_error(self) -> FloatArray:
        block, slot, got, _ = self._raw
        return block[slot, 0, : got >> 5 & 31, 6]

    @_MadeOnce
    def rotation_error(self) -> FloatArray:
        block, slot, got, _ = self._raw
        return block[slot, 0, : got >> 5 & 31, 7]

    @_MadeOnce
    def reachable(self) -> bool:
        return self._raw[2] >> 5 & 31 > 0

    @_MadeOnce
    def singular(self) -> bool:
        return bool(self._raw[2] & 1024)

    @_MadeOnce
    def method(self) -> str:
        return self._raw[3][1]

    @_MadeOnce
    def reason(self) -> str:
        return ""

    @staticmethod
    def of(
        rows: FloatArray,
        count: int,
        inside: int,
        labels: tuple[str, ...],
        singular: bool,
        method: str,
        reason: str,
    ) -> SortedRows:
        """The solution of ``count`` sorted ``rows`` (kept by it alone), ``inside`` of them
        within the limits."""
        made = _new(SortedRows)
        rows.setflags(write=False)
        SET_RAW(made, (rows[None, None], 0, packed(count, inside, singular), (labels, method)))
        if reason:
            made.__dict__["reason"] = reason
        return made

    def __reduce__(self) -> tuple[type[IKSolution], tuple[Any, ...]]:
        """Pickled (and copied) as the plain :class:`IKSolution` of the same fields."""
        return IKSolution, tuple(getattr(self, f.name) for f in fields(IKSolution))


SortedRows.__qualname__ = "IKSolution"  # printed as its base (the same fields)
SET_RAW: Callable[[SortedRows, Any], None] = SortedRows._raw.__set__  # type: ignore[attr-defined]
"""Sets a new :class:`SortedRows`'s ``_raw`` (its slot's setter: the class is frozen)."""
