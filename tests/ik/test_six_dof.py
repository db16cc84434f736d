"""Closed forms of 6-joint arms by geometry: invariance, completeness, independent counts.

References are independent of the subproblem solver: the arm's own DH forward kinematics
(:meth:`SerialChain.fk`, :meth:`SerialChain.fk_all`), the configuration that made each
target, the numeric solver's solutions from many seeds, the lecture's closed forms
(``lecture_puma``, ``lecture_stanford``) and a brute-force 2 pi wrap.
"""

from __future__ import annotations

import copy
import math
import pickle
from dataclasses import FrozenInstanceError, fields, replace

import lecture_puma
import lecture_stanford
import numpy as np
import pytest

from kinsim.errors import ParameterError, ShapeError, TargetError
from kinsim.ik import closed, solve, solve_batch
from kinsim.ik.closed_form import six_dof
from kinsim.ik.robot import Robot, load_robot
from kinsim.ik.solution import IKSolution
from kinsim.model.dh import DHRow, DHTable, Frame, JointType
from kinsim.model.from_axes import AxisLine, axis_lines, dh_from_axes
from kinsim.model.transforms import pose_error

ARMS = ("puma560", "stanford", "ur5e")
FAMILY = {
    "puma560": "spherical_wrist_parallel",
    "stanford": "spherical_wrist_prismatic",
    "ur5e": "three_parallel",
}
DEG = math.pi / 180


