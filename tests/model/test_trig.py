"""kinsim._trig against the C library's cos and sin."""

import numpy as np
import pytest

from kinsim.model.trig import cos_sin


@pytest.mark.parametrize("scale", [1e-6, 1.0, 4.0, 10.0, 1e3])
def test_cos_sin_match_libm(scale: float) -> None:
    x = np.random.default_rng(7).uniform(-scale, scale, 200_000)
    c, s = cos_sin(x)
    assert np.max(np.abs(c - np.cos(x))) <= 2.3e-16
    assert np.max(np.abs(s - np.sin(x))) <= 2.3e-16


def test_cos_sin_exact_points_and_shapes() -> None:
    x = np.array([[0.0, np.pi / 2], [np.pi, -np.pi / 2]])
    c, s = cos_sin(x)
    assert c.shape == s.shape == (2, 2)
    np.testing.assert_allclose(c, np.cos(x), atol=1e-16)
    np.testing.assert_allclose(s, np.sin(x), atol=1e-16)
    assert c[0, 0] == 1.0
    assert s[0, 0] == 0.0


def test_cos_sin_nan_and_inf_give_nan_without_warning() -> None:
    c, s = cos_sin(np.array([np.nan, np.inf, -np.inf, 0.5]))
    assert np.isnan(c[:3]).all()
    assert np.isnan(s[:3]).all()
    assert c[3] == pytest.approx(np.cos(0.5), abs=2.3e-16)  # 1 ulp, as above
