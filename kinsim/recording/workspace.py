"""Workspace maps as Rerun recordings (a :class:`~kinsim.workspace.view.WorkspaceView`,
written as static entities; no kinematics here).

Entity paths (static; no timeline):

- ``world``: view coordinates (right-handed, z up)
- ``world/workspace/voxels``: ``Points3D`` at the reached voxels' centres, coloured by the
  view's field (class ids = branch counts, with labels, when coloured by branches)
- ``world/workspace/manipulability``: the same points coloured by the best manipulability
- ``world/workspace/envelope``: ``Points3D`` at the envelope voxels (grey)
- ``world/workspace/section``: ``Points3D`` at the reached pixels of the cross-section
- ``world/robot``: ``LineStrips3D`` of the mechanism at home, ``world/robot/joints`` its
  joints as points
- ``section/image``: the cross-section as an RGB image (row 0 at the top: highest ``v``)
- ``meta/workspace``: static JSON: the map's summary and the section's plane

A run's recording can carry the section too (:func:`log_overlay`, under
``world/workspace/section``).
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from kinsim.errors import RecordingError
from kinsim.recording.colors import count_colors, discrete_colors, measure_colors
from kinsim.recording.entities import APP_ID, WORLD, temp_path
from kinsim.workspace.section import Section
from kinsim.workspace.view import WorkspaceView

VOXELS = "world/workspace/voxels"
MANIPULABILITY_CLOUD = "world/workspace/manipulability"
ENVELOPE = "world/workspace/envelope"
SECTION_POINTS = "world/workspace/section"
ROBOT = "world/robot"
ROBOT_JOINTS = "world/robot/joints"
SECTION_IMAGE = "section/image"
META_WORKSPACE = "meta/workspace"


def _colors(view: WorkspaceView, values: np.ndarray) -> np.ndarray:
    if view.field == "manipulability":
        return measure_colors(values, view.measure_top)
    return count_colors(np.where(values > 0, values, -1), view.levels)


def section_rgb(view: WorkspaceView) -> np.ndarray:
    """``(H, W, 3)`` uint8 image of the section, row 0 at the top (highest ``v``)."""
    return np.ascontiguousarray(_colors(view, view.section_values())[::-1])


def _log(rec: Any, view: WorkspaceView) -> None:
    rec.log(WORLD, rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
    radius = 0.5 * view.voxel
    if view.field == "branches" and view.branches is not None:
        table = discrete_colors(view.levels)
        rec.log(
            VOXELS,
            rr.AnnotationContext(
                [
                    (k, f"{k} branch{'es' if k != 1 else ''}", tuple(table[k]))
                    for k in range(1, view.levels + 1)
                ]
            ),
            static=True,
        )
        rec.log(
            VOXELS,
            rr.Points3D(view.points, radii=radius, class_ids=view.branches.astype(np.uint16)),
            static=True,
        )
    else:
        rec.log(
            VOXELS,
            rr.Points3D(view.points, radii=radius, colors=_colors(view, view.values())),
            static=True,
        )
    rec.log(
        MANIPULABILITY_CLOUD,
        rr.Points3D(
            view.points, radii=radius, colors=measure_colors(view.measure, view.measure_top)
        ),
        static=True,
    )
    rec.log(
        ENVELOPE,
        rr.Points3D(view.envelope, radii=0.3 * view.voxel, colors=(150, 150, 150)),
        static=True,
    )
    rec.log(ROBOT, rr.LineStrips3D(view.skeleton, radii=0.01, colors=(230, 90, 40)), static=True)
    rec.log(
        ROBOT_JOINTS,
        rr.Points3D(np.vstack(view.skeleton), radii=0.015, colors=(40, 40, 40)),
        static=True,
    )
    rec.log(SECTION_IMAGE, rr.Image(section_rgb(view)), static=True)
    log_overlay(rec, view)


def log_section(rec: Any, sec: Section, colors: np.ndarray, radius: float) -> None:
    """The reached pixels of a section as 3D points (``colors`` ``(H, W, 3)``)."""
    keep = sec.reachable
    rec.log(
        SECTION_POINTS,
        rr.Points3D(sec.points[keep], radii=radius, colors=colors[keep]),
        static=True,
    )


def log_overlay(rec: Any, view: WorkspaceView) -> None:
    """A run recording's workspace overlay: the section's reached pixels (coloured like the
    map's pictures) and ``meta/workspace``."""
    log_section(rec, view.section, _colors(view, view.section_values()), 0.5 * view.voxel)
    meta = {"summary": view.summary, "field": view.field, "plane": view.section.plane.label()}
    rec.log(META_WORKSPACE, rr.TextDocument(json.dumps(meta), media_type="text/plain"), static=True)


def blueprint(field: str = "branches") -> Any:
    """The layout: three 3D tabs (the voxels by the view's field, by manipulability, the
    section with the envelope and the robot), beside the cross-section image. The clouds
    share their points, so each tab shows one of them."""
    robot = ["+ world/robot/**"]
    views = rrb.Tabs(
        rrb.Spatial3DView(
            origin=WORLD, name=f"voxels: {field}", contents=[f"+ {VOXELS}/**", *robot]
        ),
        rrb.Spatial3DView(
            origin=WORLD,
            name="voxels: manipulability",
            contents=[f"+ {MANIPULABILITY_CLOUD}/**", *robot],
        ),
        rrb.Spatial3DView(
            origin=WORLD,
            name="section and envelope",
            contents=[f"+ {SECTION_POINTS}/**", f"+ {ENVELOPE}/**", *robot],
        ),
    )
    return rrb.Blueprint(
        rrb.Horizontal(
            views,
            rrb.Spatial2DView(origin="section", name="cross-section"),
            column_shares=[3, 2],
        ),
        collapse_panels=True,
    )


def write_workspace(view: WorkspaceView, path: str | Path) -> Path:
    """Write ``view`` to a Rerun ``.rrd`` file atomically (temp file + ``os.replace``).

    Raises:
        RecordingError: the file cannot be written.
    """
    path = Path(path)
    tmp = temp_path(path)
    try:
        os.close(os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666))
    except OSError as exc:
        raise RecordingError(f"{path}: cannot write the recording: {exc.strerror}") from None
    rec = rr.RecordingStream(APP_ID)
    try:
        rec.save(tmp, default_blueprint=blueprint(view.field))
        rec.send_recording_name(f"{view.robot} workspace")
        _log(rec, view)
        rec.flush()
        rec.disconnect()
        os.replace(tmp, path)
    except (RuntimeError, OSError) as exc:
        rec.disconnect()
        tmp.unlink(missing_ok=True)
        raise RecordingError(f"{path}: cannot write the recording ({exc})") from None
    except BaseException:
        rec.disconnect()
        tmp.unlink(missing_ok=True)
        raise
    return path