def _angle_gap(robot: Robot, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Max joint difference, revolute joints modulo 2 pi."""
    d = a - b
    d = np.where(robot.prismatic, d, np.remainder(d + np.pi, 2 * np.pi) - np.pi)
    return np.abs(d).max(axis=-1)


def _same_set(robot: Robot, a: np.ndarray, b: np.ndarray, tol: float = 1e-7) -> bool:
    """``a`` and ``b`` ``(n, dof)`` hold the same configurations (modulo 2 pi)."""
    if len(a) != len(b):
        return False
    gap = _angle_gap(robot, a[:, None], b[None])
    return bool((gap.min(axis=1) < tol).all() and (gap.min(axis=0) < tol).all())


def _random_frame(rng: np.random.Generator) -> Frame:
    return Frame.from_xyz_rpy(rng.uniform(-0.5, 0.5, 3), rng.uniform(-math.pi, math.pi, 3))


def _variant(
    robot: Robot, rng: np.random.Generator, flips: bool
) -> tuple[Robot, np.ndarray, np.ndarray, Frame, Frame]:
    """An equivalent table: joint senses flipped, offsets added, another base and tool,
    sometimes the other convention. Returns the robot, the signs ``s`` and offsets ``o``
    with ``q = s (q' + o)``, and the base and tool put in front of and after the arm."""
    table = robot.table.to_modified()
    rows = list(table.rows)
    tool = table.tool.matrix
    signs = np.where(rng.random(6) < 0.5, -1.0, 1.0) if flips else np.ones(6)
    shifts = rng.uniform(-1.0, 1.0, 6)
    for i in range(6):
        r = rows[i]
        if signs[i] < 0:
            # Frame i turned by pi about its x axis: z_i, the joint variable and d reverse.
            r = replace(
                r, alpha=r.alpha + math.pi, theta=-r.theta, d=-r.d, lower=-r.upper, upper=-r.lower
            )
            if i + 1 < 6:
                rows[i + 1] = replace(rows[i + 1], alpha=rows[i + 1].alpha - math.pi)
            else:
                tool = np.diag([1.0, -1.0, -1.0, 1.0]) @ tool
        if r.is_prismatic:
            r = replace(r, d=r.d + shifts[i], lower=r.lower - shifts[i], upper=r.upper - shifts[i])
        else:
            r = replace(
                r, theta=r.theta + shifts[i], lower=r.lower - shifts[i], upper=r.upper - shifts[i]
            )
        rows[i] = r
    pre, post = _random_frame(rng), _random_frame(rng)
    out = DHTable(
        "variant",
        "modified",
        tuple(rows),
        base=Frame.from_matrix(pre.matrix @ table.base.matrix),
        tool=Frame.from_matrix(tool @ post.matrix),
    )
    if rng.random() < 0.5:
        out = out.to_standard()
    return Robot(out), signs, shifts, pre, post


@pytest.mark.parametrize("name", ARMS)
@pytest.mark.parametrize("flips", [False, True])
def test_equivalent_tables_give_identical_solution_sets(name: str, flips: bool) -> None:
    robot = load_robot(name)
    rng = np.random.default_rng(10 * ARMS.index(name) + flips)
    q = robot.random_q(60, rng)
    targets = robot.fk(q)
    base = solve_batch(robot, targets)
    assert base.method == f"closed-form:{FAMILY[name]}"
    for _ in range(6):
        other, signs, shifts, pre, post = _variant(robot, rng, flips)
        np.testing.assert_allclose(
            other.fk(signs * q - shifts), pre.matrix @ targets @ post.matrix, atol=1e-12
        )
        batch = solve_batch(other, pre.matrix @ targets @ post.matrix)
        assert batch.method == base.method
        mapped = signs * (np.asarray(batch.q) + shifts)
        for m in range(len(q)):
            assert _same_set(robot, mapped[m][batch.exists[m]], base.q[m][base.exists[m]])
            assert _same_set(robot, mapped[m][batch.valid[m]], base.q[m][base.valid[m]])
        if not flips:
            # Offsets, base, tool and convention leave the geometry, hence the labels.
            assert batch.branches == base.branches


def _random_arm(family: str, rng: np.random.Generator) -> Robot:
    """A random arm of a family: random lengths, free twists, offsets, base and tool."""

    def u(lo: float, hi: float) -> float:
        return float(rng.uniform(lo, hi))

    def sign() -> float:
        return 1.0 if rng.random() < 0.5 else -1.0

    wrist = [(sign() * 90 * DEG, 0.0, 0.0), (sign() * 90 * DEG, 0.0, u(-0.2, 0.2))]
    if family == "spherical_wrist_parallel":
        geo = [
            (0.0, 0.0, u(0.0, 0.5)),
            (sign() * 90 * DEG, u(-0.1, 0.1), u(-0.3, 0.3)),
            (0.0, u(0.2, 0.8), u(-0.2, 0.2)),
            (sign() * 90 * DEG, u(-0.2, 0.2), u(0.2, 0.8)),
            *wrist,
        ]
    elif family == "spherical_wrist_intersecting":
        geo = [
            (0.0, 0.0, u(0.0, 0.5)),
            (sign() * 90 * DEG, 0.0, 0.0),
            (u(20, 160) * DEG * sign(), u(0.2, 0.6), u(-0.2, 0.2)),
            (u(20, 160) * DEG * sign(), u(-0.2, 0.2), u(0.2, 0.6)),
            *wrist,
        ]
    elif family == "spherical_wrist_prismatic":
        geo = [
            (0.0, 0.0, u(0.0, 0.5)),
            (sign() * 90 * DEG, 0.0, u(-0.3, 0.3)),
            (sign() * 90 * DEG, 0.0, 0.0),
            (0.0, u(-0.1, 0.1), u(0.0, 0.2)),
            *wrist,
        ]
    else:
        geo = [
            (0.0, 0.0, u(0.0, 0.3)),
            (sign() * 90 * DEG, 0.0, u(-0.2, 0.2)),
            (0.0, u(0.2, 0.6) * sign(), u(-0.2, 0.2)),
            (0.0, u(0.2, 0.6) * sign(), u(-0.2, 0.2)),
            (sign() * 90 * DEG, 0.0, u(0.05, 0.2)),
            (sign() * 90 * DEG, 0.0, u(0.05, 0.2)),
        ]
    rows = []
    for i, (alpha, a, d) in enumerate(geo):
        if family == "spherical_wrist_prismatic" and i == 2:
            kind, lo, hi = JointType.PRISMATIC, -2.0, 2.0
        else:
            kind, lo, hi = JointType.REVOLUTE, -math.pi, math.pi
        rows.append(DHRow(kind, alpha=alpha, a=a, d=d, theta=u(-1, 1), lower=lo, upper=hi))
    table = DHTable(
        "random", "modified", tuple(rows), base=_random_frame(rng), tool=_random_frame(rng)
    )
    return Robot(table)


@pytest.mark.slow
@pytest.mark.parametrize("family", six_dof.FAMILIES)
def test_random_arms_of_each_family_find_the_original_configuration(family: str) -> None:
    rng = np.random.default_rng(six_dof.FAMILIES.index(family) + 100)
    found = total = 0
    for _ in range(150):
        robot = _random_arm(family, rng)
        q = robot.random_q(20, rng)
        targets = robot.fk(q)
        batch = solve_batch(robot, targets)
        assert batch.method == f"closed-form:{family}"
        # Every reported solution reaches its target by the table's own DH kinematics.
        mi, ki = np.nonzero(batch.exists)
        err = pose_error(robot.fk(batch.q[mi, ki]), targets[mi])
        assert err.position.max() <= 1e-9
        assert err.rotation.max() <= 1e-9
        gap = _angle_gap(robot, np.asarray(batch.q), q[:, None, :])
        found += int(((gap < 1e-6) & batch.valid).any(axis=1).sum())
        total += len(q)
    assert found / total >= 0.999, f"{total - found} of {total} originals missing"


@pytest.mark.parametrize("name", ARMS)
def test_every_numeric_solution_is_among_the_closed_form_solutions(name: str) -> None:
    # An independent count: Levenberg-Marquardt from 72 random seeds per target.
    robot = load_robot(name)
    rng = np.random.default_rng(77)
    numeric_total = 0
    for q in robot.random_q(12, rng):
        target = robot.fk(q)
        closed_sol = solve(robot, target)
        numeric = solve(robot, target, method="numeric")
        numeric_total += len(numeric.all_q)
        assert len(numeric.all_q) <= len(closed_sol.all_q)
        gap = _angle_gap(robot, numeric.all_q[:, None], closed_sol.all_q[None])
        assert (gap.min(axis=1) < 1e-6).all()
    assert numeric_total >= 12


def _general_path(robot: Robot) -> None:
    """Make ``robot.ik`` take the general (batch, then sort in numpy) path."""
    form = closed.closed_form(robot)
    assert form is not None
    closed._CACHE[robot] = replace(form, one=None)


@pytest.mark.parametrize("name", ARMS)
def test_compiled_single_pose_path_equals_the_general_path(name: str) -> None:
    fast = load_robot(name)
    slow = load_robot(name)
    _general_path(slow)
    rng = np.random.default_rng(5)
    # Wide configurations: many solutions fall outside the limits, some targets too.
    q = rng.uniform(-4.0, 4.0, (150, 6))
    q[:, fast.prismatic] = rng.uniform(-0.5, 2.0, (150, int(fast.prismatic.sum())))
    for i, target in enumerate(fast.fk(q)):
        ref = None if i % 2 else fast.random_q(1, rng)[0]
        a, b = fast.ik(target, ref), slow.ik(target, ref)
        assert a.branches == b.branches
        assert a.all_branches == b.all_branches
        np.testing.assert_allclose(a.all_q, b.all_q, atol=1e-12)
        assert np.array_equal(a.within_limits, b.within_limits)
        assert (a.reachable, a.singular, a.method, a.reason) == (
            b.reachable,
            b.singular,
            b.method,
            b.reason,
        )
        np.testing.assert_allclose(a.position_error, b.position_error, atol=1e-15)


@pytest.mark.parametrize("name", ARMS)
def test_a_target_of_any_layout_gets_the_answer_of_its_c_contiguous_copy(name: str) -> None:
    """The single-pose solver checks the target's shape and strides itself (the caller
    only its type, dtype and dimensions): a Fortran-ordered, strided, byte-swapped,
    read-only or list target is answered as the plain array is, and a wrong shape is
    refused as the general path refuses it."""
    robot = load_robot(name)
    rng = np.random.default_rng(17)
    for target in robot.fk(robot.random_q(10, rng)):
        ref = robot.random_q(1, rng)[0]
        wide = np.zeros((4, 8))
        wide[:, ::2] = target
        frozen = target.copy()
        frozen.setflags(write=False)
        swapped = target.astype(">f8")
        for q_ref in (None, ref, ref.tolist(), np.asfortranarray(np.stack([ref, ref]))[0]):
            want = robot.ik(target.copy(), q_ref)
            for variant in (
                np.asfortranarray(target),
                wide[:, ::2],
                swapped,
                frozen,
                target.tolist(),
            ):
                got = robot.ik(variant, q_ref)
                assert got.branches == want.branches
                assert np.array_equal(got.all_q, want.all_q)
                assert np.array_equal(got.position_error, want.position_error)
                assert (got.reachable, got.singular, got.reason) == (
                    want.reachable,
                    want.singular,
                    want.reason,
                )
    for bad in (
        np.zeros((3, 4)),
        np.zeros((4, 5)),
        np.zeros((8, 8))[::2, ::2][:3],
        np.eye(4)[None],
    ):
        with pytest.raises(ShapeError, match="target"):
            robot.ik(bad)
    # A reference array the solver refuses is named as checked_q names it.
    target = robot.fk(robot.home_config())
    for value, error in (
        (1e5, ParameterError),
        (math.inf, ParameterError),
        (math.nan, TargetError),
    ):
        ref = np.zeros(6)
        ref[2] = value
        with pytest.raises(error, match=r"^q_ref: "):
            robot.ik(target, ref)
    with pytest.raises(ShapeError, match=r"^q_ref: "):
        robot.ik(target, np.zeros(5))


def test_a_single_pose_result_reads_copies_and_pickles_as_its_fields() -> None:
    """The compiled single-pose result makes its views on first access: each field read
    again is the same object, a copy or a pickle is a plain IKSolution of equal fields, and
    assigning one is refused as for any frozen dataclass."""
    robot = load_robot("ur5e")
    rng = np.random.default_rng(11)
    for target in robot.fk(robot.random_q(20, rng)):
        sol = robot.ik(target)
        assert isinstance(sol, IKSolution)
        assert repr(sol).startswith("IKSolution(q=array(")
        assert sol.q is sol.q
        assert sol.branches is sol.branches
        assert sol.all_branches is sol.all_branches
        for other in (pickle.loads(pickle.dumps(sol)), copy.copy(sol)):
            assert type(other) is IKSolution
            for f in fields(IKSolution):
                a, b = getattr(sol, f.name), getattr(other, f.name)
                if isinstance(a, np.ndarray):
                    assert np.array_equal(a, b)
                    assert a.dtype == b.dtype
                else:
                    assert a == b
        changed = replace(sol, reason="x")
        assert changed.reason == "x"
        assert np.array_equal(changed.q, sol.q)
        with pytest.raises(FrozenInstanceError):
            sol.q = np.zeros((1, 6))  # type: ignore[misc]
        assert not sol.q.flags.writeable


def test_labels_are_the_lecture_branches() -> None:
    for name, lecture in (("puma560", lecture_puma), ("stanford", lecture_stanford)):
        robot = load_robot(name)
        form = lecture.match(robot.table.to_modified())
        assert form is not None
        assert form.solve is not None
        q = robot.random_q(500, np.random.default_rng(3))
        targets = robot.fk(q)
        batch = solve_batch(robot, targets)
        ref = form.solve(targets, None)
        assert set(batch.branches) == set(form.branches)
        for k, label in enumerate(batch.branches):
            j = form.branches.index(label)
            m = batch.exists[:, k]
            assert m.mean() > 0.99
            assert (_angle_gap(robot, batch.q[m, k], ref.q[m, j]) < 1e-7).all()


def _meet(p1: np.ndarray, d1: np.ndarray, p2: np.ndarray, d2: np.ndarray) -> np.ndarray:
    """The point where two lines meet (the midpoint of their common perpendicular)."""
    ts = np.linalg.lstsq(np.stack([d1, -d2], axis=1), p2 - p1, rcond=None)[0]
    return np.asarray(0.5 * (p1 + ts[0] * d1 + p2 + ts[1] * d2))


def _words_from_dh(robot: Robot, q: np.ndarray) -> list[tuple[str, str, str]]:
    """The branch words from the modified DH frames (frame i's z axis and origin lie on
    joint i's axis); the wrist point is where axes 5 and 6 meet."""
    chain = Robot(robot.table.to_modified())
    out = []
    for f in chain.fk_all(q):
        z1, z2 = f[1, :3, 2], f[2, :3, 2]
        w = _meet(f[5, :3, 3], f[5, :3, 2], f[6, :3, 3], f[6, :3, 2]) - f[1, :3, 3]
        reach = w @ np.cross(z2, z1)
        side = reach * (w @ z2)
        s, e, wr = f[2, :3, 3], f[3, :3, 3], f[4, :3, 3]
        bend = np.linalg.det(np.array([e - s, z2, wr - s]))
        wrist = np.cross(f[4, :3, 2], f[6, :3, 2]) @ f[5, :3, 2]
        out.append(
            (
                "left" if side > 0 else "right",
                "up" if -np.sign(reach) * bend > 0 else "down",
                "noflip" if wrist >= 0 else "flip",
            )
        )
    return out


@pytest.mark.parametrize("name", ["puma560", "ur5e"])
def test_labels_follow_the_geometry_of_the_dh_frames(name: str) -> None:
    robot = load_robot(name)
    batch = solve_batch(robot, robot.fk(robot.random_q(300, np.random.default_rng(8))))
    for k, label in enumerate(batch.branches):
        words = _words_from_dh(robot, batch.q[batch.exists[:, k], k])
        assert all("/".join(w) == label for w in words)


def test_rtb_stanford_with_boom_offset_has_the_closed_form() -> None:
    # Corke's Robotics Toolbox for Python: a3 = 0.0203 m on the boom link (standard DH).
    r, p = JointType.REVOLUTE, JointType.PRISMATIC
    lim = 170 * DEG
    rows = (
        DHRow(r, alpha=-90 * DEG, a=0.0, d=0.412, theta=0.0, lower=-lim, upper=lim),
        DHRow(r, alpha=90 * DEG, a=0.0, d=0.154, theta=0.0, lower=-lim, upper=lim),
        DHRow(p, alpha=0.0, a=0.0203, d=0.0, theta=-90 * DEG, lower=0.3048, upper=1.27),
        DHRow(r, alpha=-90 * DEG, a=0.0, d=0.0, theta=0.0, lower=-lim, upper=lim),
        DHRow(r, alpha=90 * DEG, a=0.0, d=0.0, theta=0.0, lower=-90 * DEG, upper=90 * DEG),
        DHRow(r, alpha=0.0, a=0.0, d=0.0, theta=0.0, lower=-lim, upper=lim),
    )
    robot = Robot(DHTable("rtb_stanford", "standard", rows))
    q = robot.random_q(2000, np.random.default_rng(9))
    batch = solve_batch(robot, robot.fk(q))
    assert batch.method == "closed-form:spherical_wrist_prismatic"
    gap = _angle_gap(robot, np.asarray(batch.q), q[:, None, :])
    assert ((gap < 1e-7) & batch.valid).any(axis=1).all()


def _wrap_reference(x: float, lo: float, hi: float, centre: float | None) -> float:
    """Brute force: every x + 2 pi k; the in-range one nearest the centre (or x), else
    the least violation."""
    cands = [x + 2 * math.pi * k for k in range(-4, 5)]
    inside = [c for c in cands if lo <= c <= hi]
    if inside:
        return min(inside, key=lambda c: abs(c - (x if centre is None else centre)))
    return min(cands, key=lambda c: max(lo - c, 0.0) + max(c - hi, 0.0))


def test_compiled_wrap_against_brute_force() -> None:
    rng = np.random.default_rng(21)
    for _ in range(3000):
        lo = rng.uniform(-7.0, 1.0)
        hi = lo + rng.choice([rng.uniform(0.1, 2.0), rng.uniform(2.0, 13.0)])
        x, centre = rng.uniform(-12.0, 12.0), rng.uniform(lo, hi)
        for c in (None, centre):
            got = six_dof.wrap_joint(x, lo, hi, True, 0.0 if c is None else c, c is not None)
            assert got == pytest.approx(_wrap_reference(x, lo, hi, c), abs=1e-12)
    assert six_dof.wrap_joint(7.0, -1.0, 1.0, False, 0.0, True) == 7.0  # prismatic: no wrap


def test_rtb_standard_dh_puma_is_recognised_and_complete() -> None:
    # Robotics Toolbox for Python's own Puma560 (standard DH, first twist +90 deg): the
    # table the earlier name-and-sign matcher missed.
    r = JointType.REVOLUTE
    geo = (
        (90, 0.0, 0.67183, -160, 160),
        (0, 0.4318, 0.0, -45, 225),
        (-90, 0.0203, 0.15005, -225, 45),
        (90, 0.0, 0.4318, -110, 170),
        (-90, 0.0, 0.0, -100, 100),
        (0, 0.0, 0.0, -266, 266),
    )
    rows = tuple(
        DHRow(r, alpha=al * DEG, a=a, d=d, theta=0.0, lower=lo * DEG, upper=hi * DEG)
        for al, a, d, lo, hi in geo
    )
    robot = Robot(DHTable("rtb_puma560", "standard", rows))
    q = robot.random_q(2000, np.random.default_rng(12))
    targets = robot.fk(q)
    batch = solve_batch(robot, targets)
    assert batch.method == "closed-form:spherical_wrist_parallel"
    gap = _angle_gap(robot, np.asarray(batch.q), q[:, None, :])
    assert ((gap < 1e-7) & batch.valid).any(axis=1).all()
    mi, ki = np.nonzero(batch.exists)
    err = pose_error(robot.fk(batch.q[mi, ki]), targets[mi])
    assert max(err.position.max(), err.rotation.max()) <= 1e-9


def _reversed_arm(robot: Robot, rng: np.random.Generator) -> Robot:
    """The arm read from its tool to its base, as a DH table of its own (from its axis
    lines in reverse order, directions reversed, a random tip pose at zero)."""
    lines, _ = axis_lines(robot)
    rev = [
        AxisLine(
            line.joint_type,
            line.point,
            tuple(-np.asarray(line.direction)),
            -line.upper if line.joint_type is JointType.PRISMATIC else line.lower,
            -line.lower if line.joint_type is JointType.PRISMATIC else line.upper,
        )
        for line in reversed(lines)
    ]
    return Robot(dh_from_axes("reversed", rev, _random_frame(rng).matrix))


@pytest.mark.slow
@pytest.mark.parametrize("family", six_dof.FAMILIES)
def test_arms_read_from_the_tool_get_the_reversed_closed_form(family: str) -> None:
    # Spherical shoulder instead of a spherical wrist, 4 || 5 || 6 instead of 2 || 3 || 4...
    rng = np.random.default_rng(six_dof.FAMILIES.index(family) + 200)
    found = total = 0
    for _ in range(40):
        robot = _reversed_arm(_random_arm(family, rng), rng)
        q = robot.random_q(25, rng)
        targets = robot.fk(q)
        batch = solve_batch(robot, targets)
        assert batch.method == f"closed-form:{family}-reversed"
        mi, ki = np.nonzero(batch.exists)
        err = pose_error(robot.fk(batch.q[mi, ki]), targets[mi])
        assert max(err.position.max(), err.rotation.max()) <= 1e-9
        gap = _angle_gap(robot, np.asarray(batch.q), q[:, None, :])
        found += int(((gap < 1e-6) & batch.valid).any(axis=1).sum())
        total += len(q)
    assert found / total >= 0.999, f"{total - found} of {total} originals missing"


@pytest.mark.parametrize("name", ARMS)
def test_threaded_and_single_core_batches_are_the_same(
    name: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    """A large batch on numba's threads and on one core (a run's thread, a worker): the
    same bits, and with one thread the threaded kernel is not called."""
    import numba

    from kinsim.ik.closed_form import geometric

    robot = load_robot(name)
    rng = np.random.default_rng(77)
    targets = robot.fk(robot.random_q(500, rng))
    targets[::7] = robot.fk(robot.random_q(1, rng)[0] * np.array([1, 1, 1, 1, 0, 1]))
    ref = robot.random_q(1, rng)[0]
    threads = numba.get_num_threads()
    threaded = solve_batch(robot, targets, q_ref=ref)
    calls: list[int] = []
    kernel = six_dof.solve_targets_parallel
    monkeypatch.setattr(six_dof, "solve_targets_parallel", lambda *a: calls.append(1) or kernel(*a))
    numba.set_num_threads(1)
    try:
        single = solve_batch(robot, targets, q_ref=ref)
    finally:
        numba.set_num_threads(threads)
    assert geometric._threaded(len(targets)) == (threads > 1)
    assert not calls
    np.testing.assert_array_equal(
        np.asarray(single.q).view(np.int64), np.asarray(threaded.q).view(np.int64)
    )
    np.testing.assert_array_equal(single.exists, threaded.exists)


@pytest.mark.parametrize("name", ["puma560", "ur5e", "planar_3r", "panda"])
def test_a_robot_that_has_solved_poses_pickles_and_solves_the_same(name: str) -> None:
    """A robot goes to a process pool or a Ray task after it has been used: its bound
    one-pose solver stays behind and the copy binds its own."""
    robot = load_robot(name)
    rng = np.random.default_rng(91)
    q = robot.random_q(5, rng)
    targets = robot.fk(q)
    before = [robot.ik(t, q_ref=robot.home_config()) for t in targets]
    robot.fk(robot.random_q(5000, rng))  # the compiled FK, too
    copy = pickle.loads(pickle.dumps(robot))
    for t, want in zip(targets, before, strict=True):
        got = copy.ik(t, q_ref=copy.home_config())
        np.testing.assert_array_equal(got.q, want.q)
        assert got.branches == want.branches
        assert len(got.q) > 0
        err = pose_error(copy.fk(got.q), t)
        assert err.position.max() < 1e-9
