"""Events of a run: markers on the timeline (branch switches, unreachable stretches)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

EVENT_KINDS = ("branch_switch", "unreachable")


@dataclass(frozen=True)
class Event:
    """A marker on the timeline.

    Attributes:
        time: Simulation time [s].
        kind: ``"branch_switch"`` or ``"unreachable"``.
        text: What happened, in words.
    """

    time: float
    kind: Literal["branch_switch", "unreachable"]
    text: str = ""
