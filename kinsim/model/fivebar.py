"""The seed lecture's five-bar linkage, solved in the lecture's steps (vectorised).

**Five-bar** (:class:`FiveBar`). Base points ``O = (0, 0)`` and ``D = (d, 0)``. The left crank
``l1`` turns about ``O`` to ``B``; the left coupler is one rigid bar through ``B`` carrying the
joint ``A`` at ``l5`` and the end point ``E`` at ``l2`` along the same line; the right crank
``l3`` turns about ``D`` to ``C``; the right coupler ``l4`` joins ``C`` to ``A``:

    x_A = l1 cos t1 + l5 cos t2 = d + l3 cos t3 + l4 cos t4
    y_A = l1 sin t1 + l5 sin t2 =     l3 sin t3 + l4 sin t4
    x_e = l1 cos t1 + l2 cos t2,   y_e = l1 sin t1 + l2 sin t2

``t1 .. t4`` are **absolute** angles of the links from the x axis; ``t1`` and ``t3`` are
actuated. The joint angles a hinge measures are ``t1`` (at O), ``t2 - t1`` (at B),
``t3`` (at D), ``t4 - t3`` (at C) and ``t4 - t2`` (passive, at A): see
:func:`fivebar_joint_angles`.

IK from the end point (the lecture's three steps): (1) ``t1, t2`` from ``(x_e, y_e)`` as a
two-link arm ``l1, l2``; (2) ``A`` from ``t1, t2``; (3) ``t3, t4`` from ``A`` as a two-link
arm ``l3, l4`` based at ``D``. Each of steps 1 and 3 has two branches: four working modes,
labelled ``"<left>/<right>"`` with ``+`` when the elbow angle (``t2 - t1`` resp.
``t4 - t3``) is positive. The forward problem from ``(t1, t3)`` intersects the circles about
``B`` (radius ``l5``) and ``C`` (radius ``l4``): two assembly modes, ``+`` when ``A`` lies to
the left of ``B -> C``.

The five-bar implements :class:`kinsim.model.mechanism.Mechanism`: its configuration is
the four absolute angles, its commands the cranks ``(t1, t3)``, its output the end point
``E`` (in the lecture's x-y plane, world x-z, the pivots :data:`PIVOT_HEIGHT` above the
floor: :class:`~kinsim.model.linkage.PlanarLinkage`), the forward map the assembly of
:func:`fivebar_forward` in the home mode.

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
from kinsim.model.planar import circles, two_link, unit, vector
from kinsim.model.transforms import FloatArray

PIVOT_HEIGHT = 0.06
"""Height of the ground pivots O and D above the floor [m] (the stand they sit on)."""

MODES = ("+/+", "+/-", "-/+", "-/-")
"""Working-mode labels: ``<left elbow>/<right elbow>``, ``+`` for a positive elbow angle."""


@dataclass(frozen=True)
class FiveBar(PlanarLinkage):
    """Five-bar linkage parameters (SI units). See the module docstring for the geometry."""

    name: str
    l1: float
    """Left crank O -> B [m]."""
    l2: float
    """B -> end point E along the left coupler [m]."""
    l3: float
    """Right crank D -> C [m]."""
    l4: float
    """Right coupler C -> A [m]."""
    l5: float
    """B -> joint A along the left coupler [m]."""
    d: float
    """Base offset: D = (d, 0) [m]."""
    home: tuple[float, float]
    """Nominal actuated angles ``(t1, t3)`` [rad], absolute."""
    home_mode: str = "+"
    """Assembly mode of the home pose: ``"+"`` or ``"-"``."""
    description: str = ""

    def __post_init__(self) -> None:
        for key in ("l1", "l2", "l3", "l4", "l5", "d"):
            value = getattr(self, key)
            if not math.isfinite(value) or (key != "d" and value <= 0.0) or abs(value) > MAX_LENGTH:
                raise ParameterError(
                    f"FiveBar.{key}",
                    f"expected a length > 0 of at most {MAX_LENGTH:g} m, got {value!r}",
                )
        if name_problem(self.name):
            raise ParameterError("FiveBar.name", name_problem(self.name))
        if self.home_mode not in ("+", "-"):
            raise ParameterError(
                "FiveBar.home_mode", f"expected '+' or '-', got {self.home_mode!r}"
            )

    @property
    def base_left(self) -> tuple[float, float]:
        """Pivot O of the left crank [m]."""
        return (0.0, 0.0)

    @property
    def base_right(self) -> tuple[float, float]:
        """Pivot D of the right crank [m]."""
        return (self.d, 0.0)

    def home_angles(self) -> FloatArray:
        """Absolute ``(t1, t2, t3, t4)`` [rad] of the home pose.

        Raises:
            ParameterError: the home pose cannot be assembled.
        """
        pose = fivebar_forward(self, [self.home[0]], [self.home[1]])
        k = pose.modes.index(self.home_mode)
        if not pose.valid[0, k]:
            raise ParameterError("FiveBar.home", f"the angles {self.home} cannot be assembled")
        out: FloatArray = pose.angles[0, k].copy()
        return out

    # -- the Mechanism protocol (kinsim.model.mechanism) ------------------------------------

    kind = "fivebar"
    task = Task.POINT
    actuated_names = ("t1", "t3")
    mobility = 2
    branch_labels = MODES
    plane_height = PIVOT_HEIGHT

    def parameter_rows(self) -> list[tuple[str, str, str]]:
        """The links (mm), the right pivot and the home pose (deg, assembly mode)."""
        mm = [
            ("l1", self.l1, "left crank O -> B"),
            ("l2", self.l2, "B -> end point E along the left coupler"),
            ("l3", self.l3, "right crank D -> C"),
            ("l4", self.l4, "right coupler C -> A"),
            ("l5", self.l5, "B -> joint A along the left coupler"),
            ("d", self.d, "right pivot D = (d, 0)"),
        ]
        rows = [(k, f"{v * 1e3:g} mm", what) for k, v, what in mm]
        t1, t3 = (math.degrees(v) for v in self.home)
        rows.append(("home", f"{t1:g}, {t3:g} deg", f"t1, t3; assembly mode {self.home_mode}"))
        return rows

    def solve_path(self, targets: FloatArray, ref: FloatArray) -> PathSolutions:
        """Every working mode of each end point, in the assembly mode the model is built in."""
        x, y, _ = planar_coordinates(targets)
        sol = fivebar_ik(self, x, y)
        # Only working modes in the home assembly can be driven in the model.
        mode = 1.0 if self.home_mode == "+" else -1.0
        valid = sol.valid & (assembly_mode(self, sol.angles) == mode)
        return PathSolutions(sol.angles, valid, sol.modes, ordered=True)

    def commands(self, config: FloatArray) -> FloatArray:
        """The cranks ``(t1, t3)`` of absolute angles ``(..., 4)``."""
        return np.asarray(config, dtype=float)[..., [0, 2]]

    def output(self, commands: FloatArray) -> FloatArray:
        """End point ``E`` of the cranks ``(T, 2)`` in the home assembly (NaN where none)."""
        c = np.asarray(commands, dtype=float)
        pose = fivebar_forward(self, c[:, 0], c[:, 1])
        k = pose.modes.index(self.home_mode)
        end = np.where(pose.valid[:, k, None], pose.end[:, k], np.nan)
        return planar_poses(end)

    def singularity(self, config: FloatArray) -> FloatArray:
        """``|sin(t4 - t2)|``: the couplers' transmission at ``A`` (0 when they align)."""
        t = np.asarray(config, dtype=float)
        return np.abs(np.sin(t[:, 3] - t[:, 1]))


