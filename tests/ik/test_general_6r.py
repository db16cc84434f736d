"""The complete method for general 6R arms (:mod:`kinsim.ik.general_6r.solver`).

References independent of the code under test: the DH product written out here, kinsim's
FK (exact against vendor models), Raghavan and Roth's structure checked at random angles,
and a many-seed Levenberg-Marquardt search as an independent count of the solutions.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from kinsim.ik.closed_form import poe
from kinsim.ik.general_6r import elimination, kernel
from kinsim.ik.general_6r import solver as general_6r
from kinsim.ik.numeric.solver import pose_errors, solve_numeric
from kinsim.ik.robot import Robot
from kinsim.model.dh import DHRow, DHTable, Frame

TWO_PI = 2.0 * math.pi


def _gap(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Largest joint difference modulo 2 pi over the last axis."""
    return np.abs(np.remainder(a - b + math.pi, TWO_PI) - math.pi).max(axis=-1)


def _rz(q: np.ndarray) -> np.ndarray:
    c, s = np.cos(q), np.sin(q)
    out = np.zeros(np.shape(q) + (4, 4))
    out[..., 0, 0], out[..., 0, 1], out[..., 1, 0], out[..., 1, 1] = c, -s, s, c
    out[..., 2, 2] = out[..., 3, 3] = 1.0
    return out


def _link(alpha: np.ndarray, a: np.ndarray, d: np.ndarray, theta: np.ndarray) -> np.ndarray:
    """Standard DH ``Rz(theta) Dz(d) Dx(a) Rx(alpha)``, written out entry by entry."""
    ct, st, ca, sa = np.cos(theta), np.sin(theta), np.cos(alpha), np.sin(alpha)
    out = np.zeros(np.shape(theta) + (4, 4))
    out[..., 0, :] = np.stack([ct, -st * ca, st * sa, a * ct], axis=-1)
    out[..., 1, :] = np.stack([st, ct * ca, -ct * sa, a * st], axis=-1)
    out[..., 2, :] = np.stack([np.zeros_like(ct), sa, ca, d], axis=-1)
    out[..., 3, 3] = 1.0
    return out


def _random_poses(rng: np.random.Generator, n: int) -> np.ndarray:
    u, _ = np.linalg.qr(rng.normal(size=(n, 3, 3)))
    u *= np.sign(np.linalg.det(u))[:, None, None]
    out = np.zeros((n, 4, 4))
    out[:, :3, :3], out[:, :3, 3], out[:, 3, 3] = u, rng.uniform(-0.5, 0.5, (n, 3)), 1.0
    return out


def _random_arms(rng: np.random.Generator, n: int) -> tuple[np.ndarray, np.ndarray]:
    """``n`` random general 6R arms as standard DH rows ``(n, 6, 4)`` (alpha, a, d,
    theta), with random base and tool poses: their constants ``G (n, 7, 4, 4)``."""
    dh = np.stack(
        [
            rng.uniform(-math.pi, math.pi, (n, 6)),
            rng.uniform(-0.5, 0.5, (n, 6)),
            rng.uniform(-0.5, 0.5, (n, 6)),
            rng.uniform(-math.pi, math.pi, (n, 6)),
        ],
        axis=-1,
    )
    links = _link(dh[..., 0], dh[..., 1], dh[..., 2], dh[..., 3])  # (n, 6, 4, 4)
    g = np.empty((n, 7, 4, 4))
    g[:, 0] = _random_poses(rng, n)
    g[:, 1:6] = links[:, :5]
    g[:, 6] = links[:, 5] @ _random_poses(rng, n)
    return dh, g


def _dh_fk(g: np.ndarray, q: np.ndarray) -> np.ndarray:
    """The DH product ``base Rz(q1) L1 ... Rz(q6) L6 tool`` for ``q (n, k, 6)``."""
    t = np.broadcast_to(g[:, None, 0], q.shape[:2] + (4, 4))
    for i in range(6):
        t = t @ _rz(q[..., i]) @ g[:, None, i + 1]
    return t


def _robot(rng: np.random.Generator, convention: str) -> Robot:
    rows = [
        DHRow(
            "R",
            rng.uniform(-math.pi, math.pi),
            rng.uniform(-0.5, 0.5),
            rng.uniform(-0.5, 0.5),
            rng.uniform(-math.pi, math.pi),
        )
        for _ in range(6)
    ]
    base = Frame.from_xyz_rpy(rng.uniform(-1, 1, 3), rng.uniform(-3, 3, 3))
    tool = Frame.from_xyz_rpy(rng.uniform(-0.2, 0.2, 3), rng.uniform(-3, 3, 3))
    return Robot(DHTable("general", convention, tuple(rows), base, tool))


