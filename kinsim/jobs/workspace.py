"""A workspace map as a user asks for it: outputs checked first, the map built, its
cross-section cut, the PNG and the Rerun recording written; and the section a run's
recording can carry (``kinsim run --workspace``)."""

from __future__ import annotations

import os
import uuid
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from kinsim.errors import ParameterError, RecordingError
from kinsim.model.mechanism import Mechanism
from kinsim.recording.figure import write_section_png
from kinsim.recording.workspace import write_workspace
from kinsim.workspace.build import Orientation, default_map, planned_grid, workspace_map
from kinsim.workspace.map import WorkspaceMap
from kinsim.workspace.section import Plane, Section, check_plane, default_plane, section
from kinsim.workspace.serial import Progress
from kinsim.workspace.view import WorkspaceView, check_field, workspace_view


@dataclass(frozen=True)
class WorkspaceJob:
    """What ``kinsim workspace`` made.

    Attributes:
        map: The workspace map.
        section: Its cross-section.
        view: The picture of both.
        png: The PNG written, or None.
        rrd: The recording written, or None.
    """

    map: WorkspaceMap
    section: Section
    view: WorkspaceView
    png: Path | None
    rrd: Path | None


def check_output(text: str | None, suffix: str, option: str) -> Path | None:
    """An output file a user names: the right suffix, in an existing folder kinsim can
    write, not a folder itself nor a name ending in a separator (checked by creating and
    removing a probe file).

    Raises:
        RecordingError: it cannot be written there (one line naming the option).
    """
    if text is None:
        return None
    path = Path(text)
    if text.endswith(tuple(sep for sep in (os.sep, os.altsep) if sep)):
        # Path() drops the trailing separator: "new.png/" would become a file new.png.
        raise RecordingError(f"{text}: {option}: names a folder; expected a {suffix} file name")
    if path.suffix.lower() != suffix:
        raise RecordingError(f"{path}: {option}: expected a {suffix} file name")
    if path.is_dir():
        raise RecordingError(f"{path}: {option}: expected a file, got a folder")
    folder = path.parent
    if not folder.is_dir():
        raise RecordingError(f"{path}: {option}: no folder {folder} to write it in")
    probe = folder / f".kinsim-probe.{os.getpid()}.{uuid.uuid4().hex}"
    try:
        probe.write_bytes(b"")
        probe.unlink()
    except OSError as exc:
        raise RecordingError(
            f"{path}: {option}: cannot write there ({exc.strerror or exc})"
        ) from None
    return path


def workspace_job(
    mech: Mechanism,
    *,
    samples: int | None = None,
    seed: int = 0,
    voxel: float | None = None,
    plane: Plane | None = None,
    orientation: Orientation | None = None,
    orientations: int | None = None,
    field: str | None = None,
    png: str | None = None,
    rrd: str | None = None,
    progress: Progress | None = None,
) -> WorkspaceJob:
    """Build, cut and write a workspace map (arguments: :func:`workspace_map`, plus the
    section's plane, the colouring field and the output files).

    Raises:
        ParameterError: an argument is out of range or does not apply.
        RecordingError: an output cannot be written (checked before any work).
    """
    png_path = check_output(png, ".png", "--png")
    rrd_path = check_output(rrd, ".rrd", "--rrd")
    if png_path is not None and rrd_path is not None and png_path.resolve() == rrd_path.resolve():
        raise RecordingError(f"{png_path}: --png and --rrd name the same file")
    check_field(mech, field, orientation is not None or orientations is not None)
    if plane is not None:
        check_plane(planned_grid(mech, samples, seed, voxel), plane)
    wmap = workspace_map(
        mech,
        samples=samples,
        seed=seed,
        voxel=voxel,
        orientation=orientation,
        orientations=orientations,
        progress=progress,
    )
    sec = section(wmap, plane or default_plane(wmap))
    view = workspace_view(mech, wmap, sec, field)
    if png_path is not None:
        write_section_png(view, png_path)
    if rrd_path is not None:
        write_workspace(view, rrd_path)
    return WorkspaceJob(wmap, sec, view, png_path, rrd_path)


def path_plane(mech: Mechanism, points: np.ndarray | None) -> Plane | None:
    """The plane a run's workspace overlay cuts: a planar map's own, else the horizontal
    plane through the mean of the path's points (None: the map's default)."""
    wmap = default_map(mech)
    if any(wmap.grid.flat) or points is None or not len(points):
        return None
    return Plane.axis("z", float(np.mean(points[:, 2])))


def run_overlay(mech: Mechanism, points: np.ndarray | None) -> WorkspaceView:
    """The cross-section of ``mech``'s default map through its path (``points (T, 3)``;
    the map's default plane where that plane misses the map)."""
    wmap = default_map(mech)
    plane = path_plane(mech, points)
    try:
        sec = section(wmap, plane or default_plane(wmap))
    except ParameterError:
        sec = section(wmap, default_plane(wmap))
    return workspace_view(mech, wmap, sec)
