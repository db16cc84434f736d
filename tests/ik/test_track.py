"""A serial arm along a path (``Robot.solve_path``, :mod:`kinsim.ik.track`) against a plain
loop over the samples: each sample solved on its own by ``robot.ik``, the branch
continuity picked by hand; and the trackers in pieces against the whole path at once."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from same_bits import assert_same_bits

from kinsim.ik.robot import Robot, load_robot
from kinsim.ik.track import ClosedFormTrack, NumericTrack
from kinsim.model.dh import DHRow, DHTable
from tests.ik.test_general_6r import SIXTEEN, SIXTEEN_Q

TWO_PI = 2.0 * np.pi
GAP = slice(100, 117)
"""Samples of the test paths moved out of reach."""


def joint_line(start: list[float], end: list[float], n: int) -> np.ndarray:
    """``(n, dof)``: a straight joint-space line (joints may turn past pi and past their
    limits); its FK are the test's targets."""
    s = np.linspace(0.0, 1.0, n)[:, None]
    return np.asarray(start) * (1.0 - s) + np.asarray(end) * s


def within(robot: Robot, q: np.ndarray) -> bool:
    return bool(np.all((q >= robot.limits[:, 0]) & (q <= robot.limits[:, 1])))


def closed_form_loop(
    robot: Robot, targets: np.ndarray, ref: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Every branch at every sample, one ``robot.ik`` a sample: a revolute joint takes the
    2 pi representative nearest the branch's last existing sample (the first: as
    ``robot.ik`` gives it from ``ref``), kept where the limits take it or take neither."""
    labels = robot.branch_labels
    q = np.zeros((len(targets), len(labels), robot.dof))
    valid = np.zeros((len(targets), len(labels)), dtype=bool)
    turning = ~robot.prismatic
    last: dict[str, np.ndarray] = {}
    for t, target in enumerate(targets):
        sol = robot.ik(target, q_ref=ref)
        for raw, label in zip(sol.all_q, sol.all_branches, strict=True):
            k = labels.index(label)
            unwrapped = raw.copy()
            if label in last:
                near = np.round((last[label] - raw) / TWO_PI) * TWO_PI
                unwrapped[turning] += near[turning]
            last[label] = unwrapped
            keep = within(robot, unwrapped) or not within(robot, raw)
            q[t, k] = unwrapped if keep else raw
            valid[t, k] = within(robot, q[t, k])
    return q, valid


def numeric_loop(robot: Robot, targets: np.ndarray, ref: np.ndarray) -> np.ndarray:
    """``(T, dof)``: each sample's solution nearest the previous one (``ref`` first)."""
    out, prev = [], ref
    for target in targets:
        sol = robot.ik(target, q_ref=prev)
        assert len(sol.q), "the test's path is reachable everywhere"
        prev = sol.q[0]
        out.append(prev)
    return np.array(out)


def out_of_reach(targets: np.ndarray, stretch: slice) -> np.ndarray:
    """The targets with a stretch moved 10 m away (no branch exists there)."""
    moved = targets.copy()
    moved[stretch, :3, 3] += 10.0
    return moved


