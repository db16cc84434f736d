"""Expensive results shared between tests (the ``shared`` fixture of tests/conftest.py)."""

from __future__ import annotations

from collections.abc import Callable, Hashable
from typing import Any, TypeVar

T = TypeVar("T")


class Shared:
    """What several tests make the same way at a cost (a scenario run, a screenshot, a
    map): made once a session, on first use, by the first test that asks. Only for results
    that do not depend on which test makes them, and that no test changes."""

    def __init__(self) -> None:
        self._made: dict[Hashable, Any] = {}

    def get(self, key: Hashable, make: Callable[[], T]) -> T:
        """The result of ``make()`` made under ``key``: made now if not yet made."""
        if key not in self._made:
            self._made[key] = make()
        return self._made[key]
