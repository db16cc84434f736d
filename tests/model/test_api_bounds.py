"""What the Python calls take: real joint values within the stated bounds, IK targets within
``MAX_POSITION``; a ParameterError naming the argument otherwise, NaN passing through.

Checked against facts made here: the command line's own ``--q`` bound (whatever ``kinsim fk``
accepts, ``robot.fk`` accepts, with the pose it prints), a DH product written out with the
C library's cos and sin (full accuracy up to the bound), and hand-made bad inputs.
"""

from __future__ import annotations

import json
import math
import re
from collections.abc import Callable
from fractions import Fraction
from typing import Any

import numpy as np
import pytest

import kinsim
from kinsim.cli import main
from kinsim.errors import ParameterError, ShapeError, TargetError
from kinsim.model import bounds, fastfk
from kinsim.model.bounds import MAX_JOINT_ANGLE, MAX_JOINT_VALUE, MAX_LENGTH, MAX_POSITION
from kinsim.model.chain import SerialChain
from kinsim.model.dh import Convention, DHRow, DHTable, Frame, JointType

PUMA = kinsim.load_robot("puma560")
STANFORD = kinsim.load_robot("stanford")  # RRPRRR: joint 3 prismatic


def calls(robot: SerialChain) -> dict[str, Callable[[Any], object]]:
    """Every public call that takes joint values ``q``."""
    return {
        "fk": robot.fk,
        "fk_all": robot.fk_all,
        "jacobian": robot.jacobian,
        "fk_jacobian": robot.fk_jacobian,
        "manipulability": robot.manipulability,
        "accelerations": lambda q: robot.accelerations(
            q, np.zeros(np.shape(q)), np.zeros(np.shape(q))
        ),
    }


def hand_fk(robot: SerialChain, q: np.ndarray) -> np.ndarray:
    """``base A1 ... An tool`` of one configuration, each modified-DH link written out with
    ``math.cos`` / ``math.sin`` (the C library, correctly rounded reduction)."""
    table = robot.table.to_modified()
    t = table.base.matrix.copy()
    for row, v in zip(table.rows, q, strict=True):
        theta = row.theta + (0.0 if row.is_prismatic else float(v))
        d = row.d + (float(v) if row.is_prismatic else 0.0)
        ct, st, ca, sa = math.cos(theta), math.sin(theta), math.cos(row.alpha), math.sin(row.alpha)
        link = np.array(
            [
                [ct, -st, 0.0, row.a],
                [st * ca, ct * ca, -sa, -sa * d],
                [st * sa, ct * sa, ca, ca * d],
                [0.0, 0.0, 0.0, 1.0],
            ]
        )
        t = t @ link
    out: np.ndarray = t @ table.tool.matrix
    return out


# --- joint values ------------------------------------------------------------------------