@pytest.mark.parametrize(
    ("name", "start", "end"),
    [
        # UR5e's joints turn within +-2 pi: joints 1 and 6 keep turning past pi.
        ("ur5e", [0.3, -1.2, 1.5, -0.8, 1.1, 0.2], [4.5, -1.0, 1.2, -0.5, 1.3, -4.8]),
        # PUMA's joint 6 stops at +-pi: past it the branch takes the value within range.
        ("puma560", [0.1, -0.4, 0.3, 0.5, 0.8, 0.2], [0.9, -0.2, 0.1, 1.9, 1.0, 4.2]),
    ],
)
def test_closed_form_path_is_the_per_sample_loop(
    name: str, start: list[float], end: list[float]
) -> None:
    robot = load_robot(name)
    line = joint_line(start, end, 240)
    targets = out_of_reach(robot.fk(line), GAP)
    ref = robot.home_config()
    sol = robot.solve_path(targets, ref)
    want_q, want_valid = closed_form_loop(robot, targets, ref)
    assert sol.labels == robot.branch_labels
    assert sol.ordered
    np.testing.assert_array_equal(sol.valid, want_valid)
    np.testing.assert_allclose(sol.q[want_valid], want_q[want_valid], rtol=0.0, atol=1e-9)
    # The loop is not vacuous: no branch in the gap, and the branch the line starts on
    # is the line itself across the gap, a joint past pi included, but where the joint
    # range stops it (PUMA's joint 6 past pi: 2 pi less).
    assert not want_valid[GAP].any()
    col = int(np.argmin(np.abs(want_q[0] - line[0]).max(axis=1)))
    reach = np.ones(len(line), dtype=bool)
    reach[GAP] = False
    assert want_valid[reach, col].all()
    expect = np.where(line > robot.limits[:, 1], line - TWO_PI, line)
    np.testing.assert_allclose(want_q[reach, col], expect[reach], atol=1e-9)
    assert (np.abs(line[reach]) > np.pi).any()


def test_numeric_path_is_the_per_sample_loop() -> None:
    # A general 6R arm: no closed form, so one numeric track; well-separated solutions.
    robot = Robot(DHTable("sixteen", "standard", tuple(DHRow("R", *r, 0.0) for r in SIXTEEN)))
    q_start = np.array(SIXTEEN_Q)
    targets = robot.fk(joint_line(list(q_start), list(q_start + 0.25), 203))
    sol = robot.solve_path(targets, q_start)
    assert sol.labels == ("numeric",)
    assert not sol.ordered
    assert sol.valid.all()
    # Solutions verified to 1e-9 in pose: the joints agree to well within 1e-6 rad here.
    np.testing.assert_allclose(sol.q[:, 0], numeric_loop(robot, targets, q_start), atol=1e-6)


def test_numeric_path_without_any_solution_is_all_invalid() -> None:
    robot = load_robot("panda")
    targets = out_of_reach(robot.fk(joint_line([0.0] * 7, [0.1] * 7, 25)), slice(None))
    sol = robot.solve_path(targets, robot.home_config())
    assert sol.q.shape == (25, 1, 7)
    assert not sol.valid.any()


CUTS = [(0, 240), (0, 1, 2, 99, 100, 101, 117, 118, 240), (0, 7, 14, 60, 173, 240)]


@pytest.mark.parametrize("cuts", CUTS)
def test_closed_form_track_in_pieces_is_the_whole_path(cuts: tuple[int, ...]) -> None:
    robot = load_robot("puma560")
    start, end = [0.1, -0.4, 0.3, 0.5, 0.8, 0.2], [0.9, -0.2, 0.1, 1.9, 1.0, 4.2]
    targets = out_of_reach(robot.fk(joint_line(start, end, 240)), GAP)
    ref = robot.home_config()
    whole = robot.solve_path(targets, ref)
    track = ClosedFormTrack(robot, ref)
    parts = [track(targets[a:b], a) for a, b in itertools.pairwise(cuts)]
    np.testing.assert_array_equal(np.concatenate([p.q for p in parts]), whole.q)
    np.testing.assert_array_equal(np.concatenate([p.valid for p in parts]), whole.valid)


@pytest.mark.parametrize("cuts", CUTS)
def test_numeric_track_in_pieces_is_the_whole_path(cuts: tuple[int, ...]) -> None:
    robot = load_robot("panda")
    ref = np.array([0.0, -0.3, 0.0, -2.0, 0.0, 1.8, 0.8])
    targets = out_of_reach(robot.fk(joint_line(list(ref), list(ref + 0.4), 240)), GAP)
    whole = robot.solve_path(targets, ref)
    assert whole.valid[:100].all()
    assert not whole.valid[100:117].any()
    track = NumericTrack(robot, ref, len(targets), lambda keys: targets[keys])
    parts = [track(targets[a:b], a) for a, b in itertools.pairwise(cuts)]
    np.testing.assert_array_equal(np.concatenate([p.q for p in parts]), whole.q)
    np.testing.assert_array_equal(np.concatenate([p.valid for p in parts]), whole.valid)


