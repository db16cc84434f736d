"""A run taken in pieces is the run taken at once, bit for bit.

Three references: the whole path taken as one piece (:func:`~kinsim.scenario.plan.plan`,
:meth:`Simulation.run`, one :func:`~kinsim.scenario.measure.measure` of the whole trace);
the same stream with other piece sizes; exact rational arithmetic for the sums behind the
RMS figures. The trackers' own reference, a plain loop over the samples, is
``tests/ik/test_track.py``.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import replace
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest

from kinsim.physics.harness import Simulation
from kinsim.scenario.follow import FollowState, follow, follow_chunk
from kinsim.scenario.load import load_scenario, scenario_files
from kinsim.scenario.measure import measure, velocities
from kinsim.scenario.plan import Plan, PlanStream, plan
from kinsim.scenario.result import RunData
from kinsim.scenario.run import simulate
from kinsim.scenario.spec import Scenario
from kinsim.scenario.trajectory import sample_times
from kinsim.scenario.verdict import ExactSum

ROOT = Path(__file__).resolve().parents[2]
FILES = {f.stem: f for f in scenario_files(ROOT / "scenarios")}
ARRAYS = ("time", "q_cmd", "q_sim", "body_poses", "tool_cmd", "tool_sim", "manipulability")


def same_data(a: RunData, b: RunData) -> None:
    for name in ARRAYS:
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)
    if a.target_path is None:
        assert b.target_path is None
    else:
        np.testing.assert_array_equal(a.target_path, b.target_path)
    assert a.errors.keys() == b.errors.keys()
    for key in a.errors:
        np.testing.assert_array_equal(a.errors[key], b.errors[key], err_msg=key)
    assert a.events == b.events
    assert dict(a.summary) == dict(b.summary)


def figures(r: object) -> dict[str, object]:
    d = dict(r.as_dict())  # type: ignore[attr-defined]
    d.pop("wall_time_s")
    return d


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(FILES))
def test_pieces_of_any_size_give_the_same_run(name: str) -> None:
    sc = load_scenario(FILES[name])
    sim = Simulation(sc.simulated, sc.sim, sc.obstacles)
    whole = simulate(sc, sim, chunk=10**9)
    for chunk in (997, 4096):
        cut = simulate(sc, sim, chunk=chunk)
        assert figures(cut) == figures(whole), chunk
        assert cut.data is not None
        assert whole.data is not None
        same_data(cut.data, whole.data)


@pytest.mark.slow
@pytest.mark.parametrize("name", ["puma_leaves_workspace", "panda_line", "fivebar_figure_eight"])
def test_tiny_pieces_give_the_same_run(name: str) -> None:
    # Pieces of 3 and 7 samples: every carried state crosses hundreds of cuts, unreachable
    # stretches, numeric keyframes and loop closures included.
    sc = load_scenario(FILES[name])
    sc = replace(sc, motion=replace(sc.motion, duration=min(sc.motion.duration, 1.2)))
    sim = Simulation(sc.simulated, sc.sim, sc.obstacles)
    whole = simulate(sc, sim, chunk=10**9)
    for chunk in (3, 7):
        cut = simulate(sc, sim, chunk=chunk)
        assert figures(cut) == figures(whole)
        assert cut.data is not None
        assert whole.data is not None
        same_data(cut.data, whole.data)


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(FILES))
def test_stream_equals_the_whole_path_functions(name: str) -> None:
    """Plan, simulate and measure the whole path at once, as before the stream."""
    sc = load_scenario(FILES[name])
    sim = Simulation(sc.simulated, sc.sim, sc.obstacles)
    time = sample_times(sc.motion.duration, sc.sim.timestep)
    p = whole_plan(sc, sim, time)
    first = None if p.targets is None else p.targets[0]
    trace = sim.run(time, p.commands, velocities(p.commands, sc.sim.timestep), first)
    ref, _, _ = measure(sim, sc, p, trace)
    r = simulate(sc, sim, chunk=1000)
    assert r.data is not None
    np.testing.assert_array_equal(r.data.q_cmd, p.commands)
    np.testing.assert_array_equal(r.data.q_sim, trace.actuated)
    np.testing.assert_array_equal(r.data.body_poses, trace.body_poses)
    np.testing.assert_array_equal(r.data.errors["consistency"], ref.consistency)
    np.testing.assert_array_equal(r.data.errors["tracking"], ref.tracking)
    np.testing.assert_array_equal(r.data.errors["tracking_rot"], ref.tracking_rot)
    if ref.task is not None:
        np.testing.assert_array_equal(r.data.errors["task"], ref.task)
    assert r.events == p.events
    assert r.notes == p.notes
    assert r.start_branch == (p.branch[0] if p.branch else "")
    if p.targets is not None and p.unreachable.any():
        # The crossing report from the samples the stream kept = from the whole path.
        from kinsim.physics.rig import world_points
        from kinsim.workspace.build import default_map
        from kinsim.workspace.crossing import crossing_notes

        points = world_points(sc.mechanism, p.targets)
        assert r.workspace == crossing_notes(default_map(sc.mechanism), time, points, p.unreachable)
        assert r.workspace


@pytest.mark.slow
@pytest.mark.parametrize("name", ["puma_circle", "panda_line", "puma_obstacle", "doggy_sway"])
def test_plan_in_pieces_is_the_plan_at_once(name: str) -> None:
    sc = load_scenario(FILES[name])
    sim = Simulation(sc.simulated, sc.sim, sc.obstacles)
    time = sample_times(sc.motion.duration, sc.sim.timestep)
    whole = whole_plan(sc, sim, time)
    stream = planner(sc, sim, len(time))
    cuts = np.unique(np.r_[0, np.random.default_rng(7).integers(1, len(time), 12), len(time)])
    parts = [stream(time[a:b]) for a, b in itertools.pairwise(cuts)]
    np.testing.assert_array_equal(np.concatenate([p.commands for p in parts]), whole.commands)
    np.testing.assert_array_equal(np.concatenate([p.unreachable for p in parts]), whole.unreachable)
    assert sum((p.branch for p in parts), ()) == whole.branch
    assert tuple(stream.events) == whole.events
    assert tuple(stream.notes) == whole.notes


def planner(sc: Scenario, sim: Simulation, n: int) -> PlanStream:
    """The planner a run uses: with the world checks where the mechanism has them."""
    world = sim.world()
    if world is None:
        return PlanStream(sc, n)
    return PlanStream(sc, n, sim.collisions, world.copy())


def whole_plan(sc: Scenario, sim: Simulation, time: np.ndarray) -> Plan:
    """The whole path planned as one piece, with the world checks a run makes."""
    world = sim.world()
    if world is None:
        return plan(sc, time)
    return plan(sc, time, sim.collisions, world.copy())


def test_simulation_in_pieces_equals_one_rollout() -> None:
    sc = load_scenario(FILES["puma_circle"])
    sim = Simulation(sc.simulated, sc.sim)
    time = sample_times(1.0, sc.sim.timestep)
    q = plan(sc, time).commands
    qd = velocities(q, sc.sim.timestep)
    whole = sim.run(time, q, qd)
    _, ff = sim.feedforward(time, q[None], qd[None])
    stepper = sim.stepper(0.0, q[0], qd[0], None)
    cuts = [0, 1, 5, 300, 301, 700, len(time)]
    outs = [
        stepper.advance(time[a:b], sim.controls(q[None, a:b], ff[:, a:b]), final=b == len(time))
        for a, b in itertools.pairwise(cuts)
    ]
    np.testing.assert_array_equal(np.concatenate([o.qpos[0] for o in outs])[:, :6], whole.qpos)
    np.testing.assert_array_equal(np.concatenate([o.site_poses[0] for o in outs]), whole.site_poses)


def test_follow_in_pieces_equals_follow() -> None:
    """Random solution sets with switches, jumps and unreachable stretches, cut anywhere."""
    rng = np.random.default_rng(3)
    for trial in range(40):
        n_t, k, m = int(rng.integers(5, 300)), int(rng.integers(1, 5)), 3
        base = np.cumsum(rng.normal(0, 0.02, (n_t, k, m)), axis=0) + rng.normal(0, 1, (1, k, m))
        q = base + np.where(rng.random((n_t, 1, 1)) < 0.02, 0.5, 0.0)  # occasional jumps
        valid = rng.random((n_t, k)) < 0.9
        # Unreachable stretches of 1 to 6 samples.
        for start in np.flatnonzero(rng.random(n_t) < 0.04):
            valid[start : start + int(rng.integers(1, 7))] = False
        labels = tuple(f"b{i}" for i in range(k)) if k > 1 else ("numeric",)
        time = np.arange(n_t) * 0.01
        ref = rng.normal(0, 1, m)
        out, unr, branch, events = follow(time, q, valid, labels, ref)
        cuts = np.unique(np.r_[0, rng.integers(0, n_t, int(rng.integers(1, 30))), n_t])
        state = FollowState(ref)
        got: list[tuple[np.ndarray, np.ndarray, list[str], list[object]]] = []
        for a, b in itertools.pairwise(cuts):
            o, u, br, ev, state = follow_chunk(time[a:b], q[a:b], valid[a:b], labels, state)
            got.append((o, u, br, ev))
        np.testing.assert_array_equal(np.concatenate([g[0] for g in got]), out, err_msg=trial)
        np.testing.assert_array_equal(np.concatenate([g[1] for g in got]), unr)
        assert list(itertools.chain.from_iterable(g[2] for g in got)) == branch, trial
        assert list(itertools.chain.from_iterable(g[3] for g in got)) == events, trial


@pytest.mark.slow
def test_exact_sum_is_exact_in_any_pieces() -> None:
    rng = np.random.default_rng(11)
    for _ in range(20):
        x = rng.lognormal(-8, 6, int(rng.integers(1, 5000)))
        x[rng.random(len(x)) < 0.05] = 0.0
        x[rng.random(len(x)) < 0.01] = 5e-324  # subnormals
        exact = sum((Fraction(v) for v in x), Fraction(0)) / len(x)
        s = ExactSum()
        for part in np.array_split(x, int(rng.integers(1, 9))):
            s.add(part)
        assert s.mean() == float(exact)
    s = ExactSum()
    s.add(np.array([1.0, math.inf]))
    assert s.mean() == math.inf
    s.add(np.array([math.nan]))
    assert math.isnan(s.mean())


def test_a_piece_steps_in_one_rollout_call() -> None:
    from kinsim.physics import rollout
    from kinsim.scenario.stream import CHUNK_STEPS

    assert CHUNK_STEPS <= rollout.CHUNK