def test_the_fourteen_quantities_have_raghavan_and_roths_structure() -> None:
    """The grid-interpolated coefficients reproduce the 14 quantities, computed directly
    from the matrices, at random angles of random arms (left: q3, q4, q5; right: q1,
    q2 for a random target)."""
    rng = np.random.default_rng(61)
    _, g = _random_arms(rng, 20)
    elim = elimination.Elimination(g)
    angles = rng.uniform(-math.pi, math.pi, (20, 50, 5))
    targets = _random_poses(rng, 20)
    ends = np.zeros((4, 2))
    ends[2, 0] = ends[3, 1] = 1.0

    def quantities(v: np.ndarray) -> np.ndarray:
        z, p = v[..., :3, 0], v[..., :3, 1]
        pp = (p * p).sum(-1, keepdims=True)
        pz = (p * z).sum(-1, keepdims=True)
        return np.concatenate([p, z, pp, pz, np.cross(p, z), pp * z - 2 * pz * p], axis=-1)

    def trig(q: np.ndarray) -> np.ndarray:
        return np.stack([np.ones_like(q), np.cos(q), np.sin(q)], axis=-1)

    gl = g[:, None]
    q1, q2, q3, q4, q5 = (angles[..., k] for k in range(5))
    left = _rz(q3) @ gl[:, :, 3] @ _rz(q4) @ gl[:, :, 4] @ _rz(q5) @ gl[:, :, 5] @ ends
    t45 = np.einsum("zki,zkj->zkij", trig(q4), trig(q5)).reshape(20, 50, 9)
    fit = np.einsum("zki,zinc,zkc->zkn", trig(q3), elim.left, t45)
    assert np.abs(fit - quantities(left)).max() < 1e-12
    inv = np.linalg.inv(gl)
    w = inv[:, :, 2] @ _rz(-q2) @ inv[:, :, 1] @ _rz(-q1) @ inv[:, :, 0]
    w = w @ targets[:, None] @ inv[:, :, 6] @ ends
    t12 = np.einsum("zki,zkj->zkij", trig(q1), trig(q2)).reshape(20, 50, 9)
    fit = np.einsum("znc,zkc->zkn", elim.right(targets), t12)
    assert np.abs(fit - quantities(w)).max() < 1e-12


@pytest.mark.slow
def test_ten_thousand_random_arms_the_original_is_among_the_solutions() -> None:
    """The completeness test: 10^4 random general 6R tables (random twists, lengths,
    offsets, base and tool), one random configuration each."""
    rng = np.random.default_rng(20261218)
    n = 10_000
    found = np.zeros(n, dtype=bool)
    counts = np.zeros(n, dtype=int)
    worst = 0.0
    for lo in range(0, n, 2_500):
        _, g = _random_arms(rng, 2_500)
        q0 = rng.uniform(-math.pi, math.pi, (2_500, 6))
        targets = _dh_fk(g, q0[:, None])[:, 0]
        q, ok, degenerate = elimination.complete(elimination.Elimination(g), targets)
        assert not degenerate.any()
        found[lo : lo + 2_500] = ((_gap(q, q0[:, None]) <= 1e-6) & ok).any(axis=1)
        counts[lo : lo + 2_500] = ok.sum(axis=1)
        # Every solution returned is one, by the DH product written out here.
        d = _dh_fk(g, q) - targets[:, None]
        worst = max(worst, float(np.abs(d).max(axis=(-1, -2))[ok].max()))
    assert found.mean() >= 0.999, f"original found in {found.mean():.4%}"
    assert worst <= 1e-9
    # Real roots of a real polynomial of degree 16 come in an even number, at most 16.
    assert counts.max() <= 16
    assert (counts % 2 == 0).mean() >= 0.999