@dataclass(frozen=True)
class FiveBarSolution:
    """Five-bar IK (or forward) results for ``M`` inputs and ``K`` modes."""

    angles: FloatArray
    """``(M, K, 4)`` absolute ``(t1, t2, t3, t4)`` [rad]; 0.0 where not valid."""
    end: FloatArray
    """``(M, K, 2)`` end point E [m]; 0.0 where not valid."""
    valid: np.ndarray
    """``(M, K)`` bool: the mode exists (the loop closes)."""
    modes: tuple[str, ...]
    """``K`` mode labels."""

    @property
    def reachable(self) -> np.ndarray:
        """``(M,)`` bool: at least one mode exists."""
        out: np.ndarray = np.asarray(self.valid.any(axis=1))
        return out


def fivebar_points(fb: FiveBar, angles: ArrayLike) -> dict[str, FloatArray]:
    """Joint points ``O, B, A, E, C, D`` ``(..., 2)`` [m] of absolute angles ``(..., 4)``.

    ``A`` is computed from the left side (``B + l5 e(t2)``); the right side's ``A`` is
    ``C + l4 e(t4)``, equal to it when the loop closes.
    """
    t = np.asarray(angles, dtype=float)
    b = fb.l1 * unit(t[..., 0])
    c = np.array(fb.base_right) + fb.l3 * unit(t[..., 2])
    return {
        "O": np.broadcast_to(np.array(fb.base_left), b.shape).copy(),
        "B": b,
        "A": b + fb.l5 * unit(t[..., 1]),
        "A_right": c + fb.l4 * unit(t[..., 3]),
        "E": b + fb.l2 * unit(t[..., 1]),
        "C": c,
        "D": np.broadcast_to(np.array(fb.base_right), b.shape).copy(),
    }


