"""IK targets must be rigid transforms; unreachable answers say why; the singular flag
holds at the exact singularities of every built-in robot (and not at random poses).

The singular configurations are built from each arm's geometry (a stretched or folded
elbow, a wrist with two axes aligned, a wrist centre on the first axis) or, where the
geometry gives a one-parameter family (the UR5e's shoulder, the Panda), found by
minimising the Jacobian's smallest singular value along one joint; every one is first
confirmed singular from the Jacobian alone, independently of IK.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from kinsim.errors import TargetError
from kinsim.ik.robot import load_robot

PI = math.pi


def _condition(robot_name: str, q: list[float]) -> float:
    robot = load_robot(robot_name)
    jac = robot.jacobian(np.asarray(q, dtype=float))
    jac[:3] /= robot.reach
    sigma = np.linalg.svd(jac, compute_uv=False)
    return float(sigma[-1] / sigma[0])


def _along(robot_name: str, q: list[float], joint: int, lo: float, hi: float) -> list[float]:
    """``q`` with joint ``joint`` moved to the minimum of the condition in [lo, hi]."""

    def f(x: float) -> float:
        return _condition(robot_name, [*q[:joint], x, *q[joint + 1 :]])

    a, b = lo, hi
    for _ in range(200):
        m1, m2 = a + (b - a) * 0.382, a + (b - a) * 0.618
        a, b = (a, m2) if f(m1) < f(m2) else (m1, b)
    return [*q[:joint], 0.5 * (a + b), *q[joint + 1 :]]


def _puma_elbow() -> list[float]:
    r = load_robot("puma560").table.to_modified().rows
    return [0.3, -0.5, -math.atan2(r[3].d, r[3].a), 0.2, 0.7, 0.1]


def _puma_shoulder() -> list[float]:
    r = load_robot("puma560").table.to_modified().rows
    a2, a3, d4 = r[2].a, r[3].a, r[3].d
    # Wrist centre on the first axis' offset cylinder: (a2 + a3) cos t2 - d4 sin t2 = 0.
    return [0.3, math.atan2(a2 + a3, d4) - PI, 0.0, 0.2, 0.7, 0.1]


SINGULAR = {
    "planar_3r stretched": ("planar_3r", lambda: [0.3, 0.0, 0.4]),
    "puma560 wrist": ("puma560", lambda: [0.3, -0.5, 0.4, 0.2, 0.0, 0.1]),
    "puma560 elbow": ("puma560", _puma_elbow),
    "puma560 shoulder": ("puma560", _puma_shoulder),
    "stanford wrist": ("stanford", lambda: [0.3, 0.6, 0.5, 0.2, 0.0, 0.1]),
    "stanford shoulder": ("stanford", lambda: [0.3, 0.0, 0.5, 0.2, 0.6, 0.1]),
    "ur5e elbow": ("ur5e", lambda: [0.3, -1.0, 0.0, 0.5, 0.7, 0.1]),
    "ur5e wrist": ("ur5e", lambda: [0.3, -1.0, 1.2, 0.5, 0.0, 0.1]),
    "ur5e shoulder": ("ur5e", lambda: _along("ur5e", [0.3, 0.9, 1.0, 0.5, 0.7, 0.1], 1, 0.8, 1.2)),
    "panda aligned": (
        "panda",
        lambda: _along("panda", [0.2, 0.0, 0.1, -0.25, PI / 2, PI, 0.3], 3, -0.4, -0.07),
    ),
}


@pytest.mark.slow
@pytest.mark.parametrize("case", sorted(SINGULAR))
def test_ik_flags_the_exact_singularities(case: str) -> None:
    name, make = SINGULAR[case]
    q = make()
    robot = load_robot(name)
    assert robot.within_limits(np.asarray(q)), q
    assert _condition(name, q) < 1e-12, "the construction is not singular"
    sol = robot.ik(robot.fk(np.asarray(q)))
    assert sol.reachable
    assert sol.singular, f"{case}: {sol.method} did not flag the singular pose"


@pytest.mark.parametrize(
    "name", ["planar_3r", "planar_rpr", "puma560", "stanford", "ur5e", "panda"]
)
def test_random_poses_are_rarely_singular(name: str) -> None:
    robot = load_robot(name)
    q = robot.random_q(60 if name in ("ur5e", "panda") else 400, np.random.default_rng(5))
    flagged = [robot.ik(t).singular for t in robot.fk(q)]
    assert np.mean(flagged) <= 0.02


@pytest.mark.slow
def test_planar_rpr_has_no_singularity_within_its_stroke() -> None:
    # Its only singular configuration is d = 0 (the wrist on joint 1), below the stroke.
    robot = load_robot("planar_rpr")
    lo, hi = robot.limits[1]
    worst = min(
        _condition("planar_rpr", [t1, d, t3])
        for t1 in (-2.0, 0.0, 1.0)
        for d in np.linspace(lo, hi, 25)
        for t3 in (-1.0, 0.0, 2.0)
    )
    assert worst > 0.05


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (
            lambda t: t.__setitem__((3, 3), 2.0),
            "target: expected the bottom row exactly [0, 0, 0, 1]",
        ),
        (lambda t: t.__setitem__((3, 0), 1e-12), "bottom row"),
        (lambda t: t.__setitem__((0, 1), 0.01), "orthonormal rotation"),
        (lambda t: t.__setitem__((slice(0, 3), 0), -t[:3, 0]), "reflection"),
        (lambda t: t.__setitem__((0, 3), math.nan), "finite"),
        (lambda t: t.__setitem__((1, 1), math.inf), "finite"),
    ],
)
def test_targets_must_be_rigid_transforms(change: object, message: str) -> None:
    robot = load_robot("puma560")
    target = robot.fk(np.array([0.1, -0.4, 0.3, 0.2, 0.5, 0.1]))
    change(target)  # type: ignore[operator]
    with pytest.raises(TargetError, match=message.replace("[", r"\[").replace("]", r"\]")):
        robot.ik(target)
    with pytest.raises(TargetError, match=r"targets\[1\]"):
        robot.ik_batch(np.stack([robot.fk(np.zeros(6)), target]))


def test_unreachable_answers_say_why() -> None:
    puma = load_robot("puma560")
    far = np.eye(4)
    far[:3, 3] = [2.5, 0.0, 0.0]
    sol = puma.ik(far)
    assert not sol.reachable
    assert sol.reason.startswith("outside the workspace: 2.5 m from frame 0")
    inside = puma.fk(np.array([0.1, -0.4, 0.3, 0.2, 0.5, 0.1]))
    assert puma.ik(inside).reason == ""
    # Within reach, but only beyond a joint limit: the limits are to blame.
    planar = load_robot("planar_rpr")
    q = np.array([0.3, 0.5, 0.2])
    target = planar.fk(q)
    from dataclasses import replace

    from kinsim.ik.robot import Robot

    tight = Robot(
        replace(
            planar.table,
            rows=tuple(
                replace(r, lower=-0.1, upper=0.1) if i == 0 else r
                for i, r in enumerate(planar.table.rows)
            ),
        )
    )
    sol = tight.ik(target)
    assert not sol.reachable
    assert sol.reason.startswith("outside the joint limits")
