"""Random DH tables for the tests: special geometry (0, 90, 180 deg twists, zero lengths)
mixed with general values, both conventions, revolute and prismatic joints."""

from __future__ import annotations

import math

import numpy as np

from kinsim.model.dh import Convention, DHRow, DHTable, Frame, JointType

DEG = math.pi / 180.0


def random_table(rng: np.random.Generator, name: str = "random") -> DHTable:
    """One random table of 1 to 7 joints, with random base and tool frames half the time."""
    rows = []
    for _ in range(int(rng.integers(1, 8))):
        prismatic = rng.random() < 0.25
        alpha = rng.choice([0.0, 90 * DEG, -90 * DEG, 180 * DEG, rng.uniform(-3, 3)])
        a = rng.choice([0.0, rng.uniform(-1, 1)])
        d = rng.choice([0.0, rng.uniform(-1, 1)])
        theta = rng.choice([0.0, 90 * DEG, rng.uniform(-3, 3)])
        lo, hi = (-0.5, 0.5) if prismatic else (-3.0, 3.0)
        kind = JointType.PRISMATIC if prismatic else JointType.REVOLUTE
        rows.append(DHRow(kind, alpha, a, d, theta, lo, hi))
    frames = [
        Frame.from_xyz_rpy(rng.uniform(-1, 1, 3), rng.uniform(-3, 3, 3))
        if rng.random() < 0.5
        else Frame()
        for _ in range(2)
    ]
    convention = Convention.MODIFIED if rng.random() < 0.5 else Convention.STANDARD
    return DHTable(name, convention, tuple(rows), frames[0], frames[1])


def random_tables(rng: np.random.Generator, count: int) -> list[DHTable]:
    """``count`` random tables named ``random0`` ..."""
    return [random_table(rng, f"random{k}") for k in range(count)]
