"""A "true" robot with random parameter errors, measured in MuJoCo: the proof by
simulation that calibration finds the table a robot really has.

The true robot is a DH table (what MuJoCo builds and a scenario's plant is): the nominal
table with a normal error of standard deviation ``length`` [m] or ``angle`` [rad] on
every parameter that the measurements can identify (by default; any set may be given).
Errors in the others change nothing that can be measured: they are absorbed exactly by
those it cannot be told from (``d1`` by the base's ``z``), so a truth with them is the
same robot as one without. Hayati's ``beta`` of the truth is zero (a DH table has none).

The measurement is MuJoCo's: the tool site of the true robot's model
(:class:`~kinsim.physics.harness.Simulation`, the same model every run uses) at the
joint readings, plus normal noise of standard deviation ``noise`` on each coordinate
(and, where orientation is measured, a rotation by a normal rotation vector of standard
deviation ``rotation_noise`` on each component).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from kinsim.calibration.identify import structural_rank
from kinsim.calibration.measurements import Measurements
from kinsim.calibration.parameters import Kind, ParameterSpace
from kinsim.ik.robot import Robot
from kinsim.model.dh import DHTable
from kinsim.model.transforms import FloatArray, matrix_to_quat, rotation_exp
from kinsim.physics.harness import Simulation


@dataclass(frozen=True)
class Truth:
    """A true robot: the nominal table with known errors.

    Attributes:
        table: The true DH table.
        changes: ``(P,)`` its parameters' changes from nominal, in the order of
            :attr:`ParameterSpace.parameters` [m | rad].
        perturbed: The indices that carry an error.
    """

    table: DHTable
    changes: FloatArray = field(repr=False)
    perturbed: tuple[int, ...]


def identifiable_errors(robot: Robot, orientation: bool) -> tuple[int, ...]:
    """The parameters a truth carries errors in by default: those measurements of this
    kind can identify, except Hayati's ``beta`` (a DH table has none)."""
    space = ParameterSpace(robot.table)
    kept = structural_rank(space, robot, orientation).kept
    return tuple(k for k in kept if space.parameters[k].field != "beta")


def true_robot(
    robot: Robot,
    length: float,
    angle: float,
    rng: np.random.Generator,
    perturbed: Sequence[int] | None = None,
    orientation: bool = False,
) -> Truth:
    """The nominal table with normal errors (``length`` [m], ``angle`` [rad] standard
    deviations) on ``perturbed`` (default :func:`identifiable_errors`)."""
    space = ParameterSpace(robot.table)
    which = identifiable_errors(robot, orientation) if perturbed is None else tuple(perturbed)
    x = np.zeros(space.size)
    for k in which:
        sd = length if space.parameters[k].kind is Kind.LENGTH else angle
        x[k] = rng.normal(0.0, sd)
    x.setflags(write=False)
    return Truth(space.table_at(x, f"{robot.name}_true"), x, which)


class Bench:
    """A robot's tool measured in MuJoCo, the model built once (its tool site)."""

    def __init__(self, table: DHTable) -> None:
        self.robot = Robot(table)
        self.sim = Simulation(self.robot)
        self._tool = self.sim.site_names.index("tool")

    def tool_poses(self, q: FloatArray) -> FloatArray:
        """``(N, 4, 4)`` MuJoCo's ``world_T_tool`` site poses at joints ``(N, n)``."""
        return self.sim.kinematics(np.asarray(q, dtype=float))[:, self._tool]

    def measure(
        self,
        q: FloatArray,
        noise: float,
        rng: np.random.Generator,
        rotation_noise: float | None = None,
    ) -> Measurements:
        """Measurements at ``q``: MuJoCo's tool position plus noise [m per coordinate];
        with ``rotation_noise`` [rad per component], the orientation too."""
        pose = self.tool_poses(q)
        n = len(pose)
        position = pose[:, :3, 3] + rng.normal(0.0, noise, (n, 3))
        quat = None
        if rotation_noise is not None:
            turn = rotation_exp(rng.normal(0.0, rotation_noise, (n, 3)))
            quat = matrix_to_quat(turn @ pose[:, :3, :3])
        return Measurements(np.asarray(q, dtype=float), position, quat, source="<simulated>")
