"""The compiled pose comparison of runs against numpy's :func:`pose_error` and hand-made
rotations of known angle."""

from __future__ import annotations

import numpy as np
import pytest
from same_bits import assert_same_bits

from kinsim.errors import ShapeError
from kinsim.model.pose_kernels import pose_errors, worst_errors
from kinsim.model.transforms import pose_error


def _rotation(axis: np.ndarray, angle: np.ndarray) -> np.ndarray:
    """Rodrigues, written out here (independent of kinsim's transforms)."""
    k = axis / np.linalg.norm(axis, axis=-1, keepdims=True)
    x, y, z = k[..., 0], k[..., 1], k[..., 2]
    c, s = np.cos(angle), np.sin(angle)
    v = 1.0 - c
    return np.stack(
        [
            np.stack([c + x * x * v, x * y * v - z * s, x * z * v + y * s], -1),
            np.stack([y * x * v + z * s, c + y * y * v, y * z * v - x * s], -1),
            np.stack([z * x * v - y * s, z * y * v + x * s, c + z * z * v], -1),
        ],
        -2,
    )


def _poses(rng: np.random.Generator, n: int) -> np.ndarray:
    t = np.tile(np.eye(4), (n, 1, 1))
    t[:, :3, :3] = _rotation(rng.normal(size=(n, 3)), rng.uniform(-np.pi, np.pi, n))
    t[:, :3, 3] = rng.normal(size=(n, 3))
    return t


@pytest.mark.parametrize("angle", ["random", "tiny", "near_pi"])
def test_it_equals_numpys_pose_error_and_the_known_angle(angle: str) -> None:
    rng = np.random.default_rng({"random": 1, "tiny": 2, "near_pi": 3}[angle])
    a = _poses(rng, 2000)
    theta = {
        "random": rng.uniform(0.0, np.pi, 2000),
        "tiny": 10.0 ** rng.uniform(-12, -3, 2000),
        "near_pi": np.pi - 10.0 ** rng.uniform(-9, -2, 2000),
    }[angle]
    turn = np.tile(np.eye(4), (2000, 1, 1))
    turn[:, :3, :3] = _rotation(rng.normal(size=(2000, 3)), theta)
    turn[:, :3, 3] = rng.normal(scale=1e-3, size=(2000, 3))
    b = a @ turn
    got, ref = pose_errors(a, b), pose_error(a, b)
    np.testing.assert_allclose(got.position, ref.position, rtol=0, atol=1e-15)
    np.testing.assert_allclose(got.rotation, ref.rotation, rtol=0, atol=1e-15)
    np.testing.assert_allclose(got.position, np.linalg.norm(turn[:, :3, 3], axis=1), atol=1e-14)
    np.testing.assert_allclose(got.rotation, theta, rtol=1e-6, atol=1e-14)


def test_it_keeps_the_batch_shape_and_takes_strided_views() -> None:
    rng = np.random.default_rng(4)
    a = _poses(rng, 60).reshape(5, 12, 4, 4)
    b = _poses(rng, 60).reshape(5, 12, 4, 4)
    got = pose_errors(a[:, ::2], b[:, 1::2])
    ref = pose_error(a[:, ::2], b[:, 1::2])
    assert got.position.shape == got.rotation.shape == (5, 6)
    np.testing.assert_allclose(got.position, ref.position, atol=1e-15)
    np.testing.assert_allclose(got.rotation, ref.rotation, atol=1e-15)


def test_other_shapes_are_refused() -> None:
    with pytest.raises(ShapeError):
        pose_errors(np.zeros((3, 4, 4)), np.zeros((2, 4, 4)))
    with pytest.raises(ShapeError):
        pose_errors(np.zeros((3, 3, 3)), np.zeros((3, 3, 3)))


@pytest.mark.parametrize("seed", range(5))
def test_worst_errors_are_the_largest_pose_errors_of_each_sample(seed: int) -> None:
    """A run's consistency check: every frame site and the tool site against FK, the
    largest of each sample as numpy's max and maximum take it (NaN where any is NaN)."""
    rng = np.random.default_rng(60 + seed)
    n, k = 700, int(rng.integers(3, 9))
    frames = _poses(rng, n * k).reshape(n, k, 4, 4)
    tool = _poses(rng, n)
    # The sites: FK moved by errors from round-off to gross, some turned by near pi, a few
    # NaN, and one more site beyond the tool (it is not compared).
    sites = np.concatenate([frames, tool[:, None], _poses(rng, n)[:, None]], axis=1)
    scale = 10.0 ** rng.uniform(-16, -1, (n, k + 2, 1, 1))
    sites = sites + rng.normal(size=sites.shape) * scale * (rng.random((n, k + 2, 1, 1)) < 0.8)
    flip = rng.random(n) < 0.1
    sites[flip, :, :3, :2] *= -1.0
    sites[rng.random(sites.shape) < 0.001] = np.nan
    got = worst_errors(sites, frames, tool)
    each, last = pose_errors(sites[:, :k], frames), pose_errors(sites[:, k], tool)
    assert_same_bits(got.position, np.maximum(each.position.max(axis=1), last.position))
    assert_same_bits(got.rotation, np.maximum(each.rotation.max(axis=1), last.rotation))
    assert np.isnan(got.position).any()
    assert (got.rotation > 3.0).any()
    with pytest.raises(ShapeError):
        worst_errors(sites[:, :k], frames, tool)
