"""The recording of a sweep: its figures against its parameters, one Rerun file.

Entities (the timeline ``variant`` is the variant's number):

- ``sweep/figures/<figure>``: ``Scalars`` over the variants (m, rad, s)
- ``sweep/parameters/<field>``: ``Scalars`` over the variants (numeric parameters)
- ``sweep/vs/<field>/<figure>``: static ``Points2D``, one point (parameter, figure) per
  variant: the figure against the parameter, one plot each
- ``meta/sweep``: static JSON: the summary

No per-step data of any variant is kept here (``record = true`` in the sweep file writes
each variant's own recording beside it).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from kinsim.recording.files import RecordingFile

TIMELINE = "variant"
FIGURES = ("max_tracking", "rms_tracking", "max_task", "max_consistency", "max_tracking_rot")


def _name(text: str) -> str:
    return str(rr.escape_entity_path_part(text))


def write_sweep_recording(
    path: Path, sweep: str, fields: Sequence[str], rows: Sequence[dict[str, Any]], summary: str
) -> Path:
    """Write the figures of ``rows`` (one per variant) against their ``fields``."""
    numeric = [
        f
        for f in fields
        if all(isinstance(r[f], int | float) and not isinstance(r[f], bool) for r in rows)
    ]
    views: list[Any] = [
        rrb.TimeSeriesView(origin="sweep/figures", name="figures by variant"),
        rrb.TimeSeriesView(origin="sweep/parameters", name="parameters by variant"),
    ]
    views += [
        rrb.Spatial2DView(origin=f"sweep/vs/{_name(f)}/{fig}", name=f"{fig} vs {f}")
        for f in numeric
        for fig in FIGURES[:3]
    ]
    blueprint = rrb.Blueprint(rrb.Grid(*views), collapse_panels=True)
    out = RecordingFile(path, blueprint)
    index = np.array([int(r["variant"]) for r in rows], dtype=np.int64)

    def log(rec: Any) -> None:
        rec.send_recording_name(f"sweep {sweep}")
        rec.log("meta/sweep", rr.TextDocument(summary, media_type="text/plain"), static=True)
        if not len(rows):
            return
        seq = [rr.TimeColumn(TIMELINE, sequence=index)]
        for fig in FIGURES:
            y = np.array([float(r[fig]) for r in rows])
            rec.send_columns(
                f"sweep/figures/{fig}", indexes=seq, columns=rr.Scalars.columns(scalars=y)
            )
        for f in numeric:
            x = np.array([float(r[f]) for r in rows])
            rec.send_columns(
                f"sweep/parameters/{_name(f)}", indexes=seq, columns=rr.Scalars.columns(scalars=x)
            )
            for fig in FIGURES:
                y = np.array([float(r[fig]) for r in rows])
                keep = np.isfinite(x) & np.isfinite(y)
                if not keep.any():
                    continue
                rec.log(
                    f"sweep/vs/{_name(f)}/{fig}",
                    rr.Points2D(
                        np.stack([x[keep], y[keep]], axis=1),
                        radii=[_radius(x[keep], y[keep])],
                        labels=[f"variant {int(i)}" for i in index[keep]],
                    ),
                    static=True,
                )

    out.run(log)
    return path


def _radius(x: np.ndarray, y: np.ndarray) -> float:
    """A point size visible at the plot's scale (its smaller extent over 100)."""
    span = min(float(np.ptp(x)) or 1.0, float(np.ptp(y)) or 1.0)
    return span / 100.0 if math.isfinite(span) and span > 0 else 0.01