@pytest.mark.slow
def test_counts_agree_with_a_many_seed_numeric_search() -> None:
    """An independent count: 600 Levenberg-Marquardt seeds per target find no solution
    the elimination missed, and the same number of distinct solutions on almost every
    target (measured: all)."""
    rng = np.random.default_rng(5)
    equal = 0
    arms = 30
    for k in range(arms):
        robot = _robot(rng, "standard" if k % 2 else "modified")
        q0 = robot.random_q(1, rng)
        target = robot.fk(q0)
        q, ok, _ = general_6r.General6R(robot).complete(target)
        algebraic = q[0, ok[0]]
        qn, okn = solve_numeric(robot, target, None, restarts=600, every_seed=True)
        pos, rot = pose_errors(robot, qn, target)
        numeric = qn[0, okn[0] & (pos[0] <= 1e-9) & (rot[0] <= 1e-9)]
        missed = _gap(numeric[:, None], algebraic[None]).min(axis=1) > 1e-6
        assert not missed.any(), f"arm {k}: the numeric search found a solution it missed"
        distinct: list[np.ndarray] = []
        for x in numeric:
            if all(_gap(x, y) > 1e-6 for y in distinct):
                distinct.append(x)
        equal += len(distinct) == len(algebraic)
    assert equal >= 0.9 * arms, f"counts agree on {equal}/{arms}"


@pytest.mark.parametrize("convention", ["modified", "standard"])
def test_robot_ik_returns_every_solution_verified_by_fk(convention: str) -> None:
    rng = np.random.default_rng(17 if convention == "modified" else 18)
    for _ in range(4):
        robot = _robot(rng, convention)
        q0 = robot.random_q(20, rng)
        targets = robot.fk(q0)
        batch = robot.ik_batch(targets)
        assert batch.method == general_6r.METHOD
        assert batch.q.shape == (20, 16, 6)
        mi, ki = np.nonzero(batch.exists)
        d = robot.fk(batch.q[mi, ki]) - targets[mi]
        assert np.abs(d).max() <= 1e-9
        found = ((_gap(batch.q, q0[:, None]) <= 1e-7) & batch.exists).any(axis=1)
        assert found.all()
        # A batch's columns are distinct solutions: robot.ik finds the same set.
        for m in range(0, 20, 5):
            one = robot.ik(targets[m])
            assert one.method == general_6r.METHOD
            assert len(one.all_q) == batch.exists[m].sum()
            assert (_gap(one.all_q[:, None], batch.q[m, batch.exists[m]][None]) < 1e-7).any(1).all()


def test_the_same_arm_in_the_other_convention_gives_the_same_solutions() -> None:
    rng = np.random.default_rng(23)
    for _ in range(3):
        robot = _robot(rng, "modified")
        other = Robot(robot.table.to_standard())
        for q0 in robot.random_q(5, rng):
            target = robot.fk(q0)
            a, b = robot.ik(target).all_q, other.ik(target).all_q
            assert len(a) == len(b) >= 1
            assert (_gap(a[:, None], b[None]) < 1e-7).any(axis=1).all()


def test_a_target_out_of_reach_has_no_solution_and_says_why() -> None:
    robot = _robot(np.random.default_rng(29), "modified")
    target = robot.fk(np.zeros(6))
    target[:3, 3] += 10.0
    sol = robot.ik(target)
    assert sol.method == general_6r.METHOD
    assert not sol.reachable
    assert len(sol.all_q) == 0
    assert "outside the workspace" in sol.reason


@pytest.mark.parametrize(
    ("name", "geometry"),
    [
        # Every pair of consecutive axes meeting (all a = 0).
        ("meeting", [(math.pi / 2 if k else 0.0, 0.0, 0.1 + 0.1 * k, 0.0) for k in range(6)]),
        # A PUMA-like arm with an offset (non-spherical) wrist: axes 1-2 and 5-6 meet.
        (
            "offset_wrist",
            [(0, 0, 0, 0), (-math.pi / 2, 0, 0.2, 0), (0, 0.43, 0, 0)]
            + [(-math.pi / 2, 0.02, 0.43, 0), (math.pi / 2, 0.05, 0, 0), (-math.pi / 2, 0, 0, 0)],
        ),
    ],
)
def test_an_arm_whose_end_readings_degenerate_is_taken_round_the_loop(
    name: str, geometry: list[tuple[float, float, float, float]]
) -> None:
    """Read from the base or the tool the six equations lose rank; a reading that starts
    at another joint of the loop does not, and finds every configuration."""
    robot = Robot(DHTable(name, "modified", tuple(DHRow("R", *x) for x in geometry)))
    assert not general_6r.recovers(general_6r.General6R(robot))
    assert not general_6r.recovers(general_6r.General6R(robot, reverse=True))
    form = general_6r.match(robot)
    assert form is not None
    rng = np.random.default_rng(37)
    q0 = robot.random_q(200, rng)
    targets = robot.fk(q0)
    batch = robot.ik_batch(targets)
    assert batch.method == general_6r.METHOD
    assert ((_gap(batch.q, q0[:, None]) <= 1e-7) & batch.exists).any(axis=1).all()
    mi, ki = np.nonzero(batch.exists)
    assert np.abs(robot.fk(batch.q[mi, ki]) - targets[mi]).max() <= 1e-9
    # The independent count on a few targets.
    for m in range(5):
        qn, okn = solve_numeric(robot, targets[m : m + 1], None, restarts=400, every_seed=True)
        pos, rot = pose_errors(robot, qn, targets[m : m + 1])
        numeric = qn[0, okn[0] & (pos[0] <= 1e-9) & (rot[0] <= 1e-9)]
        found = batch.q[m, batch.exists[m]]
        assert (_gap(numeric[:, None], found[None]).min(axis=1) < 1e-6).all()


