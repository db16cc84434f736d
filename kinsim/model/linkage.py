"""What the closed chains share of the :class:`~kinsim.model.mechanism.Mechanism` protocol.

The five-bar (:mod:`kinsim.model.fivebar`) and the quadruped (:mod:`kinsim.model.quadruped`)
both stand in the world's vertical x-z plane (lecture ``(x, y)`` is world ``(x, z)``:
:data:`PLANE_QUAT`), both have four angles without limits as their configuration, start at
their home pose and give every solution of one target from :meth:`solve_path`'s columns:
:class:`PlanarLinkage` is that half, once. Each kind adds its geometry, its solver and its
forward map.
``print(linkage)`` and Jupyter show each kind's parameters as a table
(:meth:`PlanarLinkage.parameter_rows`), as ``print(robot)`` shows a DH table.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from typing import ClassVar

import numpy as np

from kinsim.model.bounds import MAX_JOINT_ANGLE
from kinsim.model.dh_text import html_table, text_table
from kinsim.model.mechanism import EachSample, PathSolutions, PathSolver, Task, WholePath
from kinsim.model.transforms import FloatArray, homogeneous, quat_to_matrix

PLANE_QUAT = (math.sqrt(0.5), math.sqrt(0.5), 0.0, 0.0)
"""``world_q_plane`` (wxyz): ``Rx(90 deg)`` maps the lecture's x-y plane onto world x-z
(lecture ``y`` up, world ``z``)."""


class PlanarLinkage(ABC):
    """The closed chains' common half of the protocol (see the module docstring)."""

    joint_types = "closed"
    convention = "linkage"
    start_note = "working mode {}"
    name: str
    description: str
    kind: ClassVar[str]
    task: ClassVar[Task]
    actuated_names: ClassVar[tuple[str, ...]]
    mobility: ClassVar[int]
    plane_height: ClassVar[float]
    """Height of the plane's origin above the floor [m] (the stand its pivots sit on)."""

    @abstractmethod
    def home_angles(self) -> FloatArray:
        """The four angles [rad] of the home pose."""

    @abstractmethod
    def solve_path(self, targets: FloatArray, ref: FloatArray) -> PathSolutions:
        """Every solution of each target, one column per branch."""

    @abstractmethod
    def parameter_rows(self) -> list[tuple[str, str, str]]:
        """``(parameter, value with its unit, what it is)`` for each parameter, in mm and
        degrees as the model file may write them."""

    def _title(self) -> str:
        driven = ", ".join(self.actuated_names)
        task = {Task.POINT: "a point (x, y)", Task.PLANAR_POSE: "a body pose (x, y, phi)"}
        return (
            f"{self.name}: {self.kind} closed chain, {self.mobility} degrees of freedom, "
            f"driven {driven}; a path moves {task.get(self.task, self.task.value)} in the "
            "lecture's x-y plane"
        )

    def _table(self) -> tuple[str, list[str], list[list[str]], list[str]]:
        rows = [list(r) for r in self.parameter_rows()]
        return (
            self._title(),
            ["parameter", "value", "what"],
            rows,
            [self.description] if self.description else [],
        )

    def __str__(self) -> str:
        title, head, body, notes = self._table()
        return text_table(title, head, body, {0, 2}, notes)

    def _repr_html_(self) -> str:
        """The parameter table for Jupyter."""
        return html_table(*self._table())

    @property
    def model_text(self) -> str | None:
        """Its dimensions, exactly (the frozen dataclass's ``repr``; see
        :attr:`kinsim.model.mechanism.Mechanism.model_text`)."""
        return repr(self)

    @property
    def task_frame(self) -> FloatArray:
        """The lecture's plane in the world: ``Rx(90 deg)`` (:data:`PLANE_QUAT`), its origin
        :attr:`plane_height` above the floor."""
        return homogeneous(
            quat_to_matrix(np.array(PLANE_QUAT)), np.array([0.0, 0.0, self.plane_height])
        )

    @property
    def config_prismatic(self) -> np.ndarray:
        """No configuration coordinate is a length."""
        return np.zeros(4, dtype=bool)

    @property
    def config_limits(self) -> FloatArray:
        """The angles have no limits (two turns each way)."""
        return np.tile([-MAX_JOINT_ANGLE, MAX_JOINT_ANGLE], (4, 1))

    chain = None
    """A closed chain is no serial chain."""

    def home_config(self) -> FloatArray:
        """The home pose's angles (:meth:`home_angles`)."""
        return self.home_angles()

    def path_solver(self, ref: FloatArray, path: WholePath) -> PathSolver:
        """Every sample solved on its own: each target's every solution, in closed form."""
        return EachSample(self.solve_path, ref)

    def every_solution(
        self, target: FloatArray, ref: FloatArray
    ) -> tuple[FloatArray, tuple[str, ...]]:
        """The admissible solutions of one target, nearest to ``ref`` first."""
        sol = self.solve_path(target[None], ref)
        cols = np.flatnonzero(sol.valid[0])
        q = sol.q[0, cols]
        order = np.argsort(np.linalg.norm(q - ref, axis=-1), kind="stable")
        return q[order], tuple(sol.labels[cols[i]] for i in order)
