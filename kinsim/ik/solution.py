"""What IK returns: every verified solution of one target (:class:`IKSolution`), or of a
batch as fixed-shape arrays with masks (:class:`IKBatch`). Built by :mod:`kinsim.ik.solve`.
"""

from __future__ import annotations

from dataclasses import dataclass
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