def fivebar_joint_angles(angles: ArrayLike) -> FloatArray:
    """Relative joint angles ``(t1, t2 - t1, t3, t4 - t3, t4 - t2)`` ``(..., 5)`` [rad].

    The first four are the hinges at O, B, D, C; the last is the passive hinge at A.
    """
    t = np.asarray(angles, dtype=float)
    return np.stack(
        [t[..., 0], t[..., 1] - t[..., 0], t[..., 2], t[..., 3] - t[..., 2], t[..., 3] - t[..., 1]],
        axis=-1,
    )


def fivebar_ik(fb: FiveBar, x_e: ArrayLike, y_e: ArrayLike) -> FiveBarSolution:
    """Every working mode reaching the end point ``(x_e, y_e)`` [m] (the lecture's steps).

    Returns:
        Four modes ``"+/+", "+/-", "-/+", "-/-"`` (left elbow ``t2 - t1``, right elbow
        ``t4 - t3``).
    """
    x, y = vector(x_e, "x_e"), vector(y_e, "y_e")
    if x.shape != y.shape:
        raise ParameterError("x_e, y_e", f"expected equal shapes, got {x.shape} and {y.shape}")
    m = x.size
    # Step 1: t1, t2 from the end point (two-link arm l1, l2).
    t1, elbow, ok1 = two_link(x, y, fb.l1, fb.l2)
    t2 = t1 + elbow
    angles = np.zeros((m, 4, 4))
    valid = np.zeros((m, 4), dtype=bool)
    for i in range(2):
        # Step 2: the coupler joint A.
        a = fb.l1 * unit(t1[:, i]) + fb.l5 * unit(t2[:, i])
        # Step 3: t3, t4 from A (two-link arm l3, l4 based at D).
        rel = a - np.array(fb.base_right)
        t3, elbow_r, ok3 = two_link(rel[:, 0], rel[:, 1], fb.l3, fb.l4)
        for j in range(2):
            k = 2 * i + j
            angles[:, k] = np.stack([t1[:, i], t2[:, i], t3[:, j], t3[:, j] + elbow_r[:, j]], -1)
            valid[:, k] = ok1 & ok3
    angles[~valid] = 0.0
    end = np.where(valid[..., None], fivebar_points(fb, angles)["E"], 0.0)
    return FiveBarSolution(angles=angles, end=end, valid=valid, modes=MODES)


def fivebar_forward(fb: FiveBar, t1: ArrayLike, t3: ArrayLike) -> FiveBarSolution:
    """Both assembly modes for the actuated angles ``(t1, t3)`` [rad].

    Returns:
        Two modes ``"+"`` (A left of B -> C) and ``"-"``.
    """
    a1, a3 = vector(t1, "t1"), vector(t3, "t3")
    if a1.shape != a3.shape:
        raise ParameterError("t1, t3", f"expected equal shapes, got {a1.shape} and {a3.shape}")
    b = fb.l1 * unit(a1)
    c = np.array(fb.base_right) + fb.l3 * unit(a3)
    t2, ok = circles(b, fb.l5, c, fb.l4)
    angles = np.zeros((a1.size, 2, 4))
    for k in range(2):
        a = b + fb.l5 * unit(t2[:, k])
        t4 = np.arctan2(a[:, 1] - c[:, 1], a[:, 0] - c[:, 0])
        angles[:, k] = np.stack([a1, t2[:, k], a3, t4], axis=-1)
    valid = np.repeat(ok[:, None], 2, axis=1)
    angles[~valid] = 0.0
    end = np.where(valid[..., None], fivebar_points(fb, angles)["E"], 0.0)
    return FiveBarSolution(angles=angles, end=end, valid=valid, modes=("+", "-"))


def assembly_mode(fb: FiveBar, angles: FloatArray) -> FloatArray:
    """``+1`` where A lies to the left of B -> C, ``-1`` otherwise, for ``(..., 4)`` angles."""
    t = angles
    b = fb.l1 * unit(t[..., 0])
    c = np.array(fb.base_right) + fb.l3 * unit(t[..., 2])
    a = b + fb.l5 * unit(t[..., 1])
    bc, ba = c - b, a - b
    return np.sign(bc[..., 0] * ba[..., 1] - bc[..., 1] * ba[..., 0])
