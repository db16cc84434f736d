"""Command-line values: numbers, joint vectors, and printing poses."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from kinsim.errors import UsageError
from kinsim.model.bounds import MAX_JOINT_ANGLE, MAX_LENGTH
from kinsim.model.transforms import matrix_to_quat, matrix_to_rpy


def parse_numbers(text: str, what: str, count: int | None = None) -> list[float]:
    """Parse ``"1,2,3"`` into floats, naming the option in any error."""
    fields = text.replace(" ", "").split(",")
    for i, field in enumerate(fields):
        if field == "":
            raise UsageError(f"{what}: value {i + 1} of {len(fields)} is empty, in {text!r}")
    try:
        values = [float(v) for v in fields]
    except ValueError:
        raise UsageError(f"{what}: expected comma-separated numbers, got {text!r}") from None
    if not all(math.isfinite(v) for v in values):
        raise UsageError(f"{what}: expected finite numbers, got {text!r}")
    if count is not None and len(values) != count:
        raise UsageError(f"{what}: expected {count} comma-separated numbers, got {len(values)}")
    return values


def within(what: str, values: Any, bound: float, unit: str) -> None:
    """Refuse values whose magnitude exceeds ``bound`` (SI), naming the option."""
    big = [float(v) for v in np.ravel(values) if abs(v) > bound]
    if big:
        raise UsageError(
            f"{what}: expected values within [-{bound:.6g}, {bound:.6g}] {unit}, got {big[0]:g}"
        )


def fmt(v: float, digits: int = 9) -> str:
    """A number at fixed precision, never printed as -0."""
    # Rounding then adding 0.0 turns -0.0 into 0.0: "-0.000000000" would read as a sign.
    return f"{round(float(v), digits) + 0.0: .{digits}f}"


def fmt_matrix(m: np.ndarray) -> str:
    """A matrix, one bracketed row per line."""
    return "\n".join("  [" + "  ".join(fmt(v) for v in row) + "]" for row in m)


def pose_dict(t: np.ndarray, deg: bool) -> dict[str, Any]:
    """A 4x4 pose as matrix, position, roll-pitch-yaw and quaternion (JSON-ready)."""
    rpy = matrix_to_rpy(t[:3, :3])
    return {
        "matrix": t.tolist(),
        "position": t[:3, 3].tolist(),
        "rpy": (np.degrees(rpy) if deg else rpy).tolist(),
        "rpy_unit": "deg" if deg else "rad",
        "position_unit": "m",
        "quat_wxyz": matrix_to_quat(t[:3, :3]).tolist(),
    }


def print_pose(label: str, pose: dict[str, Any]) -> None:
    """Print a :func:`pose_dict` under a label."""
    unit = pose["rpy_unit"]
    print(f"{label}:")
    print(fmt_matrix(np.asarray(pose["matrix"])))
    print("  position [m]      : " + "  ".join(fmt(v) for v in pose["position"]))
    print(f"  roll-pitch-yaw [{unit}]: " + "  ".join(fmt(v, 6) for v in pose["rpy"]))
    print("  quaternion (wxyz) : " + "  ".join(fmt(v) for v in pose["quat_wxyz"]))


def shown_joints(robot: Any, q: np.ndarray, deg: bool) -> np.ndarray:
    """Joint values as shown: revolute ones in degrees with ``--deg``, prismatic in m."""
    return np.where(robot.prismatic, q, np.degrees(q)) if deg else q


def joint_units(robot: Any, deg: bool) -> list[str]:
    """The unit of each joint value as shown (``rad``/``deg`` revolute, ``m`` prismatic)."""
    angle = "deg" if deg else "rad"
    return ["m" if p else angle for p in robot.prismatic]


def joint_values(robot: Any, text: str, deg: bool, what: str = "--q") -> np.ndarray:
    """Joint vector from the command line; ``deg`` converts revolute joints only."""
    q = np.array(parse_numbers(text, what, robot.dof))
    if deg:
        q = np.where(robot.prismatic, q, np.radians(q))
    within(what, q[robot.prismatic], MAX_LENGTH, "m (prismatic)")
    within(what, q[~robot.prismatic], MAX_JOINT_ANGLE, "rad (revolute)")
    return q
