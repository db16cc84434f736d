"""The lecture's assignment: the PUMA 560's end-effector pose at a test configuration.

kinsim's FK of its built-in ``puma560`` is compared with the lecture's own recipe, written
out here from the seed lecture alone: its modified-DH table (a2 = 0.43180, a3 = 0.02032,
d3 = 0.12446, d4 = 0.43180 m) and its link matrix ``Rx(alpha) Dx(a) Rz(theta) Dz(d)``.

Run: ``python examples/puma_fk.py`` (exit 0 when both agree to 1e-12 m / rad).
"""

from __future__ import annotations

import math
import sys

import numpy as np

import kinsim

# The lecture's PUMA 560 table, row i: alpha_{i-1} [deg], a_{i-1} [m], d_i [m].
LECTURE = [
    (0.0, 0.0, 0.0),
    (-90.0, 0.0, 0.0),
    (0.0, 0.43180, 0.12446),
    (-90.0, 0.02032, 0.43180),
    (90.0, 0.0, 0.0),
    (-90.0, 0.0, 0.0),
]
# The lecture's joint limits [deg].
LIMITS = [(-170, 170), (-225, 45), (-250, 75), (-135, 135), (-100, 100), (-180, 180)]
Q_DEG = [0.0, 30.0, -90.0, 0.0, 45.0, 0.0]  # the test configuration


def link(alpha: float, a: float, theta: float, d: float) -> np.ndarray:
    """i-1_T_i as the lecture writes it out (angles in rad)."""
    ct, st, ca, sa = math.cos(theta), math.sin(theta), math.cos(alpha), math.sin(alpha)
    return np.array(
        [
            [ct, -st, 0.0, a],
            [st * ca, ct * ca, -sa, -sa * d],
            [st * sa, ct * sa, ca, ca * d],
            [0.0, 0.0, 0.0, 1.0],
        ]
    )


def main() -> int:
    robot = kinsim.load_robot("puma560")
    q = np.radians(Q_DEG)
    by_hand = np.eye(4)
    for (alpha, a, d), theta in zip(LECTURE, q, strict=True):
        by_hand = by_hand @ link(math.radians(alpha), a, theta, d)
    T = robot.fk(q)  # world_T_tool; the built-in PUMA has no base or tool transform
    err = float(np.abs(T - by_hand).max())
    limits_ok = np.allclose(np.degrees(robot.limits), LIMITS)
    print(f"q = {Q_DEG} deg")
    print("kinsim fk position [m]: " + " ".join(f"{v:.9f}" for v in T[:3, 3]))
    print("lecture   position [m]: " + " ".join(f"{v:.9f}" for v in by_hand[:3, 3]))
    print(f"largest difference of the 4x4 matrices: {err:.1e}")
    print(f"joint limits as the lecture's: {limits_ok}")
    ok = err < 1e-12 and limits_ok
    print("PUMA FK matches the lecture" if ok else "PUMA FK DIFFERS from the lecture")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
