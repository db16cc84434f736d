"""Hand-built perturbed tables: the truth the calibration tests measure, built with
dataclasses.replace on the DH rows (not with kinsim.calibration's own parameterisation)."""

from __future__ import annotations

import dataclasses

import numpy as np

from kinsim.ik.robot import Robot
from kinsim.model.dh import DHTable, Frame


def perturbed(table: DHTable, rng: np.random.Generator, length: float, angle: float) -> DHTable:
    """Every row's alpha, a, theta, d and the base and tool frames with normal errors."""
    rows = tuple(
        dataclasses.replace(
            r,
            alpha=r.alpha + rng.normal(0, angle),
            a=r.a + rng.normal(0, length),
            theta=r.theta + rng.normal(0, angle),
            d=r.d + rng.normal(0, length),
        )
        for r in table.rows
    )

    def frame(f: Frame) -> Frame:
        xyz = np.array(f.translation) + rng.normal(0, length, 3)
        rpy = np.array(f.rpy) + rng.normal(0, angle, 3)
        return Frame.from_xyz_rpy(xyz, rpy)

    return dataclasses.replace(
        table, name="truth", rows=rows, base=frame(table.base), tool=frame(table.tool)
    )


def tool_points(table: DHTable, q: np.ndarray) -> np.ndarray:
    """``(N, 3)`` the tool positions of ``table`` by kinsim's own FK (SerialChain)."""
    return Robot(table).fk(q)[:, :3, 3]