def test_an_arm_without_six_degrees_of_freedom_stays_numeric() -> None:
    """Six parallel axes (a planar 6R arm): every reading degenerates; the numeric solver
    answers."""
    rows = tuple(DHRow("R", 0.0, 0.1 * k, 0.0, 0.0) for k in range(6))
    robot = Robot(DHTable("planar6", "modified", rows))
    assert general_6r.match(robot) is None
    q0 = robot.random_q(1, np.random.default_rng(3))[0]
    sol = robot.ik(robot.fk(q0))
    assert sol.method == "numeric"


def test_a_reversed_reading_takes_an_arm_its_base_reading_cannot() -> None:
    """Axes 1 and 2 parallel: read from the base the elimination degenerates, read from
    the tool it does not; the solutions are those of the chain as written."""
    h = math.pi / 2
    geometry = [(0, 0, 0, 0), (0, 0.3, 0, 0), (h, 0.2, 0.1, 0)]
    geometry += [(h, 0.1, 0.3, 0), (h, 0.05, 0.1, 0), (h, 0.1, 0, 0)]
    robot = Robot(DHTable("par12", "modified", tuple(DHRow("R", *x) for x in geometry)))
    form = general_6r.match(robot)
    assert form is not None
    assert not general_6r.recovers(general_6r.General6R(robot))
    assert general_6r.recovers(general_6r.General6R(robot, reverse=True))
    rng = np.random.default_rng(31)
    q0 = robot.random_q(50, rng)
    batch = robot.ik_batch(robot.fk(q0))
    assert batch.method == general_6r.METHOD
    assert ((_gap(batch.q, q0[:, None]) <= 1e-7) & batch.exists).any(axis=1).all()


# A general arm (standard DH rows alpha, a, d; theta = 0) and a configuration whose pose
# has the full 16 real solutions: found by a hill climb on the solution count over random
# arms and configurations (`kinsim.ik.general_6r.solver.complete` as the count), rounded to 1e-6.
SIXTEEN = (
    (2.167041, 0.351262, -0.2514),
    (1.397584, -0.314272, -0.261572),
    (1.93648, 0.092424, -0.335357),
    (-0.667254, -0.420368, -0.460109),
    (1.656705, -0.283887, 0.508667),
    (-0.243959, -0.268129, 0.213498),
)
SIXTEEN_Q = (0.148821, -2.433645, 1.946803, -0.689171, -1.87561, -0.131757)


def test_a_pose_with_sixteen_real_solutions_gets_all_sixteen() -> None:
    robot = Robot(DHTable("sixteen", "standard", tuple(DHRow("R", *r, 0.0) for r in SIXTEEN)))
    target = robot.fk(np.array(SIXTEEN_Q))
    sol = robot.ik(target)
    assert sol.method == general_6r.METHOD
    assert len(sol.all_q) == 16
    assert np.abs(robot.fk(sol.all_q) - target).max() <= 1e-9
    # Well apart and away from singularities: 16 distinct solutions, not a cluster.
    gaps = _gap(sol.all_q[:, None], sol.all_q[None]) + 10.0 * np.eye(16)
    assert gaps.min() > 0.1
    # The independent count: 2,000 LM seeds find these 16 and no other.
    qn, okn = solve_numeric(robot, target[None], None, restarts=2000, every_seed=True)
    pos, rot = pose_errors(robot, qn, target[None])
    numeric = qn[0, okn[0] & (pos[0] <= 1e-9) & (rot[0] <= 1e-9)]
    near = _gap(numeric[:, None], sol.all_q[None])
    assert (near.min(axis=1) < 1e-6).all()
    assert (near.min(axis=0) < 1e-6).all()


