"""The world checks against MuJoCo's own collision detection, on seeded random samples.

* the pairs judged are exactly those MuJoCo's contact filter lets meet: a configuration has a
  contact (``ncon > 0`` of the collision model) exactly when the smallest judged distance is
  negative;
* the clearance along a path, which skips samples its motion bound proves clear, equals the
  brute-force minimum over every sample (``mj_geomDistance`` of every pair at every sample)
  wherever it can matter: its smallest value and every sample below the limit.
"""

from __future__ import annotations

import numpy as np
import pytest

import kinsim
from kinsim.physics.engine import mujoco
from kinsim.physics.harness import Simulation
from kinsim.physics.world import Clearance

ARMS = ("ur5e", "puma560", "panda", "stanford", "planar_3r")
"""Arms whose random configurations both meet and miss the world (the RPR never meets it)."""


@pytest.mark.slow
@pytest.mark.parametrize("name", ARMS)
def test_judged_pairs_are_mujocos_contacts(name: str) -> None:
    robot = kinsim.load_robot(name)
    sim = Simulation(robot)
    world = sim.world()
    assert world is not None
    assert len(world.pairs)
    q = robot.random_q(1500, np.random.default_rng(7))
    contact = sim.collisions(q)
    smallest = world.distances(q).min(axis=1)
    np.testing.assert_array_equal(smallest < 0.0, contact)
    # Both outcomes occur in the sample, so the comparison can fail either way.
    assert contact.any()
    assert (~contact).any()


def _brute(world: object, q: np.ndarray) -> np.ndarray:
    """The smallest distance over every geom pair MuJoCo has, at every sample."""
    m = world.model  # type: ignore[attr-defined]
    d = mujoco.MjData(m)
    qadr = world._qadr  # type: ignore[attr-defined]
    out = np.empty(len(q))
    geoms = [g for g in range(m.ngeom) if m.geom_contype[g] or m.geom_conaffinity[g]]
    pairs = {tuple(p) for p in world.pairs.tolist()}  # type: ignore[attr-defined]
    ft = np.zeros(6)
    for i, row in enumerate(q):
        d.qpos[qadr] = row
        mujoco.mj_kinematics(m, d)
        out[i] = min(
            mujoco.mj_geomDistance(m, d, a, b, 1.0, ft)
            for a in geoms
            for b in geoms
            if a < b and (a, b) in pairs
        )
    return out


@pytest.mark.slow
@pytest.mark.parametrize("seed", range(4))
def test_clearance_along_a_path_equals_brute_force(seed: int) -> None:
    robot = kinsim.load_robot("ur5e" if seed % 2 else "puma560")
    sim = Simulation(robot)
    world = sim.world()
    assert world is not None
    rng = np.random.default_rng(seed)
    a, b = robot.random_q(2, rng)
    s = np.linspace(0.0, 1.0, 400)[:, None]
    q = a + (b - a) * (3 * s**2 - 2 * s**3)
    limit = 0.02
    want = _brute(world, q)
    for stride in (1, 7, 32, 64):
        _check_clearance(world.clearance(q, limit, stride), want, limit)


def _check_clearance(got: Clearance, want: np.ndarray, limit: float) -> None:
    # The smallest evaluated distance is a true distance; the bounds lie under the truth.
    assert got.distance[got.exact].min() >= want.min() - 1e-12
    assert got.distance.min() <= want.min() + 1e-12
    below = want < limit
    np.testing.assert_array_equal(got.exact[below], True)
    np.testing.assert_allclose(got.distance[got.exact], want[got.exact], atol=1e-12)
    # Where a sample was skipped, its bound is a true lower bound.
    assert np.all(got.distance[~got.exact] <= want[~got.exact] + 1e-12)
