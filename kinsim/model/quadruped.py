"""The seed lecture's planar quadruped "doggy", solved in the lecture's steps (vectorised).

**Quadruped** (:class:`Quadruped`). A rigid body with pose ``(x_B, y_B, phi_B)`` carries two
hips (points in the body frame); each leg is a thigh and a shank ending at a fixed foot on
the ground. Steps: (1) the body pose gives the hip points ``A`` (rear leg) and ``C`` (front
leg); (2) from ``A`` and the rear foot: ``theta_1, theta_2``; (3) from ``C`` and the front foot:
``theta_3, theta_4``. ``theta_1``/``theta_3`` (hips) are **relative to the body's x axis** and
``theta_2``/``theta_4`` (knees) **relative to the thigh**: what MuJoCo hinges measure. The
thigh's absolute angle is ``phi_B + theta_1``, the shank's ``phi_B + theta_1 + theta_2``.
Knee branches: ``+`` for a positive knee angle, ``-`` for a negative one.

The quadruped implements :class:`kinsim.model.mechanism.Mechanism`: its configuration
and its commands are the four leg angles, its output the body pose; the forward map from
the leg angles back to the body pose is closed form (see :func:`quadruped_forward`). Its
plane stands vertically in the world: lecture ``(x, y)`` is world ``(x, z)``
(:class:`~kinsim.model.linkage.PlanarLinkage`), the feet :data:`FOOT_HEIGHT` above the floor.

Unreachable targets give masks (``valid``/``reachable`` False, angles 0.0), never an
exception or NaN.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from kinsim.errors import ParameterError
from kinsim.model.bounds import MAX_LENGTH, name_problem
from kinsim.model.linkage import PlanarLinkage
from kinsim.model.mechanism import PathSolutions, Task, planar_coordinates, planar_poses
from kinsim.model.planar import two_link, unit
from kinsim.model.transforms import FloatArray

BRANCHES = ("+/+", "+/-", "-/+", "-/-")
"""Knee-branch labels ``<rear knee>/<front knee>``, ``+`` for a positive knee angle."""
FOOT_HEIGHT = 0.03
"""Height of the feet's pivots above the floor [m] (the pads they sit on)."""


@dataclass(frozen=True)
class Leg:
    """One planar leg: hip on the body, thigh, shank, fixed foot (SI units)."""

    hip: tuple[float, float]
    """Hip point in the body frame [m]."""
    foot: tuple[float, float]
    """Foot point in the world (fixed on the ground) [m]."""
    thigh: float
    """Hip -> knee [m]."""
    shank: float
    """Knee -> foot [m]."""
    knee: str = "+"
    """Knee branch of the home pose: ``"+"`` or ``"-"``."""

    def __post_init__(self) -> None:
        for key in ("thigh", "shank"):
            value = getattr(self, key)
            if not (math.isfinite(value) and 0.0 < value <= MAX_LENGTH):
                raise ParameterError(
                    f"Leg.{key}",
                    f"expected a length > 0 of at most {MAX_LENGTH:g} m, got {value!r}",
                )
        points = (*self.hip, *self.foot)
        if not all(math.isfinite(v) and abs(v) <= MAX_LENGTH for v in points):
            raise ParameterError(
                "Leg.hip, Leg.foot", f"expected finite points within {MAX_LENGTH:g} m"
            )
        if self.knee not in ("+", "-"):
            raise ParameterError("Leg.knee", f"expected '+' or '-', got {self.knee!r}")