@pytest.mark.parametrize("scale", [1e-6, 1e-3, 60.0])
def test_a_tiny_or_a_huge_arm_is_solved_like_a_metre_sized_one(scale: float) -> None:
    """Lengths of micrometres or tens of metres: the elimination works in units of the
    arm's length scale (p.p and l differ by 12 orders of magnitude for a 1 um arm)."""
    rng = np.random.default_rng(53)
    rows = tuple(
        DHRow("R", rng.uniform(-3, 3), scale * rng.uniform(-0.9, 0.9), scale * rng.random(), 0.0)
        for _ in range(6)
    )
    robot = Robot(DHTable("scaled", "modified", rows))
    assert general_6r.match(robot) is not None
    q0 = robot.random_q(30, rng)
    targets = robot.fk(q0)
    batch = robot.ik_batch(targets)
    assert batch.method == general_6r.METHOD
    assert ((_gap(batch.q, q0[:, None]) <= 1e-7) & batch.exists).any(axis=1).all()
    mi, ki = np.nonzero(batch.exists)
    d = robot.fk(batch.q[mi, ki]) - targets[mi]
    assert np.abs(d[:, :3, :3]).max() <= 1e-9
    assert np.abs(d[:, :3, 3]).max() <= 1e-9 * max(scale, 1.0)


def test_every_reading_compiled_gives_the_reference_candidates() -> None:
    """The compiled elimination (deflated 16 x 16 eigenproblem where the arm allows)
    against the numpy method it replaced (24 x 24), in every reading of the chain (from
    the tool, round the loop: target-dependent left sides for shifts 1 to 3)."""
    rng = np.random.default_rng(71)
    robot = _robot(rng, "modified")
    targets = robot.fk(robot.random_q(8, rng))
    for reverse, shift in general_6r.READINGS:
        fast = general_6r.General6R(robot, reverse, shift)
        slow = general_6r.Reference6R(robot, reverse, shift)
        q, ok, degenerate = fast.complete(targets)
        qr, okr, degr = slow.complete(targets)
        assert (ok == okr).all(), (reverse, shift)
        assert (degenerate == degr).all(), (reverse, shift)
        assert _gap(q, qr)[ok].max(initial=0.0) <= 1e-8, (reverse, shift)


@pytest.mark.parametrize("convention", ["modified", "standard"])
def test_robot_ik_gives_the_reference_methods_solutions_in_its_order(convention: str) -> None:
    """``robot.ik`` (one compiled call) and the method as it was (numpy elimination,
    the general path of kinsim.ik.solve) on a Robot of the same table: the same
    solutions, labels, order and flags, with and without ``q_ref``."""
    rng = np.random.default_rng(73 if convention == "modified" else 74)
    for _ in range(3):
        robot = _robot(rng, convention)
        reference = Robot(robot.table)
        assert general_6r.bind_reference(reference) is not None
        q0 = robot.random_q(12, rng)
        for k, target in enumerate(robot.fk(q0)):
            ref = q0[k] + 0.3 if k % 2 else None
            a, b = robot.ik(target, q_ref=ref), reference.ik(target, q_ref=ref)
            assert a.method == b.method == general_6r.METHOD
            assert a.all_branches == b.all_branches
            assert a.branches == b.branches
            assert (a.within_limits == b.within_limits).all()
            assert (a.reachable, a.singular, a.reason) == (b.reachable, b.singular, b.reason)
            if len(a.all_q):
                assert np.abs(a.all_q - b.all_q).max() <= 1e-9