@pytest.mark.parametrize("call", sorted(calls(PUMA)))
@pytest.mark.parametrize("value", [1e20, -1e20, 1e308, -1e308, math.inf, -math.inf, 1e4 + 0.01])
@pytest.mark.parametrize("n", [1, 20, 600])  # Python check; numpy check; compiled kernels
def test_values_beyond_the_bound_are_refused(call: str, value: float, n: int) -> None:
    q = PUMA.random_q(n, np.random.default_rng(1))
    q[n // 2, 4] = value
    with pytest.raises(ParameterError) as err:
        calls(PUMA)[call](q)
    assert err.value.field == "q"
    want = f"expected values within [-10000, 10000] rad (revolute, MAX_JOINT_VALUE), got {value:g}"
    assert str(err.value).startswith(f"q: {want} at q[{n // 2}, 4] (joint5)")


def test_the_message_names_the_element_of_any_batch_shape() -> None:
    q = np.zeros((2, 3, 6))
    q[1, 2, 0] = -2e4
    with pytest.raises(ParameterError, match=r"got -20000 at q\[1, 2, 0\] \(joint1\)"):
        PUMA.fk(q)
    with pytest.raises(ParameterError, match=r"got 1e\+20 at q\[3\] \(joint4\)$"):
        PUMA.fk([0, 0, 0, 1e20, 0, 0])


@pytest.mark.parametrize("n", [1, 20, 600])
def test_the_bound_is_inclusive_for_either_kind_of_joint(n: int) -> None:
    # +-MAX_JOINT_VALUE taken, the next double beyond refused, for a revolute joint (rad)
    # and a prismatic one (m: the Stanford arm's joint 3), each named in its unit.
    for robot, joint, unit in ((PUMA, 0, "rad (revolute"), (STANFORD, 2, "m (prismatic")):
        q = robot.random_q(n, np.random.default_rng(2))
        for sign in (1.0, -1.0):
            q[-1, joint] = sign * MAX_JOINT_VALUE
            for call in calls(robot).values():
                call(q)
            q[-1, joint] = np.nextafter(sign * MAX_JOINT_VALUE, sign * math.inf)
            for call in calls(robot).values():
                with pytest.raises(
                    ParameterError, match=re.escape(f"10000] {unit}, MAX_JOINT_VALUE)")
                ):
                    call(q)


def test_what_the_command_line_accepts_the_api_accepts_with_the_same_pose(
    capsys: pytest.CaptureFixture[str],
) -> None:
    # --q's bound (MAX_JOINT_ANGLE, 720 deg) lies inside the API's: the CLI's extreme
    # values give the same pose either way; beyond --q's bound only the CLI refuses.
    q_deg = [720.0, -720.0, 719.5, 0.0, -300.0, 45.0]
    assert main(["fk", "puma560", "--deg", "--json", "--q", ",".join(map(str, q_deg))]) == 0
    printed = np.array(json.loads(capsys.readouterr().out)["tool"]["matrix"])
    np.testing.assert_allclose(PUMA.fk(np.radians(q_deg)), printed, rtol=0, atol=1e-15)
    assert main(["fk", "puma560", "--q", f"{MAX_JOINT_ANGLE * 1.001},0,0,0,0,0"]) == 2
    assert "expected values within" in capsys.readouterr().err
    PUMA.fk([MAX_JOINT_ANGLE * 1.001, 0, 0, 0, 0, 0])
    assert MAX_JOINT_ANGLE < MAX_JOINT_VALUE
    # 1e20: both refuse.
    assert main(["fk", "puma560", "--q", "1e20,0,0,0,0,0"]) == 2
    capsys.readouterr()
    with pytest.raises(ParameterError):
        PUMA.fk([1e20, 0, 0, 0, 0, 0])


def test_up_to_the_bound_fk_keeps_full_accuracy() -> None:
    # Many turns (a continuous joint's odometer, degrees given for radians) are a use the
    # bound keeps: at |q| up to MAX_JOINT_VALUE FK is the written-out product to 1e-15.
    rng = np.random.default_rng(3)
    q = rng.uniform(-MAX_JOINT_VALUE, MAX_JOINT_VALUE, size=(300, 6))
    q[:6] = np.where(np.eye(6, dtype=bool), MAX_JOINT_VALUE, q[:6])
    got = PUMA.fk(q)
    want = np.stack([hand_fk(PUMA, row) for row in q])
    assert np.abs(got - want).max() <= 1e-15


@pytest.mark.parametrize("n", [1, 20, 600])
def test_nan_passes_and_gives_nan(n: int) -> None:
    # NaN is the missing-value marker: it propagates (the kernels' contract), and does not
    # hide a value beyond the bound elsewhere in the batch (NaN first, then 1e20).
    q = PUMA.random_q(n, np.random.default_rng(4))
    q[0, 0] = math.nan
    pose = PUMA.fk(q)
    assert np.isnan(pose[0, :3]).any()
    assert np.isfinite(pose[1:]).all()
    for call in calls(PUMA).values():
        call(q)
    manip = PUMA.manipulability(q)
    assert np.isnan(manip[0])
    assert np.isfinite(manip[1:]).all()
    q[-1, 3] = 1e20
    for call in calls(PUMA).values():
        with pytest.raises(ParameterError, match="got 1e\\+20"):
            call(q)


@pytest.mark.parametrize(
    ("q", "got"),
    [
        (np.zeros(6) + 1e-3j, "got complex128 (complex numbers)"),
        ([0, 0, 0, 0, 0, 1j], "got complex128 (complex numbers)"),
        (np.zeros(6, dtype=np.complex64), "got complex64 (complex numbers)"),
        ([0.0, 0.0, None, 0.0, 0.0, 0.0], "got None at q[2]"),
        ([[0.0] * 6, [0.0] * 5 + [None]], "got None at q[1, 5]"),
        ([0, 0, 0, 0, 0, "1.5"], "got text"),
        ([0.0, 0.0, 0.0, 0.0, 0.0, object()], "got <object object at"),
        ([True] * 6, "got bool"),
    ],
)
def test_joint_values_must_be_real_numbers(q: Any, got: str) -> None:
    for name, call in calls(PUMA).items():
        with pytest.raises(ParameterError) as err:
            call(q)
        assert err.value.field == "q", name
        assert str(err.value).startswith(f"q: expected real joint values [rad, m], {got}"), name


def test_accelerations_name_the_argument_that_is_not_real() -> None:
    q = np.zeros(6)
    with pytest.raises(ParameterError, match=r"^qd: expected real joint rates"):
        PUMA.accelerations(q, q + 1j, q)
    with pytest.raises(ParameterError, match=r"^qdd: expected real joint accelerations.*None"):
        PUMA.accelerations(q, q, [None] * 6)


def test_ragged_input_is_one_error() -> None:
    with pytest.raises(ParameterError, match=r"^q: expected an array of joint values"):
        PUMA.fk([[0.0] * 6, [0.0] * 5])


def test_real_numbers_of_any_kind_are_taken() -> None:
    want = PUMA.fk(np.array([0.5, -0.25, 0.0, 1.0, 2.0, -1.0]))
    for q in (
        [Fraction(1, 2), -0.25, 0, 1, np.float32(2.0), np.int8(-1)],
        np.array([0.5, -0.25, 0.0, 1.0, 2.0, -1.0], dtype=np.float32),
        np.array([0.5, -0.25, 0.0, 1.0, 2.0, -1.0], dtype=object),
    ):
        np.testing.assert_array_equal(PUMA.fk(q), want)
    np.testing.assert_array_equal(PUMA.fk(np.array([1, 0, 0, 0, 0, 0])), PUMA.fk([1.0] + [0.0] * 5))
    # The shape error stays a ShapeError, and an empty batch is still an empty answer.
    with pytest.raises(ShapeError):
        PUMA.fk(np.zeros(5))
    assert PUMA.fk(np.zeros((0, 6))).shape == (0, 4, 4)


def test_within_limits_still_answers_for_any_value() -> None:
    # A check, not a computation: a wild value is simply not within the limits.
    assert not PUMA.within_limits([1e20, 0, 0, 0, 0, 0])


def test_large_batches_pay_only_a_minimum_and_a_maximum() -> None:
    # The bound check's cost is two reductions of the batch; its result is the kernel's.
    if fastfk.kernels() is None:
        pytest.skip("numba is not installed")
    q = PUMA.random_q(5000, np.random.default_rng(5))
    assert PUMA.fk(q).tobytes() == PUMA._fk_rows(q).tobytes()


# --- IK targets and references ------------------------------------------------------------


def target_at(x: float) -> np.ndarray:
    t = PUMA.fk(np.array([0.1, -0.4, 0.3, 0.2, 0.5, 0.1]))
    t[0, 3] = x
    return t


@pytest.mark.parametrize("value", [1e20, -1e20, 1e308, MAX_POSITION * 1.0001])
def test_targets_beyond_max_position_are_refused(value: float) -> None:
    want = (
        "expected positions within [-100000, 100000] m (MAX_POSITION), "
        f"got {value:g} in entry [0, 3]"
    )
    with pytest.raises(ParameterError) as err:
        PUMA.ik(target_at(value))
    assert str(err.value) == f"target: {want}"
    for robot in (PUMA, kinsim.load_robot("planar_3r"), kinsim.load_robot("panda")):
        good = robot.fk(np.zeros(robot.dof))
        bad = good.copy()
        bad[1, 3] = value
        with pytest.raises(ParameterError, match=r"^targets\[2\]: .* in entry \[1, 3\]$"):
            robot.ik_batch(np.stack([good, good, bad]))


def test_a_far_target_within_the_bound_is_unreachable_not_an_error() -> None:
    far = target_at(MAX_POSITION)
    sol = PUMA.ik(far)
    assert not sol.reachable
    assert sol.reason.startswith("outside the workspace")
    assert not PUMA.ik_batch(far[None]).reachable[0]


def test_max_position_lies_beyond_any_accepted_model() -> None:
    # The largest model the bounds admit: MAX_JOINTS rows, every offset and stroke at
    # MAX_LENGTH, base and tool at MAX_LENGTH on each axis. Its farthest point (its reach)
    # and three times it (grade's outside targets) lie within MAX_POSITION.
    corner = Frame.from_xyz_rpy(np.full(3, MAX_LENGTH), np.zeros(3))
    rows = tuple(
        DHRow(
            joint_type=JointType.PRISMATIC if k % 2 else JointType.REVOLUTE,
            alpha=math.pi / 2,
            a=MAX_LENGTH,
            d=MAX_LENGTH,
            theta=0.0,
            lower=-MAX_LENGTH if k % 2 else -math.pi,
            upper=MAX_LENGTH if k % 2 else math.pi,
        )
        for k in range(bounds.MAX_JOINTS)
    )
    big = kinsim.Robot(DHTable("big", Convention.MODIFIED, rows, base=corner, tool=corner))
    assert 3.0 * big.reach < MAX_POSITION
    poses = big.fk(big.random_q(2000, np.random.default_rng(6)))
    assert np.abs(poses[:, :3, 3]).max() < big.reach
    # Its own poses are IK targets IK takes (unreachable or not, no error).
    from kinsim.ik.solve import _positions_within

    _positions_within(poses, "targets")


@pytest.mark.parametrize(
    ("target", "got"),
    [
        (target_at(0.4) + 0j, "got complex128 (complex numbers)"),
        ([[1.0, 0.0, 0.0, None]] + np.eye(4)[1:].tolist(), "got None at target[0, 3]"),
        (np.eye(4).astype(bool), "got bool"),
    ],
)
def test_targets_must_be_real_numbers(target: Any, got: str) -> None:
    with pytest.raises(
        ParameterError, match="^" + re.escape(f"target: expected real pose entries, {got}")
    ):
        PUMA.ik(target)
    batch = np.asarray(target)[None]
    with pytest.raises(ParameterError, match=r"^targets: expected real pose entries"):
        PUMA.ik_batch(batch)


def test_nan_and_inf_targets_keep_their_error() -> None:
    # The rigid-transform check's TargetError (tests/ik): not turned into a bound error.
    for value in (math.nan, math.inf, -math.inf):
        with pytest.raises(TargetError, match="finite"):
            PUMA.ik(target_at(value))
        with pytest.raises(TargetError, match=r"targets\[0\]: expected finite"):
            PUMA.ik_batch(target_at(value)[None])


def test_references_are_checked_as_joint_values() -> None:
    t = target_at(0.4)
    with pytest.raises(
        ParameterError, match=r"^q_ref: expected values within .* got 1e\+20 at q_ref\[1\]"
    ):
        PUMA.ik(t, q_ref=[0, 1e20, 0, 0, 0, 0])
    with pytest.raises(ParameterError, match=r"^q_ref: .* at q_ref\[1, 0\]"):
        PUMA.ik_batch(np.stack([t, t]), q_ref=[[0.0] * 6, [-1e20] + [0.0] * 5])
    with pytest.raises(ParameterError, match=r"^q_ref: expected real joint values .* complex128"):
        PUMA.ik(t, q_ref=np.zeros(6) + 1j)
    with pytest.raises(ParameterError, match=r"^q_ref: .* got None at q_ref\[3\]"):
        PUMA.ik_batch(t[None], q_ref=[0, 0, 0, None, 0, 0])
    with pytest.raises(TargetError, match="q_ref: expected finite"):
        PUMA.ik(t, q_ref=[math.nan] * 6)
    # Degrees given for radians are a reference IK takes (tests/ik/test_wild_reference.py).
    assert PUMA.ik(t, q_ref=np.degrees([0.1, -0.4, 0.3, 0.2, 0.5, 0.1])).reachable


def test_a_user_ik_answer_beyond_the_bound_is_garbage_not_an_error() -> None:
    # A user's IK function answering 1e20 rad (or degrees of many turns) is graded as
    # garbage; its answers are never handed to FK, which would refuse them.
    from kinsim.ik.user_solvers.sandbox import Outcome
    from kinsim.ik.user_solvers.user import ik_answers

    good = np.array([0.1, -0.2, 0.3, 0.0, MAX_JOINT_VALUE, -MAX_JOINT_VALUE])
    outcomes = [
        Outcome("ok", good),
        Outcome("ok", np.array([0.0, 0.0, -1e20, 0.0, 0.0, 0.0])),
        Outcome("ok", np.full(6, np.nextafter(MAX_JOINT_VALUE, math.inf))),
        Outcome("none"),
    ]
    a = ik_answers(outcomes, 6)
    assert a.status == ("ok", "garbage", "garbage", "none")
    assert a.detail[1] == "returned -1e+20, beyond +-10000 (MAX_JOINT_VALUE)"
    np.testing.assert_array_equal(a.q[0], good)
    assert not a.q[1:].any()
    PUMA.fk(a.q)
