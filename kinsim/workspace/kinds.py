"""The workspace side of each mechanism kind: :class:`Mapper` and :func:`mapper_for`.

One table from a mechanism's ``kind`` to what maps it (the pattern of
:mod:`kinsim.physics.rigs`): a serial arm by joint-space sampling
(:class:`~kinsim.workspace.serial.SerialMapper`), a closed chain by its IK at every voxel
centre (:class:`~kinsim.workspace.linkage.FiveBarMapper`,
:class:`~kinsim.workspace.linkage.QuadrupedMapper`). The map, its orientations, the
command's options and the pictures ask the mapper; none of them asks which concrete kind
a mechanism is (tests/test_kind_checks.py reads kinsim for it).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, Protocol

from kinsim.errors import ParameterError
from kinsim.model.mechanism import Mechanism
from kinsim.model.transforms import FloatArray
from kinsim.workspace.grid import Grid
from kinsim.workspace.linkage import FiveBarMapper, QuadrupedMapper
from kinsim.workspace.map import Oriented, WorkspaceMap
from kinsim.workspace.serial import Progress, SerialMapper


class Mapper(Protocol):
    """What the workspace layer needs of one kind of mechanism."""

    @property
    def mechanism(self) -> Mechanism:
        """The mechanism."""

    @property
    def scenario_samples(self) -> int | None:
        """Samples of the map a scenario run measures a path against (None: the default)."""

    @property
    def orientation_size(self) -> int:
        """Numbers in one orientation: 3 (roll, pitch, yaw [rad]), 1 (a body angle [rad]),
        0 (the task is a point: no orientation)."""

    def orientation_problem(self) -> str:
        """Why the mechanism has no orientation-aware map, in words (``""``: it has one)."""

    def check_sizes(self, samples: int | None, voxel: float | None) -> None:
        """Refuse a number of samples and a voxel that cannot both be given.

        Raises:
            ParameterError: they size the same thing.
        """

    def grid(self, samples: int | None, seed: int, voxel: float | None) -> Grid:
        """The grid a map of these arguments fills (no sampling; ``None``: the defaults)."""

    def reach(
        self, grid: Grid, samples: int | None, seed: int, progress: Progress | None
    ) -> WorkspaceMap:
        """The reachable map on ``grid`` (``progress(done, total)`` after each chunk, where
        the kind reports it)."""

    def oriented(
        self, wmap: WorkspaceMap, angles: FloatArray | None, count: int, seed: int
    ) -> Oriented:
        """The orientation-aware part of ``wmap``: with the orientation ``angles``
        (``(orientation_size,)``), else with every one of ``count`` orientations."""

    def counts_branches(self) -> bool:
        """Whether the map counts IK branches per voxel."""

    def skeleton(self) -> list[FloatArray]:
        """Line strips ``(k, 3)`` [m] through the joints at home, in the world: what a
        workspace picture draws the mechanism as."""


_MAPPERS: dict[str, Callable[[Any], Mapper]] = {
    "serial": SerialMapper,
    "fivebar": FiveBarMapper,
    "quadruped": QuadrupedMapper,
}


def mapper_for(mechanism: Mechanism) -> Mapper:
    """The mapper of ``mechanism`` (by its ``kind``).

    Raises:
        ParameterError: no workspace map is known for its kind.
    """
    try:
        make = _MAPPERS[getattr(mechanism, "kind", "")]
    except KeyError:
        raise ParameterError(
            "mechanism", f"no workspace map for a {type(mechanism).__name__}"
        ) from None
    return make(mechanism)