def test_the_axis_lines_are_the_chains_own_fk_at_zero_bit_for_bit() -> None:
    """The axis lines an arm's first IK reads (:func:`kinsim.ik.closed_form.poe.axes_of`,
    computed by a walk of its own) are the frames of the chain's FK at ``q = 0`` in the
    modified convention and its tool pose, to the bit, signs of zero included (the
    closed forms' ``atan2`` of an exact zero depends on its sign): random chains of 2 to
    7 joints, revolute and prismatic, both conventions, exact and signed-zero
    parameters, exact and general base and tool rotations."""
    rng = np.random.default_rng(41)
    special = [0.0, -0.0, 1.0, -1.0, math.pi / 2, -math.pi / 2, math.pi]

    def value() -> float:
        return float(rng.choice(special)) if rng.uniform() < 0.6 else rng.uniform(-2, 2)

    def frame() -> Frame:
        kind = rng.integers(3)
        if kind == 0:
            return Frame.from_xyz_rpy([0.0, 0.0, 0.0], [0.0, 0.0, 0.0])
        if kind == 1:
            xyz = rng.uniform(-1, 1, 3) * (rng.uniform(size=3) < 0.5)
            return Frame.from_xyz_rpy(xyz, [float(rng.choice(special)) for _ in range(3)])
        return Frame.from_xyz_rpy(rng.uniform(-1, 1, 3), rng.uniform(-3, 3, 3))

    for k in range(300):
        rows = tuple(
            DHRow("P" if rng.uniform() < 0.15 else "R", value(), value(), value(), value())
            for _ in range(int(rng.integers(2, 8)))
        )
        convention = "standard" if k % 2 else "modified"
        robot = Robot(DHTable(f"chain{k}", convention, rows, frame(), frame()))
        axes = poe.axes_of(robot)
        frames = Robot(robot.table.to_modified()).fk_all(np.zeros(robot.dof))
        assert axes.h.tobytes() == np.ascontiguousarray(frames[1:, :3, 2]).tobytes(), k
        assert axes.points.tobytes() == np.ascontiguousarray(frames[1:, :3, 3]).tobytes(), k
        assert axes.tool.tobytes() == robot.fk(np.zeros(robot.dof)).tobytes(), k


def test_a_matrix_proven_well_conditioned_is_so() -> None:
    """The bound that spares the SVD of a leading matrix (and of a solution's Jacobian):
    where it proves ``s_min / s_max`` above a score, numpy's SVD finds it above that
    score; it proves it for matrices well inside (condition under a thousandth of
    ``1 / score``) and never for singular ones."""
    rng = np.random.default_rng(43)
    proven = 0
    for k in range(600):
        n = 12 if k % 2 else 6
        u, _ = np.linalg.qr(rng.normal(size=(n, n)))
        v, _ = np.linalg.qr(rng.normal(size=(n, n)))
        condition = 10.0 ** rng.uniform(0, 9)
        s = np.geomspace(1.0, 1.0 / condition, n) * 10.0 ** rng.uniform(-6, 6)
        a = (u * s) @ v.T
        if k % 7 == 0:
            a[:, -1] = a[:, 0]  # singular
        score = 10.0 ** rng.uniform(-7, -3)
        sv = np.linalg.svd(a, compute_uv=False)
        if kernel._proves_conditioned(a, score):
            proven += 1
            assert sv[-1] / sv[0] > score, (k, condition, score)
        elif k % 7 and condition < 1e-3 / score:
            raise AssertionError(f"not proven: condition {condition:.3g}, score {score:.3g}")
    assert proven > 200


def test_a_calibration_split_over_two_threads_answers_as_one_thread(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """The calibration's check, half of it on the helper thread: the same answer as on one
    thread for every place of a configuration it cannot recover (NaN: its pose is no
    rigid transform), and for a reading that recovers nothing (axes 1 and 2 parallel,
    read from the base)."""
    rng = np.random.default_rng(53)
    robot = _robot(rng, "modified")
    solver = general_6r.General6R(robot)
    h = math.pi / 2
    geometry = [(0, 0, 0, 0), (0, 0.3, 0, 0), (h, 0.2, 0.1, 0)]
    geometry += [(h, 0.1, 0.3, 0), (h, 0.05, 0.1, 0), (h, 0.1, 0, 0)]
    parallel = Robot(DHTable("par12", "modified", tuple(DHRow("R", *x) for x in geometry)))
    cases = [(solver, robot.random_q(24, rng), True)]
    for row in (0, 5, 11, 12, 23):
        q = robot.random_q(24, rng)
        q[row] = math.nan
        cases.append((solver, q, False))
    cases.append((general_6r.General6R(parallel), parallel.random_q(24, rng), False))
    helper = general_6r._helper()
    if helper is None:
        pytest.skip("one core: no helper thread")
    handed = []
    submit = helper.submit
    monkeypatch.setattr(helper, "submit", lambda *a: handed.append(len(a[1])) or submit(*a))
    split = [general_6r.recovers(s, q) for s, q, _ in cases]
    assert handed == [12] * len(cases)
    monkeypatch.setattr(general_6r, "_helper", lambda: None)
    alone = [general_6r.recovers(s, q) for s, q, _ in cases]
    assert split == alone == [want for _, _, want in cases]
