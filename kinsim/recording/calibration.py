"""A calibration's recording: the residual vectors before and after at each measured
configuration, the robot, and the report.

Entity paths (the timeline ``measurement`` is the row number, from 0):

- ``calibration/robot``: static ``LineStrips3D`` of the calibrated robot's DH frame origins
  at its ready (else zero) pose, and ``Points3D`` at its joints
- ``calibration/measured``: static ``Points3D``, the measured tool positions [m]
- ``calibration/residual/before``, ``calibration/residual/after``: static ``Arrows3D``
  from where the nominal (calibrated) table puts the tool to where it was measured,
  magnified by the factor the report names (sub-millimetre vectors are invisible at the
  scale of an arm), before in red, after in green
- ``residuals/before``, ``residuals/after``: ``Scalars`` [mm], the residual length of each
  measurement on the ``measurement`` timeline
- ``rotation_residuals/before``, ``rotation_residuals/after``: ``Scalars`` [deg], the
  residual rotation angle of each measurement (only where orientation is measured)
- ``meta/report``: static Markdown: the report, the magnification

The arrays arrive finished (:class:`~kinsim.calibration.result.Calibration`); nothing is
computed here but their drawing.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from kinsim.calibration.result import Calibration
from kinsim.ik.robot import Robot
from kinsim.recording.files import RecordingFile

TIMELINE = "measurement"
ROBOT = "calibration/robot"
MEASURED = "calibration/measured"
BEFORE = "calibration/residual/before"
AFTER = "calibration/residual/after"
PLOT_BEFORE = "residuals/before"
PLOT_AFTER = "residuals/after"
ROT_BEFORE = "rotation_residuals/before"
ROT_AFTER = "rotation_residuals/after"
REPORT = "meta/report"
RED = (230, 60, 50, 255)
GREEN = (40, 190, 90, 255)
SHARE = 0.15
"""The longest magnified residual before calibration, as a share of the robot's reach."""


def magnification(longest: float, reach: float) -> float:
    """A round factor (1, 2 or 5 times a power of ten) that makes ``longest`` [m] about
    :data:`SHARE` of ``reach`` [m]."""
    if longest <= 0.0 or reach <= 0.0:
        return 1.0
    raw = SHARE * reach / longest
    power = 10.0 ** math.floor(math.log10(raw))
    for step in (5.0, 2.0, 1.0):
        if step * power <= raw:
            return step * power
    return power


def _pose(robot: Robot) -> np.ndarray:
    ready = np.array(robot.table.ready, dtype=float)
    return ready if ready.size == robot.dof else np.zeros(robot.dof)


def _log(rec: Any, robot: Robot, cal: Calibration, lines: Sequence[str], factor: float) -> None:
    rec.log("calibration", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
    calibrated = Robot(cal.table)
    frames = calibrated.fk_all(_pose(robot))[:, :3, 3]
    tool = calibrated.fk(_pose(robot))[:3, 3]
    chain = np.vstack([frames, tool])
    rec.log(
        ROBOT,
        rr.LineStrips3D([chain], colors=[(170, 170, 190, 255)], radii=[0.008]),
        static=True,
    )
    rec.log(
        f"{ROBOT}/joints", rr.Points3D(frames, radii=0.015, colors=[(120, 120, 150)]), static=True
    )
    measured = np.asarray(cal.measured)
    rec.log(MEASURED, rr.Points3D(measured, radii=0.006, colors=[(235, 235, 235)]), static=True)
    for path, res, color in (
        (BEFORE, cal.position_before, RED),
        (AFTER, cal.position_after, GREEN),
    ):
        vec = np.asarray(res) * factor
        rec.log(
            path,
            rr.Arrows3D(origins=measured - vec, vectors=vec, colors=[color], radii=0.003),
            static=True,
        )
    index = np.arange(cal.measurements)
    for path, res in ((PLOT_BEFORE, cal.position_before), (PLOT_AFTER, cal.position_after)):
        rec.send_columns(
            path,
            indexes=[rr.TimeColumn(TIMELINE, sequence=index)],
            columns=rr.Scalars.columns(scalars=np.linalg.norm(res, axis=1) * 1e3),
        )
    rec.log(PLOT_BEFORE, rr.SeriesLines(colors=[RED[:3]], names=["before [mm]"]), static=True)
    rec.log(PLOT_AFTER, rr.SeriesLines(colors=[GREEN[:3]], names=["after [mm]"]), static=True)
    if cal.orientation:
        for path, ang, color, label in (
            (ROT_BEFORE, cal.rotation_before, RED, "before [deg]"),
            (ROT_AFTER, cal.rotation_after, GREEN, "after [deg]"),
        ):
            rec.send_columns(
                path,
                indexes=[rr.TimeColumn(TIMELINE, sequence=index)],
                columns=rr.Scalars.columns(scalars=np.degrees(ang)),
            )
            rec.log(path, rr.SeriesLines(colors=[color[:3]], names=[label]), static=True)
    text = "\n".join(
        [
            f"# {cal.robot} calibration",
            "",
            f"Residual vectors at the {cal.measurements} measured configurations, from the "
            f"model's tool to the measured one, **magnified {factor:g}x**: before "
            "calibration in red, after in green.",
            "",
            "```",
            *lines,
            "```",
        ]
    )
    rec.log(REPORT, rr.TextDocument(text, media_type=rr.MediaType.MARKDOWN), static=True)


def blueprint(orientation: bool = False) -> Any:
    """The 3D residuals beside the report above the per-measurement residual plots."""
    plots = [rrb.TimeSeriesView(origin="residuals", name="residual per measurement [mm]")]
    if orientation:
        plots.append(
            rrb.TimeSeriesView(origin="rotation_residuals", name="rotation residual [deg]")
        )
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Spatial3DView(origin="calibration", name="residual vectors (magnified)"),
            rrb.Vertical(
                rrb.TextDocumentView(origin=REPORT, name="report"),
                *plots,
                row_shares=[3] + [2] * len(plots),
            ),
            column_shares=[3, 2],
        ),
        collapse_panels=True,
    )


def write_calibration(
    robot: Robot, cal: Calibration, lines: Sequence[str], path: str | Path
) -> Path:
    """Write the calibration's recording to ``path`` atomically.

    Args:
        robot: The nominal robot.
        cal: The calibration.
        lines: The report's text lines.
        path: The ``.rrd`` file.

    Raises:
        RecordingError: the file cannot be written.
    """
    path = Path(path)
    longest = float(np.max(np.linalg.norm(cal.position_before, axis=1), initial=0.0))
    factor = magnification(longest, robot.reach)
    out = RecordingFile(path, blueprint(cal.orientation))
    out.run(lambda rec: rec.send_recording_name(f"{cal.robot} calibration"), finish=False)
    out.run(lambda rec: _log(rec, robot, cal, lines, factor))
    return path
