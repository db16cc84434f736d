"""A workspace cross-section as a PNG: axes in metres, a colour bar, the mechanism at home
projected onto the plane, the envelope's edge outlined. matplotlib (its Agg canvas, no
display) is imported only here, when a figure is drawn."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import numpy as np

from kinsim.errors import RecordingError
from kinsim.recording.colors import UNREACHED, colormap, discrete_colors
from kinsim.recording.entities import temp_path
from kinsim.workspace.view import WorkspaceView

DPI = 120


def _labels(view: WorkspaceView) -> str:
    if view.field == "branches":
        return "IK branches reaching the voxel"
    if view.field == "orientations":
        return view.oriented_label
    return "best manipulability"


def _draw(view: WorkspaceView) -> Any:
    # matplotlib is heavy: imported when a figure is drawn. The figure gets its own Agg
    # canvas (no display needed), and the user's pyplot backend is left as it was.
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.colors import BoundaryNorm, ListedColormap, Normalize
    from matplotlib.figure import Figure

    sec = view.section
    values = view.section_values()
    fig = Figure(figsize=(7.5, 6.0), dpi=DPI)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    ax.set_facecolor((UNREACHED[0] / 255.0, UNREACHED[1] / 255.0, UNREACHED[2] / 255.0))
    if view.field == "manipulability":
        cmap = colormap()
        norm: Any = Normalize(0.0, view.measure_top)
        shown = np.ma.masked_invalid(values)
        ticks = None
    else:
        cmap = ListedColormap(discrete_colors(view.levels)[1:] / 255.0)
        norm = BoundaryNorm(np.arange(0.5, view.levels + 1.0), cmap.N)
        shown = np.ma.masked_less(values, 1)
        ticks = _ticks(view.levels)
    image = ax.imshow(
        shown, origin="lower", extent=sec.extent, cmap=cmap, norm=norm, interpolation="nearest"
    )
    if sec.reachable.any() and min(sec.reachable.shape) > 1:
        h, w = sec.reachable.shape
        uu = sec.u0 + sec.pixel * np.arange(w)
        vv = sec.v0 + sec.pixel * np.arange(h)
        ax.contour(uu, vv, sec.reachable.astype(float), levels=[0.5], colors="k", linewidths=0.6)
    u, v = sec.plane.basis()
    origin = np.array(sec.plane.point)
    for strip in view.skeleton:
        rel = strip - origin
        ax.plot(rel @ u, rel @ v, "-o", color="#e65a28", lw=2.0, ms=3.5, label=None)
    bar = fig.colorbar(image, ax=ax, ticks=ticks, shrink=0.85)
    bar.set_label(_labels(view))
    names = sec.plane.axis_names()
    ax.set_xlabel(names[0])
    ax.set_ylabel(names[1])
    ax.set_aspect("equal")
    ax.set_xlim(sec.extent[0], sec.extent[1])
    ax.set_ylim(sec.extent[2], sec.extent[3])
    s = view.summary
    measure = f"{s['volume_m3']:.3g} m^3" if "volume_m3" in s else f"area {s['area_m2']:.3g} m^2"
    ax.set_title(
        f"{view.robot} workspace, section {sec.plane.label()}\n"
        f"{s['samples']:,} samples, voxel {view.voxel * 1e3:.3g} mm, {measure}, "
        f"max reach {s['max_reach_m']:.4g} m",
        fontsize=10,
    )
    ax.grid(True, lw=0.3, alpha=0.5)
    return fig


def _ticks(levels: int) -> list[int]:
    if levels <= 16:
        return list(range(1, levels + 1))
    return [int(t) for t in np.unique(np.linspace(1, levels, 9).round())]


def write_section_png(view: WorkspaceView, path: str | Path) -> Path:
    """Draw the cross-section of ``view`` into a PNG file, atomically.

    Raises:
        RecordingError: the file cannot be written.
    """
    path = Path(path)
    fig = _draw(view)
    tmp = temp_path(path)
    try:
        with open(tmp, "xb") as fh:
            fig.savefig(fh, format="png", dpi=DPI)
        os.replace(tmp, path)
    except OSError as exc:
        tmp.unlink(missing_ok=True)
        raise RecordingError(f"{path}: cannot write the figure: {exc.strerror or exc}") from None
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    return path
