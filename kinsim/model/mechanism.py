"""One protocol for everything kinsim moves: serial arms and closed chains alike.

A :class:`Mechanism` says what a path moves (its :class:`Task`: a tool pose, a point in a
plane, a body pose in a plane), what a solver returns for a path (configurations, one
column per branch), which joints are actuated (the commands), and the forward map from
commands back to the task. The scenario runner, the simulator, ``kinsim check``, the
recorder and the baselines work through this protocol only; the MuJoCo side of each kind
lives in :mod:`kinsim.physics.rigs`, its workspace side in :mod:`kinsim.workspace.kinds`.
How a path of it is followed, each kind answers itself (:meth:`Mechanism.path_solver`),
and whether it is a serial chain (joint rates, a DH table to perturb, a user's IK) too
(:attr:`Mechanism.chain`): nothing above asks which class a mechanism is.

Targets and outputs are ``(T, 4, 4)`` transforms in the mechanism's task frame
(``task_frame`` maps it into the world): a point in a plane is a pose with the identity
rotation, a planar body pose ``(x, y, phi)`` is ``Rz(phi)`` at ``(x, y, 0)``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from enum import Enum
from typing import TYPE_CHECKING, Protocol

import numpy as np
from numpy.typing import ArrayLike

from kinsim.model.transforms import FloatArray

if TYPE_CHECKING:
    from kinsim.model.chain import SerialChain


class Task(str, Enum):
    """What a mechanism's path prescribes."""

    POSE = "pose"
    """A tool pose ``world_T_tool`` (serial arms)."""
    POINT = "point"
    """A point ``(x, y)`` [m] in the mechanism's plane (the five-bar's end point)."""
    PLANAR_POSE = "planar_pose"
    """A body pose ``(x, y, phi)`` [m, m, rad] in the mechanism's plane (the quadruped)."""

    @property
    def dimension(self) -> int:
        """Number of coordinates of a target: 6 for a pose, 2 for a point, 3 for a body."""
        return {"pose": 6, "point": 2, "planar_pose": 3}[self.value]


@dataclass(frozen=True)
class PathSolutions:
    """Every admissible solution of each target of a path.

    Attributes:
        q: ``(T, K, m)`` configurations (0.0 where not valid).
        valid: ``(T, K)`` bool: the solution exists and is admissible (limits, assembly).
        labels: ``K`` branch labels; with ``ordered`` column ``k`` is branch ``labels[k]``
            at every sample.
        ordered: True when the columns are branches (closed forms); False for one numeric
            track.
        notes: What the solver has to say about the path, in words (a user's solver: its
            failures, limit violations, accuracy and speed).
    """

    q: FloatArray
    valid: np.ndarray
    labels: tuple[str, ...]
    ordered: bool
    notes: tuple[str, ...] = ()


class PathSolver(Protocol):
    """Every admissible solution of the next targets of a path, continuing the last call."""

    def __call__(self, goal: FloatArray, start: int) -> PathSolutions:
        """Solutions of targets ``(n, 4, 4)``: samples ``start .. start + n - 1``."""


@dataclass(frozen=True)
class WholePath:
    """What a path solver may ask of the whole path beyond the piece at hand.

    Attributes:
        samples: Samples of the whole path.
        time: Sample indices -> their times [s].
        targets: Sample indices -> their targets ``(n, 4, 4)`` (a look ahead).
    """

    samples: int
    time: Callable[[np.ndarray], FloatArray]
    targets: Callable[[np.ndarray], FloatArray]


class EachSample:
    """The path solver of a mechanism whose solver treats every sample on its own (the
    linkages, a redundant arm's grid of self-motion values): ``solve(targets, ref)``, its
    ``solve_path``, at each piece."""

    def __init__(
        self, solve: Callable[[FloatArray, FloatArray], PathSolutions], ref: FloatArray
    ) -> None:
        self.solve, self.ref = solve, ref

    def __call__(self, goal: FloatArray, start: int) -> PathSolutions:
        return self.solve(goal, self.ref)


