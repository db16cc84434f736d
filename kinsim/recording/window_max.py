"""The decimation of a recorded error series: the largest value of each interval of
``stride`` samples, taken piece by piece as a run streams (:class:`WindowMax`).

The largest of each interval is found in one pass over the samples by a compiled kernel
once numba is loaded (a run's kernels load it), else by numpy's reductions: the same
samples either way (``tests/recording/test_record_stream.py``). numpy's version makes a
dozen passes over a piece, ~45 ns a sample for each of a run's ~14 series, a few percent
of a long run; the kernel ~3 ns.
"""

from __future__ import annotations

import math

import numpy as np

from kinsim.model import jit
from kinsim.model.transforms import FloatArray

__all__ = ["WindowMax", "window_best"]


class WindowMax:
    """The largest value of each interval of ``stride`` samples of a series, taken piece
    by piece: ``(time, value)`` of the first sample where it is reached."""

    def __init__(self, stride: int, total: int, nan_is_worst: bool) -> None:
        self.stride, self.total = stride, total
        self._nan = math.inf if nan_is_worst else -math.inf
        self._open: tuple[int, float, float, float] | None = None  # window, key, time, value

    @property
    def pending(self) -> tuple[float, float] | None:
        """``(time, value)`` of the largest sample of the interval still open (its last
        samples not given yet), None if none is."""
        return None if self._open is None else (self._open[2], self._open[3])

    def add(
        self, start: int, time: FloatArray, values: FloatArray
    ) -> tuple[FloatArray, FloatArray]:
        """The intervals these samples complete: their times and values."""
        n = len(values)
        if not n:
            return np.zeros(0), np.zeros(0)
        first, keys = window_best(values, start, self.stride, self._nan)
        w0 = start // self.stride
        times, vals = time[first].astype(float), values[first].astype(float)
        if self._open is not None and self._open[0] == w0 and not keys[0] > self._open[1]:
            # The interval began in an earlier piece, whose best is not beaten (ties: first).
            times[0], vals[0], keys[0] = self._open[2], self._open[3], self._open[1]
        last_w = w0 + len(first) - 1
        complete = start + n >= min((last_w + 1) * self.stride, self.total)
        if complete:
            self._open = None
            return times, vals
        self._open = (last_w, float(keys[-1]), float(times[-1]), float(vals[-1]))
        return times[:-1], vals[:-1]


def window_best(
    values: FloatArray, start: int, stride: int, nan_key: float
) -> tuple[np.ndarray, FloatArray]:
    """``(first, best)`` of each interval of ``stride`` samples (counted from sample 0)
    that samples ``start ..`` of ``values`` ``(n,)`` touch, in order: the local index of
    the first sample where the interval's largest value is reached, and that value, NaN
    ranked as ``nan_key`` (``inf``: above every number; ``-inf``: below)."""
    kernel = _compiled()
    if kernel is not None:
        w0 = start // stride
        m = (start + len(values) - 1) // stride - w0 + 1
        first = np.empty(m, dtype=np.int64)
        best = np.empty(m)
        kernel(np.ascontiguousarray(values, dtype=np.float64), start, stride, nan_key, first, best)
        return first, best
    n = len(values)
    key = np.where(np.isnan(values), nan_key, values)
    window = (start + np.arange(n)) // stride
    starts = np.r_[0, np.flatnonzero(np.diff(window)) + 1]
    best = np.maximum.reduceat(key, starts)
    lengths = np.diff(np.r_[starts, n])
    hit = key == np.repeat(best, lengths)
    return np.minimum.reduceat(np.where(hit, np.arange(n), n), starts), best


def _window_best_kernel(
    values: FloatArray,
    start: int,
    stride: int,
    nan_key: float,
    first: np.ndarray,
    best: FloatArray,
) -> None:
    """:func:`window_best` in one pass, into ``first`` and ``best``."""
    j = -1
    current = -1
    for i in range(values.shape[0]):
        v = values[i]
        key = nan_key if np.isnan(v) else v
        w = (start + i) // stride
        if w != current:
            current = w
            j += 1
            best[j] = key
            first[j] = i
        elif key > best[j]:
            best[j] = key
            first[j] = i


_compiled = jit.once_loaded(_window_best_kernel, cache=True, nogil=True)
"""_window_best_kernel compiled once numba is loaded (:func:`kinsim.model.jit.once_loaded`)."""
