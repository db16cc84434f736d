"""Two ways of doing the same thing timed alternately, each first in turn, so that the
machine's load at any moment falls on both alike (``benchmarks/exit.py``,
``benchmarks/start_up.py``)."""

from __future__ import annotations

from collections.abc import Callable


def alternated(
    before: Callable[[], float], now: Callable[[], float], repeat: int
) -> tuple[list[float], list[float]]:
    """``repeat`` figures of each of two measurements, taken in turns."""
    a: list[float] = []
    b: list[float] = []
    for k in range(repeat):
        for measure, into in ((before, a), (now, b))[:: 1 if k % 2 else -1]:
            into.append(measure())
    return a, b
