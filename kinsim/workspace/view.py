"""The finished arrays a workspace picture shows: points, their values, the section, the
mechanism at home. Built here, written by :mod:`kinsim.recording.workspace` (Rerun) and
:mod:`kinsim.recording.figure` (PNG), which compute nothing."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from kinsim.errors import ParameterError
from kinsim.model.mechanism import Mechanism
from kinsim.model.transforms import FloatArray
from kinsim.workspace.kinds import mapper_for
from kinsim.workspace.map import WorkspaceMap
from kinsim.workspace.section import Section

MAX_POINTS = 1_000_000
"""Most voxels drawn as points (an evenly thinned subset beyond it; the envelope is whole)."""


@dataclass(frozen=True, eq=False)
class WorkspaceView:
    """What a workspace picture shows (world frame, SI units).

    Attributes:
        robot: Mechanism name.
        field: What the picture is coloured by: ``"branches"``, ``"manipulability"`` or
            ``"orientations"``.
        levels: The largest count of a discrete field (branches or orientations).
        voxel: Voxel edge [m].
        points: ``(N, 3)`` centres of the reached voxels drawn.
        thinned: True when ``points`` is a subset (more than :data:`MAX_POINTS` reached).
        branches: ``(N,)`` branch counts, or None.
        measure: ``(N,)`` best manipulability.
        measure_top: The map's best manipulability (top of the colour scale).
        oriented: ``(N,)`` :meth:`Oriented.shown` at each point, or None.
        oriented_label: What ``oriented`` counts, in words.
        envelope: ``(E, 3)`` centres of the envelope voxels.
        section: The cross-section.
        skeleton: Line strips ``(k, 3)`` of the mechanism at home.
        summary: The map's summary (JSON-ready).
        mechanism: The mechanism mapped (what the pictures stand it on: its floor), or
            None.
    """

    robot: str
    field: str
    levels: int
    voxel: float
    points: FloatArray
    thinned: bool
    branches: np.ndarray | None
    measure: FloatArray
    measure_top: float
    oriented: np.ndarray | None
    oriented_label: str
    envelope: FloatArray
    section: Section
    skeleton: list[FloatArray]
    summary: dict[str, Any]
    mechanism: Mechanism | None = None

    def values(self) -> np.ndarray:
        """``(N,)`` the drawn field at each point."""
        if self.field == "branches" and self.branches is not None:
            return self.branches
        if self.field == "orientations" and self.oriented is not None:
            return self.oriented
        return self.measure

    def section_values(self) -> np.ndarray:
        """``(H, W)`` the drawn field over the section (-1 or NaN where not reached)."""
        s = self.section
        if self.field == "branches" and s.branches is not None:
            return s.branches
        if self.field == "orientations" and s.oriented is not None:
            return np.where(s.oriented > 0, s.oriented, -1)
        return s.measure


def default_field(wmap: WorkspaceMap) -> str:
    """Orientations for an orientation-aware map, else branches where counted, else
    manipulability."""
    if wmap.oriented is not None:
        return "orientations"
    return "branches" if wmap.branch_mask is not None else "manipulability"


def check_field(mech: Mechanism, field: str | None, oriented: bool) -> None:
    """Refuse a colouring field the map will not have (before building it).

    Raises:
        ParameterError: branches of an arm whose IK is numeric, orientations of a map
            without them.
    """
    if field == "branches" and not mapper_for(mech).counts_branches():
        raise ParameterError("color", f"{mech.name}'s IK is numeric: its map counts no branches")
    if field == "orientations" and not oriented:
        raise ParameterError("color", "the map has no orientations: give --orientation(s)")


def workspace_view(
    mech: Mechanism, wmap: WorkspaceMap, sec: Section, field: str | None = None
) -> WorkspaceView:
    """The picture of ``wmap`` coloured by ``field`` (default :func:`default_field`).

    Raises:
        ParameterError: the map has no such field (branches of a numeric arm, orientations
            of a map without them).
    """
    field = field or default_field(wmap)
    if field == "branches" and wmap.branch_mask is None:
        raise ParameterError("color", f"{wmap.robot}'s IK is numeric: its map counts no branches")
    if field == "orientations" and wmap.oriented is None:
        raise ParameterError("color", "the map has no orientations: give --orientation(s)")
    idx = np.flatnonzero(wmap.reachable.ravel())
    thinned = idx.size > MAX_POINTS
    if thinned:
        idx = idx[np.linspace(0, idx.size - 1, MAX_POINTS).astype(np.int64)]
    counts = wmap.branch_count
    oriented = wmap.oriented
    levels = 1
    if field == "branches":
        levels = max(1, len(wmap.branch_labels))
    elif field == "orientations" and oriented is not None:
        given = oriented.mode == "given" and oriented.branch_mask is not None
        levels = len(wmap.branch_labels) if given else int(oriented.rotations.shape[0])
    label = ""
    if oriented is not None:
        label = (
            "IK branches reaching it with the given orientation"
            if oriented.mode == "given" and oriented.branch_mask is not None
            else f"orientations reached (of {oriented.rotations.shape[0]})"
        )
    finite = wmap.manipulability[np.isfinite(wmap.manipulability)]
    return WorkspaceView(
        robot=wmap.robot,
        field=field,
        levels=levels,
        voxel=wmap.grid.voxel,
        points=wmap.grid.centres(idx),
        thinned=thinned,
        branches=None if counts is None else counts.ravel()[idx],
        measure=wmap.manipulability.ravel()[idx],
        measure_top=float(finite.max()) if finite.size else 1.0,
        oriented=None if oriented is None else oriented.shown().ravel()[idx],
        oriented_label=label,
        envelope=wmap.grid.centres(np.flatnonzero(wmap.envelope.ravel())),
        section=sec,
        skeleton=mapper_for(mech).skeleton(),
        summary=wmap.summary(),
        mechanism=mech,
    )
