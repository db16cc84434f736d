"""Each sample's branch label (kinsim.workspace.branches) is the column where the closed
form finds that very configuration again: IK of the sample's FK pose, over random
configurations of the built-ins and of random tables of each family's shape."""

from __future__ import annotations

import math

import numpy as np
import pytest

import kinsim
from kinsim.ik.closed import closed_form
from kinsim.ik.robot import Robot
from kinsim.model.dh import Convention, DHRow, DHTable, Frame, JointType
from kinsim.workspace.branches import classifier


def found_in_column(robot: Robot, q: np.ndarray) -> np.ndarray:
    """``(N, K)`` bool: column k of IK(FK(q)) is q (revolute angles modulo 2 pi)."""
    b = robot.ik_batch(robot.fk(q))
    gap = b.q - q[:, None, :]
    gap = np.where(robot.prismatic, gap, (gap + np.pi) % (2 * np.pi) - np.pi)
    return b.exists & (np.abs(gap).max(axis=-1) < 1e-6)


def well_conditioned(robot: Robot, q: np.ndarray) -> np.ndarray:
    """Configurations away from singularities (where branches meet and IK is only
    accurate to the square root of rounding): smallest to largest singular value of the
    scale-free Jacobian above 1e-3."""
    jac = robot.jacobian(q)
    jac[:, :3] /= robot.reach
    sigma = np.linalg.svd(jac, compute_uv=False)
    out: np.ndarray = sigma[:, -1] > 1e-3 * sigma[:, 0]
    return out


def check(robot: Robot, n: int, seed: int) -> None:
    c = classifier(robot)
    assert c is not None
    assert c.labels == closed_form(robot).branches  # type: ignore[union-attr]
    q = robot.random_q(n, np.random.default_rng(seed))
    q = q[well_conditioned(robot, q)]
    n = len(q)
    assert n > 100
    k = c.classify(q)
    found = found_in_column(robot, q)
    assert found[np.arange(n), k].all(), robot.name


@pytest.mark.parametrize("name", ["planar_3r", "planar_rpr", "puma560", "stanford", "ur5e"])
def test_builtin_samples_are_in_their_column(name: str) -> None:
    check(kinsim.load_robot(name), 4000, 1)


def test_numeric_arms_have_no_classifier() -> None:
    assert classifier(kinsim.load_robot("panda")) is None


def frame(rng: np.random.Generator) -> Frame:
    return Frame.from_xyz_rpy(rng.uniform(-0.5, 0.5, 3), rng.uniform(-np.pi, np.pi, 3))


def rows(
    spec: list[tuple[str, float, float, float, float]], rng: np.random.Generator
) -> tuple[DHRow, ...]:
    out = []
    for kind, alpha, a, d, theta in spec:
        prismatic = kind == "P"
        out.append(
            DHRow(
                joint_type=JointType.PRISMATIC if prismatic else JointType.REVOLUTE,
                alpha=alpha,
                a=a,
                d=d,
                theta=theta,
                lower=-1.0 if prismatic else -np.pi,
                upper=1.0 if prismatic else np.pi,
            )
        )
    return tuple(out)


def u(rng: np.random.Generator, lo: float = -0.6, hi: float = 0.6) -> float:
    return float(rng.uniform(lo, hi))


def signed(rng: np.random.Generator) -> float:
    return float(rng.choice([-1.0, 1.0])) * u(rng, 0.1, 0.6)


@pytest.mark.parametrize("seed", range(12))
def test_random_puma_like_arms(seed: int) -> None:
    rng = np.random.default_rng(700 + seed)
    r90 = math.pi / 2
    spec = [
        ("R", u(rng, -np.pi, np.pi), u(rng), u(rng), u(rng, -np.pi, np.pi)),
        ("R", -r90, 0.0, u(rng), u(rng, -np.pi, np.pi)),
        ("R", 0.0, signed(rng), u(rng), u(rng, -np.pi, np.pi)),
        ("R", -r90, u(rng), u(rng), u(rng, -np.pi, np.pi)),
        ("R", float(rng.choice([r90, -r90])), 0.0, 0.0, u(rng, -np.pi, np.pi)),
        ("R", float(rng.choice([r90, -r90])), 0.0, u(rng), u(rng, -np.pi, np.pi)),
    ]
    table = DHTable("puma_like", Convention.MODIFIED, rows(spec, rng), frame(rng), frame(rng))
    robot = Robot(table)
    assert closed_form(robot).method == "closed-form:spherical_wrist_parallel"  # type: ignore[union-attr]
    check(robot, 1500, seed)


@pytest.mark.parametrize("seed", range(12))
def test_random_stanford_like_arms(seed: int) -> None:
    rng = np.random.default_rng(800 + seed)
    r90 = math.pi / 2
    spec = [
        ("R", u(rng, -np.pi, np.pi), u(rng), u(rng), u(rng, -np.pi, np.pi)),
        ("R", -r90, 0.0, signed(rng), u(rng, -np.pi, np.pi)),
        ("P", r90, 0.0, u(rng), u(rng, -np.pi, np.pi)),
        ("R", 0.0, 0.0, u(rng), u(rng, -np.pi, np.pi)),
        ("R", float(rng.choice([r90, -r90])), 0.0, 0.0, u(rng, -np.pi, np.pi)),
        ("R", float(rng.choice([r90, -r90])), 0.0, u(rng), u(rng, -np.pi, np.pi)),
    ]
    table = DHTable("stanford_like", Convention.MODIFIED, rows(spec, rng), frame(rng), frame(rng))
    robot = Robot(table)
    assert closed_form(robot).method == "closed-form:spherical_wrist_prismatic"  # type: ignore[union-attr]
    check(robot, 1500, seed)


@pytest.mark.parametrize("seed", range(12))
def test_random_planar_3r_arms(seed: int) -> None:
    rng = np.random.default_rng(900 + seed)
    spec = [
        ("R", float(rng.choice([0.0, np.pi, u(rng, -np.pi, np.pi)])), u(rng), u(rng), u(rng)),
        ("R", 0.0, signed(rng), u(rng), u(rng, -np.pi, np.pi)),
        ("R", 0.0, signed(rng), u(rng), u(rng, -np.pi, np.pi)),
    ]
    table = DHTable("planar_like", Convention.MODIFIED, rows(spec, rng), frame(rng), frame(rng))
    robot = Robot(table)
    assert closed_form(robot).method == "closed-form:planar_3r"  # type: ignore[union-attr]
    check(robot, 1500, seed)


@pytest.mark.parametrize("seed", range(8))
def test_random_planar_rpr_arms(seed: int) -> None:
    rng = np.random.default_rng(1000 + seed)
    r90 = math.pi / 2
    spec = [
        ("R", 0.0, u(rng), u(rng), u(rng, -np.pi, np.pi)),
        # The slide's constant theta must keep joint 3 parallel to joint 1: 0 or pi.
        ("P", r90, 0.0, u(rng), float(rng.choice([0.0, np.pi]))),
        ("R", -r90, 0.0, 0.0, u(rng, -np.pi, np.pi)),
    ]
    table = DHTable("rpr_like", Convention.MODIFIED, rows(spec, rng), frame(rng), frame(rng))
    robot = Robot(table)
    assert closed_form(robot).method == "closed-form:planar_rpr"  # type: ignore[union-attr]
    check(robot, 1500, seed)