@dataclass(frozen=True)
class Quadruped(PlanarLinkage):
    """The lecture's planar quadruped ("doggy"): a body and two legs (SI units)."""

    name: str
    rear: Leg
    """Leg at hip A: angles ``theta_1`` (hip), ``theta_2`` (knee)."""
    front: Leg
    """Leg at hip C: angles ``theta_3`` (hip), ``theta_4`` (knee)."""
    home: tuple[float, float, float]
    """Nominal body pose ``(x_B, y_B, phi_B)`` [m, m, rad]."""
    description: str = ""

    def __post_init__(self) -> None:
        if name_problem(self.name):
            raise ParameterError("Quadruped.name", name_problem(self.name))
        if not all(math.isfinite(v) and abs(v) <= MAX_LENGTH for v in self.home):
            raise ParameterError("Quadruped.home", f"expected a finite pose within {MAX_LENGTH:g}")

    def home_angles(self) -> FloatArray:
        """Relative ``(theta_1, theta_2, theta_3, theta_4)`` [rad] of the home pose.

        Raises:
            ParameterError: the home pose cannot be reached.
        """
        sol = quadruped_ik(self, np.array([self.home]))
        k = sol.branches.index(f"{self.rear.knee}/{self.front.knee}")
        if not sol.valid[0, k]:
            raise ParameterError("Quadruped.home", f"the body pose {self.home} cannot be reached")
        out: FloatArray = sol.angles[0, k].copy()
        return out

    # -- the Mechanism protocol (kinsim.model.mechanism) ------------------------------------

    kind = "quadruped"
    task = Task.PLANAR_POSE
    actuated_names = ("theta_1", "theta_2", "theta_3", "theta_4")
    mobility = 3
    branch_labels = BRANCHES
    plane_height = FOOT_HEIGHT

    def parameter_rows(self) -> list[tuple[str, str, str]]:
        """Each leg's hip, foot and links (mm, its home knee branch), the home body pose."""
        rows = []
        for leg, side in ((self.rear, "rear"), (self.front, "front")):
            hx, hy = (v * 1e3 for v in leg.hip)
            fx, fy = (v * 1e3 for v in leg.foot)
            rows += [
                (f"{side}.hip", f"({hx:g}, {hy:g}) mm", f"{side} hip in the body frame"),
                (f"{side}.foot", f"({fx:g}, {fy:g}) mm", f"{side} foot on the ground"),
                (f"{side}.thigh", f"{leg.thigh * 1e3:g} mm", "hip -> knee"),
                (f"{side}.shank", f"{leg.shank * 1e3:g} mm", f"knee -> foot; knee {leg.knee}"),
            ]
        x, y, phi = self.home
        rows.append(
            ("home", f"({x * 1e3:g}, {y * 1e3:g}) mm, {math.degrees(phi):g} deg", "body x, y, phi")
        )
        return rows

    def solve_path(self, targets: FloatArray, ref: FloatArray) -> PathSolutions:
        """Every knee-branch combination reaching each body pose with the feet fixed."""
        x, y, phi = planar_coordinates(targets)
        sol = quadruped_ik(self, np.stack([x, y, phi], axis=-1))
        return PathSolutions(sol.angles, sol.valid, sol.branches, ordered=True)

    def commands(self, config: FloatArray) -> FloatArray:
        """The leg angles are the commands."""
        return np.asarray(config, dtype=float)

    def output(self, commands: FloatArray) -> FloatArray:
        """Body poses of leg angles ``(T, 4)`` (:func:`quadruped_forward`)."""
        body = quadruped_forward(self, commands)
        return planar_poses(body[:, :2], body[:, 2])

    def singularity(self, config: FloatArray) -> FloatArray:
        """``|sin theta_2 sin theta_4|``: 0 when a leg is straight."""
        q = np.asarray(config, dtype=float)
        return np.abs(np.sin(q[:, 1]) * np.sin(q[:, 3]))


@dataclass(frozen=True)
class QuadrupedSolution:
    """Quadruped IK results for ``M`` body poses and ``K = 4`` knee-branch combinations."""

    angles: FloatArray
    """``(M, 4, 4)`` relative ``(theta_1, theta_2, theta_3, theta_4)`` [rad]; 0.0 where not
    valid."""
    absolute: FloatArray
    """``(M, 4, 4)`` absolute (thigh, shank, thigh, shank) angles [rad] of rear, front."""
    hips: FloatArray
    """``(M, 2, 2)`` hip points A (rear), C (front) in the world [m]."""
    knees: FloatArray
    """``(M, 4, 2, 2)`` knee points of rear, front [m]; 0.0 where not valid."""
    valid: np.ndarray
    """``(M, 4)`` bool: both legs reach their feet in this combination."""
    branches: tuple[str, ...]
    """``"<rear knee>/<front knee>"``: ``"+/+", "+/-", "-/+", "-/-"``."""

    @property
    def reachable(self) -> np.ndarray:
        """``(M,)`` bool: both feet reachable (then every combination is valid)."""
        out: np.ndarray = np.asarray(self.valid.any(axis=1))
        return out


