"""Closed-form IK chosen by the geometry of the DH table, never by the robot's name.

A family is recognised from the twists, lengths and offsets of the table brought to the
modified convention, so a user's own arm of the same shape (a PUMA-like arm with other
lengths, say) gets the same closed form. The families are tried in turn; the result is
cached per chain.
"""

from __future__ import annotations

import weakref
from collections.abc import Callable

from kinsim.ik import planar, puma, stanford
from kinsim.ik.families import ClosedForm
from kinsim.model.chain import SerialChain
from kinsim.model.dh import DHTable

_MATCHERS: tuple[Callable[[DHTable], ClosedForm | None], ...] = (
    planar.match,
    puma.match,
    stanford.match,
)
_CACHE: weakref.WeakKeyDictionary[SerialChain, ClosedForm | None] = weakref.WeakKeyDictionary()


def closed_form(chain: SerialChain) -> ClosedForm | None:
    """The closed form for ``chain``'s geometry, or None (then IK is numeric)."""
    if chain in _CACHE:
        return _CACHE[chain]
    table = chain.table.to_modified()
    found = None
    for matcher in _MATCHERS:
        found = matcher(table)
        if found is not None:
            break
    _CACHE[chain] = found
    return found