class Mechanism(Protocol):
    """What every mechanism offers the stages above the model (see the module docstring)."""

    @property
    def name(self) -> str:
        """Model name."""

    @property
    def kind(self) -> str:
        """``"serial"``, ``"fivebar"`` or ``"quadruped"``: the ``kind`` of its model file."""

    @property
    def description(self) -> str:
        """One line about the model."""

    @property
    def chain(self) -> SerialChain | None:
        """The serial chain this mechanism is (its DH table, joints and rates); None for a
        closed chain."""

    @property
    def model_text(self) -> str | None:
        """The whole model as exact text (a DH table, a linkage's dimensions): everything
        kinsim derives of the mechanism (its kinematics, its MuJoCo model, its workspace
        map) follows from it and kinsim's code. None where the mechanism carries more than
        its model (a user's IK function, a redundancy resolution). What kinsim's caches key
        on (:mod:`kinsim.workspace.stored`, :mod:`kinsim.jobs.models`)."""

    @property
    def task(self) -> Task:
        """What a path of this mechanism prescribes."""

    @property
    def task_frame(self) -> FloatArray:
        """``world_T_task`` (4x4): where targets and outputs live in the world."""

    @property
    def actuated_names(self) -> tuple[str, ...]:
        """The driven joints, in command order."""

    @property
    def config_prismatic(self) -> np.ndarray:
        """``(m,)`` bool: configuration coordinates that are lengths [m], not angles."""

    @property
    def config_limits(self) -> FloatArray:
        """``(m, 2)`` the range of each configuration coordinate [rad or m]."""

    @property
    def mobility(self) -> int:
        """Degrees of freedom of the mechanism."""

    @property
    def joint_types(self) -> str:
        """e.g. ``"RRPRRR"``; ``"closed"`` for a closed chain."""

    @property
    def convention(self) -> str:
        """``"modified"`` or ``"standard"`` (DH) or ``"linkage"``."""

    @property
    def branch_labels(self) -> tuple[str, ...]:
        """Labels of the solver's branch columns; empty when they are not branches."""

    @property
    def start_note(self) -> str:
        """A format string for the branch a run starts on (``""``: none is reported)."""

    def home_config(self) -> FloatArray:
        """``(m,)`` the configuration a path starts nearest to, by default."""

    def solve_path(self, targets: FloatArray, ref: FloatArray) -> PathSolutions:
        """Every admissible solution of targets ``(T, 4, 4)``; ``ref`` is where the path
        starts (numeric solvers follow it)."""

    def every_solution(
        self, target: FloatArray, ref: FloatArray
    ) -> tuple[FloatArray, tuple[str, ...]]:
        """``(k, m)`` every admissible solution of one target, nearest to ``ref`` first,
        and their labels."""

    def path_solver(self, ref: FloatArray, path: WholePath) -> PathSolver:
        """How this mechanism follows ``path`` from ``ref``, piece by piece: the same
        solutions whatever the pieces (closed forms track their branches, a numeric
        solver follows its last answer, a linkage solves each sample on its own)."""

    def commands(self, config: FloatArray) -> FloatArray:
        """Actuated joint values ``(..., nact)`` of configurations ``(..., m)``."""

    def output(self, commands: FloatArray) -> FloatArray:
        """The forward map: ``(T, 4, 4)`` task-frame output of commands ``(T, nact)``
        (NaN where the mechanism cannot be assembled)."""

    def singularity(self, config: FloatArray) -> FloatArray:
        """``(T,)`` distance from singularity (0 at a singular configuration)."""


def kind_name(mech: Mechanism) -> str:
    """The mechanism's kind as its class's module and name (``kinsim.ik.robot.Robot``):
    what tells two models of the same text apart, since each kind builds its own."""
    return f"{type(mech).__module__}.{type(mech).__qualname__}"


def planar_poses(xy: ArrayLike, phi: ArrayLike | None = None) -> FloatArray:
    """``(T, 4, 4)`` poses in a plane: ``Rz(phi)`` at ``(x, y, 0)``; identity rotation when
    ``phi`` is None."""
    p = np.asarray(xy, dtype=float)
    out = np.zeros(p.shape[:-1] + (4, 4))
    out[..., :2, 3] = p[..., :2]
    out[..., 2, 2] = out[..., 3, 3] = 1.0
    if phi is None:
        out[..., 0, 0] = out[..., 1, 1] = 1.0
        return out
    c, s = np.cos(phi), np.sin(phi)
    out[..., 0, 0], out[..., 0, 1] = c, -s
    out[..., 1, 0], out[..., 1, 1] = s, c
    return out


def planar_coordinates(poses: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
    """``x, y, phi`` of planar poses ``(T, 4, 4)`` (see :func:`planar_poses`)."""
    return poses[..., 0, 3], poses[..., 1, 3], np.arctan2(poses[..., 1, 0], poses[..., 0, 0])