@pytest.mark.parametrize("seed", range(6))
def test_compiled_continuity_is_numpys_bit_for_bit(seed: int) -> None:
    """The compiled continuity step of a closed-form track against its numpy twin, on
    hostile pieces: branches that vanish and come back, steps of every size (below, at and
    past the 3 rad shortcut, whole turns), NaN, signed zeros, a first piece of one sample."""
    from kinsim.ik import track as tracks

    rng = np.random.default_rng(4200 + seed)
    robot = load_robot(("puma560", "stanford", "ur5e")[seed % 3])
    robot.ik(robot.fk(robot.home_config()))  # loads the kernels
    kernel = tracks._compiled_continue()
    assert kernel is not None
    cols, dof = 8, 6
    steps = np.array([0.0, -0.0, 1e-3, 2.999, 3.0, np.pi, 3.5, TWO_PI, 9.0, 20.0])
    for _ in range(40):
        pieces = [1, *rng.integers(0, 30, rng.integers(1, 5))] if rng.random() < 0.3 else None
        pieces = pieces or [int(n) for n in rng.integers(1, 30, rng.integers(1, 5))]
        numpy_side = ClosedFormTrack(robot, robot.home_config())
        compiled = ClosedFormTrack(robot, robot.home_config())
        for n in pieces:
            jumps = rng.choice(steps, (n, cols, dof)) * rng.choice([-1.0, 1.0], (n, cols, dof))
            q = rng.uniform(-4.0, 4.0, (1, cols, dof)) + np.cumsum(jumps, axis=0)
            q[rng.random(q.shape) < 0.02] = np.nan
            q[rng.random(q.shape) < 0.03] = -0.0
            q[rng.random(q.shape) < 0.03] = 0.0
            exists = rng.random((n, cols)) > 0.2
            want_q, want_valid = numpy_side._continue(q.copy(), exists)
            first = compiled._filled is None
            filled = np.empty((cols, dof)) if first else np.array(compiled._filled)
            turns = np.zeros((cols, dof)) if first else np.array(compiled._turns)
            got_q, got_valid = np.empty_like(q), np.empty(exists.shape, dtype=bool)
            lo, hi, rev = compiled._lo, compiled._hi, compiled._revolute
            kernel(q, exists, rev, lo, hi, first, filled, turns, got_q, got_valid)
            compiled._filled, compiled._turns = filled, turns
            assert_same_bits(got_q, want_q)
            np.testing.assert_array_equal(got_valid, want_valid)
            assert numpy_side._filled is not None
            assert numpy_side._turns is not None
            assert_same_bits(filled, numpy_side._filled)
            assert_same_bits(turns, numpy_side._turns)


@pytest.mark.parametrize("cuts", CUTS)
def test_closed_form_track_compiled_or_not_is_the_same(
    cuts: tuple[int, ...], monkeypatch: pytest.MonkeyPatch
) -> None:
    """The public tracker in pieces, with and without its compiled step: the same bits."""
    from kinsim.ik import track as tracks

    robot = load_robot("ur5e")
    start, end = [0.3, -1.2, 1.5, -0.8, 1.1, 0.2], [4.5, -1.0, 1.2, -0.5, 1.3, -4.8]
    targets = out_of_reach(robot.fk(joint_line(start, end, 240)), GAP)
    ref = robot.home_config()
    robot.ik(targets[0])
    assert tracks._compiled_continue() is not None
    fast = ClosedFormTrack(robot, ref)
    compiled = [fast(targets[a:b], a) for a, b in itertools.pairwise(cuts)]
    monkeypatch.setattr(tracks, "_compiled_continue", lambda: None)
    slow = ClosedFormTrack(robot, ref)
    plain = [slow(targets[a:b], a) for a, b in itertools.pairwise(cuts)]
    for got, want in zip(compiled, plain, strict=True):
        assert_same_bits(got.q, want.q)
        np.testing.assert_array_equal(got.valid, want.valid)
