"""The fast construction of a frozen result (the single-pose paths) is the dataclass's."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from kinsim.ik.redundancy.redundant import SelfMotion
from kinsim.ik.solution import IKSolution, built


def _fields() -> dict[str, object]:
    q = np.arange(12.0).reshape(2, 6)
    return {
        "q": q,
        "branches": ("a", "b"),
        "reachable": True,
        "singular": False,
        "all_q": q,
        "all_branches": ("a", "b"),
        "within_limits": np.array([True, True]),
        "position_error": np.zeros(2),
        "rotation_error": np.zeros(2),
        "method": "closed-form:x",
        "reason": "",
    }


def test_it_holds_what_the_dataclass_holds_and_stays_frozen() -> None:
    fields = _fields()
    fast, slow = built(IKSolution, **fields), IKSolution(**fields)  # type: ignore[arg-type]
    assert type(fast) is IKSolution
    for f in dataclasses.fields(IKSolution):
        assert getattr(fast, f.name) is getattr(slow, f.name)
    assert repr(fast) == repr(slow)
    with pytest.raises(dataclasses.FrozenInstanceError):
        fast.reachable = False  # type: ignore[misc]


@pytest.mark.parametrize("change", ["missing", "extra"])
def test_every_field_and_no_other_is_required(change: str) -> None:
    fields = _fields()
    if change == "missing":
        del fields["reason"]
    else:
        fields["note"] = "x"
    with pytest.raises(TypeError, match="IKSolution fields"):
        built(IKSolution, **fields)
    with pytest.raises(TypeError, match="SelfMotion fields"):
        built(SelfMotion, **_fields())
