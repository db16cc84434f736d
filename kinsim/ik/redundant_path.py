"""Paths of a 7-joint arm over its self-motion: redundancy used, not left to the seeds.

:class:`RedundantRobot` solves each target of a path at a grid of values of the redundant
joint (:mod:`kinsim.ik.redundancy.redundant`): every branch at every value is a column, so path
following (nearest the previous sample, or the first admissible one clear of obstacles)
chooses among the whole solution set, where the numeric solver would return whichever
solution its seeds reach. :func:`sweep` is the self-motion of one pose in time: the
redundant joint moving along given values, the tool held.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from kinsim.errors import ParameterError
from kinsim.ik.redundancy.redundant import redundancy, solve_at
from kinsim.ik.robot import Robot
from kinsim.model.chain import SerialChain
from kinsim.model.dh import DHTable
from kinsim.model.mechanism import EachSample, PathSolutions, PathSolver, WholePath
from kinsim.model.transforms import FloatArray

_AT = "deg/"
"""Between the redundant joint's value and the six joints' branch in a label."""


def holds_branch(label: str, branch: str) -> bool:
    """``label`` is ``branch``, or ``branch`` at some value of the redundant joint
    (``<joint>=<value>deg/<branch>``, :attr:`RedundantRobot.branch_labels`)."""
    return label == branch or label.endswith(_AT + branch)


class RedundantRobot(Robot):
    """A 7-joint arm whose paths are solved at ``values`` of its redundant joint."""

    def __init__(self, table: DHTable, values: FloatArray, source: Path | None = None) -> None:
        super().__init__(table, source=source)
        red = redundancy(self)
        if red is None:
            raise ParameterError(
                "robot", f"{self.name} has no closed form with its first or last joint fixed"
            )
        self.values = np.asarray(values, dtype=float)
        self.redundant = red

    @property
    def model_text(self) -> str | None:
        """None: its redundant joint's values are more than the model."""
        return None

    @property
    def branch_labels(self) -> tuple[str, ...]:
        """``<joint>=<deg>/<branch>`` for every value and branch."""
        name = self.redundant.name
        return tuple(
            f"{name}={math.degrees(v):.4g}{_AT}{b}"
            for v in self.values
            for b in self.redundant.binding.labels
        )

    def solve_path(self, targets: FloatArray, ref: FloatArray) -> PathSolutions:
        """Every branch at every value of the redundant joint, for each target."""
        n_t, n_v = len(targets), len(self.values)
        q = np.zeros((n_t, n_v * 8, 7))
        valid = np.zeros((n_t, n_v * 8), dtype=bool)
        for k in range(n_t):
            sm = solve_at(self, targets[k], self.values)
            q[k] = sm.q.reshape(-1, 7)
            valid[k] = sm.valid.reshape(-1)
        return PathSolutions(q, valid, self.branch_labels, ordered=True)

    def path_solver(self, ref: FloatArray, path: WholePath) -> PathSolver:
        """Every sample on its own: the grid of values covers the branches."""
        return EachSample(self.solve_path, ref)


def sweep(robot: SerialChain, target: FloatArray, values: FloatArray) -> PathSolutions:
    """The self-motion of one pose in time: the redundant joint at ``values[t]`` at sample
    ``t``, every branch a column, the tool held at ``target``."""
    sm = solve_at(robot, target, values)
    return PathSolutions(sm.q, sm.valid, sm.branches, ordered=True)
