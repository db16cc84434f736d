"""The configurations and targets ``kinsim grade`` puts to a user's function, and the
figures it judges them by.

Every case is drawn from one seeded generator, so a grade repeats exactly. References are
independent of the function under test: kinsim's FK of the table and MuJoCo's FK of the
robot's model (the tool site, :func:`kinsim.physics.rig_serial.mujoco_kinematics`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from kinsim.ik.robot import Robot
from kinsim.ik.solve import singular_configurations
from kinsim.model.transforms import (
    FloatArray,
    inverse,
    pose_error,
    rigid_problem,
    rotation_exp,
)
from kinsim.physics.rig_serial import mujoco_kinematics

HINT_TOLERANCE = 1e-6
"""A wrong answer that matches a common mistake this closely is named as that mistake."""
SPECIAL_ANGLES = (0.0, math.pi / 2, -math.pi / 2, math.pi, -math.pi)
"""Joint values where serial arms are singular (aligned or folded links) [rad]."""


def limit_configurations(robot: Robot) -> FloatArray:
    """Each joint at its lower and upper limit (the others mid-range), and all at once."""
    lo, hi = robot.limits[:, 0], robot.limits[:, 1]
    mid = (lo + hi) / 2.0
    rows = [lo, hi]
    for j in range(robot.dof):
        for edge in (lo[j], hi[j]):
            q = mid.copy()
            q[j] = edge
            rows.append(q)
    return np.array(rows)


def special_configurations(robot: Robot, rng: np.random.Generator, count: int = 64) -> FloatArray:
    """Joint values of 0, +-90 and +-180 deg (clipped into the limits; prismatic joints at
    a random stroke), the zero configuration first."""
    values = np.array(SPECIAL_ANGLES)
    q = values[rng.integers(0, len(values), size=(count, robot.dof))]
    q[0] = 0.0
    stroke = robot.random_q(count, rng)
    q = np.where(robot.prismatic, stroke, q)
    return np.clip(q, robot.limits[:, 0], robot.limits[:, 1])


def in_degrees(robot: Robot, q: FloatArray) -> FloatArray:
    """``q`` with its revolute values read as degrees by mistake (multiplied by 180 / pi)."""
    return np.where(robot.prismatic, q, np.degrees(q))


def as_radians(robot: Robot, q: FloatArray) -> FloatArray:
    """``q`` with its revolute values converted from degrees."""
    return np.where(robot.prismatic, q, np.radians(q))


def outside_targets(robot: Robot, rng: np.random.Generator, count: int = 32) -> FloatArray:
    """Poses 1.5 to 3 times the arm's reach from frame 0, random orientations."""
    origin = robot.fk_all(np.zeros(robot.dof))[0, :3, 3]
    direction = rng.normal(size=(count, 3))
    direction /= np.linalg.norm(direction, axis=1, keepdims=True)
    distance = robot.reach * rng.uniform(1.5, 3.0, size=(count, 1))
    out = np.tile(np.eye(4), (count, 1, 1))
    out[:, :3, :3] = rotation_exp(rng.normal(size=(count, 3)))
    out[:, :3, 3] = origin + direction * distance
    return out


def singular_share(robot: Robot, q: FloatArray) -> int:
    """How many of ``q`` are singular (kinsim's scale-aware test)."""
    return int(singular_configurations(robot, q).sum())


def mujoco_poses(robot: Robot, q: FloatArray) -> FloatArray:
    """``(N, 4, 4)`` MuJoCo's tool-site poses at ``q``."""
    if not len(q):
        return np.zeros((0, 4, 4))
    poses, _, _ = mujoco_kinematics(robot, q, np.zeros_like(q))
    return poses[:, -1]


@dataclass(frozen=True)
class Errors:
    """Position [m] and rotation [rad] errors ``(N,)``, NaN where not measured."""

    position: FloatArray
    rotation: FloatArray

    @property
    def worst(self) -> FloatArray:
        """``(N,)`` the larger of the two (NaN where not measured)."""
        return np.fmax(self.position, self.rotation)


def errors(got: FloatArray, want: FloatArray, mask: np.ndarray) -> Errors:
    """Pose errors of ``got`` against ``want`` where ``mask``; NaN elsewhere."""
    pos = np.full(len(mask), np.nan)
    rot = np.full(len(mask), np.nan)
    if mask.any():
        e = pose_error(got[mask], want[mask])
        pos[mask], rot[mask] = e.position, e.rotation
    return Errors(pos, rot)


def rigid(poses: FloatArray, mask: np.ndarray) -> np.ndarray:
    """``(N,)`` bool: a rigid transform (where ``mask``; True elsewhere)."""
    out = np.ones(len(mask), dtype=bool)
    for k in np.flatnonzero(mask):
        out[k] = rigid_problem(poses[k][None]) is None
    return out


def fk_hint(robot: Robot, q: FloatArray, got: FloatArray) -> str:
    """The common FK mistake that ``got`` (4x4) at ``q`` matches, in words, or ``""``."""
    table = robot.table
    guesses: list[tuple[str, Any]] = [
        (
            "it reads the joint values as degrees; kinsim passes radians (and metres)",
            lambda: robot.fk(as_radians(robot, q)),
        ),
        (
            "it leaves out the tool transform ([tool] of the model)",
            lambda: robot.fk(q) @ inverse(table.tool.matrix),
        ),
        (
            "it leaves out the base transform ([base] of the model)",
            lambda: inverse(table.base.matrix) @ robot.fk(q),
        ),
        ("it returns the inverse, tool_T_world", lambda: inverse(robot.fk(q))),
    ]
    right = robot.fk(q)
    for words, guess in guesses:
        pose = guess()
        same = pose_error(pose, right)
        if max(float(same.position), float(same.rotation)) <= HINT_TOLERANCE:
            continue  # not a mistake for this robot (e.g. an identity tool)
        e = pose_error(got, pose)
        if max(float(e.position), float(e.rotation)) <= HINT_TOLERANCE:
            return words
    return ""


def ik_hint(robot: Robot, answer: FloatArray, target: FloatArray) -> str:
    """The common IK mistake that a wrong ``answer`` matches, in words, or ``""``."""
    e = pose_error(robot.fk(as_radians(robot, answer)), target)
    if max(float(e.position), float(e.rotation)) <= HINT_TOLERANCE:
        return "its answers are in degrees; kinsim expects radians (and metres)"
    return ""
