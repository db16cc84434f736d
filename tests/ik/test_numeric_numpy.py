"""The numpy Levenberg-Marquardt of many samples (:mod:`kinsim.ik.numeric.lm_numpy`, what an
interpreted process runs) gives the compiled kernel's numbers bit for bit
(:func:`kinsim.ik.numeric.lm.run_many`), and where kernels run interpreted the solver uses
it with the same solutions."""

from __future__ import annotations

import numpy as np
import pytest
from random_dh import random_tables

from kinsim.ik.numeric import lm, lm_numpy
from kinsim.ik.numeric.solver import kernel_chain, seeds
from kinsim.ik.robot import Robot, load_robot
from kinsim.model import jit


def _arms() -> list[Robot]:
    names = ["panda", "puma560", "stanford", "ur5e", "planar_3r", "planar_rpr"]
    arms = [load_robot(n) for n in names]
    arms += [Robot(t) for t in random_tables(np.random.default_rng(17), 10)]
    return arms


def _half_turned(robot: Robot, q: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """FK of each row of ``q`` with its rotation turned by pi about a random axis: targets
    whose residual at the seed is near pi (the kernel's other branch)."""
    t = robot.fk(q)
    axis = rng.normal(size=(len(q), 3))
    axis /= np.linalg.norm(axis, axis=1, keepdims=True)
    half = 2.0 * axis[:, :, None] * axis[:, None, :] - np.eye(3)
    t[:, :3, :3] = half @ t[:, :3, :3]
    return t


@pytest.mark.slow
@pytest.mark.parametrize("clamp", [False, True])
def test_run_many_is_the_compiled_kernel_bit_for_bit(clamp: bool) -> None:
    rng = np.random.default_rng(23 + clamp)
    for robot in _arms():
        params, ends, limits = kernel_chain(robot)
        pool = np.array(seeds(robot, 24))
        reach = robot.fk(robot.random_q(1, rng)[0])
        far = reach.copy()
        far[:3, 3] = 3.0 * robot.reach * far[:3, 3] / max(np.linalg.norm(far[:3, 3]), 1e-9)
        batches = [
            np.repeat(reach[None], len(pool), axis=0),  # one target, every seed
            robot.fk(robot.random_q(len(pool), rng)),  # a target per seed
            _half_turned(robot, pool, rng),
            np.repeat(far[None], len(pool), axis=0),  # beyond reach
        ]
        for targets in batches:
            for max_iter in (3, 60):
                want_q, want_ok = pool.copy(), np.zeros(len(pool), dtype=bool)
                got_q, got_ok = pool.copy(), np.zeros(len(pool), dtype=bool)
                lm.run_many(params, ends, limits, targets, want_q, max_iter, clamp, want_ok)
                lm_numpy.run_many(params, ends, limits, targets, got_q, max_iter, clamp, got_ok)
                np.testing.assert_array_equal(got_q, want_q, err_msg=robot.name)
                np.testing.assert_array_equal(got_ok, want_ok, err_msg=robot.name)


def test_the_steps_are_the_kernels() -> None:
    """walk, residual and the damped step of each column are the kernels' of that sample."""
    rng = np.random.default_rng(29)
    for robot in _arms():
        params, ends, _ = kernel_chain(robot)
        n = robot.dof
        q = rng.uniform(-3.0, 3.0, (n, 16))
        rot, tool, jac = lm_numpy.walk(params, ends, q)
        targets = np.concatenate(
            [robot.fk(robot.random_q(8, rng)), _half_turned(robot, q.T[:8].copy(), rng)]
        )
        e, energy = lm_numpy.residuals(targets, rot, tool)
        damping = rng.uniform(1e-12, 10.0, 16)
        dq = lm_numpy.damped_step(jac, e, damping)
        for s in range(16):
            want_jac, axes = np.empty((6, n)), np.empty((n, 6))
            pose = lm.walk(params, ends, np.ascontiguousarray(q[:, s]), want_jac, axes)
            assert pose == (*rot[:, :, s].T.ravel(), *tool[:, s])
            np.testing.assert_array_equal(jac[..., s], want_jac)
            want_e = np.empty(6)
            assert lm.residual(targets[s], pose, want_e) == energy[s]
            np.testing.assert_array_equal(e[:, s], want_e)
            want_dq, h = np.empty(n), np.empty((n, n))
            lm.damped_step(want_jac, want_e, damping[s], h, want_dq)
            np.testing.assert_array_equal(dq[:, s], want_dq)


def test_an_interpreted_process_solves_with_it_and_gets_the_same_solutions(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """``robot.ik`` of a redundant arm (every seed, numeric) with ``jit.interpreted()``
    true takes the numpy path, with the same solutions in the same order."""
    rng = np.random.default_rng(31)
    robot = load_robot("panda")
    targets = robot.fk(robot.random_q(4, rng))
    refs = robot.random_q(4, rng)
    want = [robot.ik(t, q_ref=r) for t, r in zip(targets, refs, strict=True)]
    calls: list[int] = []
    run_many = lm_numpy.run_many

    def counted(*args: object) -> None:
        calls.append(1)
        run_many(*args)  # type: ignore[arg-type]

    monkeypatch.setattr(lm_numpy, "run_many", counted)
    monkeypatch.setenv(jit.DISABLE_ENV, "1")
    fresh = load_robot("panda")
    for t, r, w in zip(targets, refs, want, strict=True):
        got = fresh.ik(t, q_ref=r)
        np.testing.assert_array_equal(got.all_q, w.all_q)
        np.testing.assert_array_equal(got.within_limits, w.within_limits)
        np.testing.assert_array_equal(got.position_error, w.position_error)
        assert (got.reachable, got.singular, got.reason) == (w.reachable, w.singular, w.reason)
    assert calls