def quadruped_hips(qd: Quadruped, body: ArrayLike) -> FloatArray:
    """Step 1: hip points A, C ``(M, 2, 2)`` [m] of body poses ``(M, 3)`` (x_B, y_B, phi_B)."""
    pose = np.atleast_2d(np.asarray(body, dtype=float))
    if pose.ndim != 2 or pose.shape[1] != 3 or not np.all(np.isfinite(pose)):
        raise ParameterError("body", f"expected finite poses of shape (m, 3), got {pose.shape}")
    c, s = np.cos(pose[:, 2]), np.sin(pose[:, 2])
    out = np.empty((pose.shape[0], 2, 2))
    for i, leg in enumerate((qd.rear, qd.front)):
        hx, hy = leg.hip
        out[:, i, 0] = pose[:, 0] + c * hx - s * hy
        out[:, i, 1] = pose[:, 1] + s * hx + c * hy
    return out


def quadruped_ik(qd: Quadruped, body: ArrayLike) -> QuadrupedSolution:
    """Leg angles for body poses ``(M, 3)`` ``(x_B, y_B, phi_B)`` [m, m, rad], feet fixed."""
    pose = np.atleast_2d(np.asarray(body, dtype=float))
    hips = quadruped_hips(qd, pose)
    m = pose.shape[0]
    per_leg = []
    for i, leg in enumerate((qd.rear, qd.front)):
        rel = np.array(leg.foot) - hips[:, i]
        thigh, knee, ok = two_link(rel[:, 0], rel[:, 1], leg.thigh, leg.shank)
        per_leg.append((thigh, knee, ok))
    angles = np.zeros((m, 4, 4))
    absolute = np.zeros((m, 4, 4))
    knees = np.zeros((m, 4, 2, 2))
    valid = np.zeros((m, 4), dtype=bool)
    for i in range(2):
        for j in range(2):
            k = 2 * i + j
            (th_r, kn_r, ok_r), (th_f, kn_f, ok_f) = per_leg
            absolute[:, k] = np.stack(
                [th_r[:, i], th_r[:, i] + kn_r[:, i], th_f[:, j], th_f[:, j] + kn_f[:, j]], -1
            )
            angles[:, k] = np.stack(
                [th_r[:, i] - pose[:, 2], kn_r[:, i], th_f[:, j] - pose[:, 2], kn_f[:, j]], -1
            )
            knees[:, k, 0] = hips[:, 0] + qd.rear.thigh * unit(th_r[:, i])
            knees[:, k, 1] = hips[:, 1] + qd.front.thigh * unit(th_f[:, j])
            valid[:, k] = ok_r & ok_f
    # Hip angles in (-pi, pi]: they are joint readings, not directions.
    angles[..., [0, 2]] = np.angle(np.exp(1j * angles[..., [0, 2]]))
    angles[~valid] = 0.0
    absolute[~valid] = 0.0
    knees[~valid] = 0.0
    return QuadrupedSolution(
        angles=angles,
        absolute=absolute,
        hips=hips,
        knees=knees,
        valid=valid,
        branches=BRANCHES,
    )


def quadruped_forward(qd: Quadruped, legs: ArrayLike) -> FloatArray:
    """Body poses ``(M, 3)`` ``(x_B, y_B, phi_B)`` of leg angles ``(M, 4)``, feet fixed.

    Each foot is ``p + R(phi) u`` with ``u = hip + thigh e(theta_hip) + shank
    e(theta_hip + theta_knee)`` in the body frame, so ``foot_front - foot_rear =
    R(phi) (u_front - u_rear)`` gives ``phi``, and ``p`` is the mean of the two feet minus
    their body-frame vectors. Four angles fix three coordinates: the leg angles of a body
    pose (:func:`quadruped_ik`) give that pose back to rounding.
    """
    q = np.atleast_2d(np.asarray(legs, dtype=float))
    u = []
    for i, leg in enumerate((qd.rear, qd.front)):
        hip, knee = q[:, 2 * i], q[:, 2 * i + 1]
        u.append(np.array(leg.hip) + leg.thigh * unit(hip) + leg.shank * unit(hip + knee))
    w = u[1] - u[0]
    feet = np.array(qd.front.foot) - np.array(qd.rear.foot)
    phi = np.arctan2(feet[1], feet[0]) - np.arctan2(w[:, 1], w[:, 0])
    phi = np.angle(np.exp(1j * phi))
    c, s = np.cos(phi), np.sin(phi)

    def rotate(v: FloatArray) -> FloatArray:
        return np.stack([c * v[:, 0] - s * v[:, 1], s * v[:, 0] + c * v[:, 1]], axis=-1)

    p = 0.5 * (np.array(qd.rear.foot) - rotate(u[0]) + np.array(qd.front.foot) - rotate(u[1]))
    return np.concatenate([p, phi[:, None]], axis=-1)
