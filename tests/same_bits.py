"""Bit-for-bit equality of float arrays, for the tests of compiled twins of numpy code."""

from __future__ import annotations

import numpy as np


def assert_same_bits(got: np.ndarray, want: np.ndarray) -> None:
    """Equal bit for bit, signed zeros included; NaN where the other has NaN (a NaN's
    sign bit depends on the order in which a SIMD loop meets two NaN operands)."""
    assert got.shape == want.shape
    nan = np.isnan(want)
    np.testing.assert_array_equal(np.isnan(got), nan)
    assert np.where(nan, 0.0, got).tobytes() == np.where(nan, 0.0, want).tobytes()
