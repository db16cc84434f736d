"""The lecture's assignment, as a student would write it: PUMA 560 forward kinematics from
the lecture's modified-DH table, one link matrix per joint (no kinsim code used)."""

from __future__ import annotations

import math

import numpy as np

# alpha_{i-1} [rad], a_{i-1} [m], d_i [m] of the lecture's PUMA 560.
ALPHA = [0.0, -math.pi / 2, 0.0, -math.pi / 2, math.pi / 2, -math.pi / 2]
A = [0.0, 0.0, 0.43180, 0.02032, 0.0, 0.0]
D = [0.0, 0.0, 0.12446, 0.43180, 0.0, 0.0]


def link(alpha: float, a: float, theta: float, d: float) -> np.ndarray:
    """i-1_T_i of the lecture: Rx(alpha) Dx(a) Rz(theta) Dz(d)."""
    ct, st = math.cos(theta), math.sin(theta)
    ca, sa = math.cos(alpha), math.sin(alpha)
    return np.array(
        [
            [ct, -st, 0.0, a],
            [st * ca, ct * ca, -sa, -sa * d],
            [st * sa, ct * sa, ca, ca * d],
            [0.0, 0.0, 0.0, 1.0],
        ]
    )


def fk(robot: object, q: np.ndarray) -> np.ndarray:
    """0_T_6 of the PUMA 560 at joint angles q [rad]."""
    t = np.eye(4)
    for i in range(6):
        t = t @ link(ALPHA[i], A[i], float(q[i]), D[i])
    return t


def fk_degrees(robot: object, q: np.ndarray) -> np.ndarray:
    """A classic mistake: the angles are taken to be degrees."""
    return fk(robot, np.radians(q))
