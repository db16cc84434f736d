"""A workspace cross-section as a PNG: axes in metres, a colour bar naming its quantity and
unit, the mechanism at home projected onto the plane, the envelope's edge outlined, the
floor of the robot's scene where the plane cuts it, a key of the lines. matplotlib (its Agg
canvas, no display) is imported only here, when a figure is drawn."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import numpy as np

from kinsim.errors import RecordingError
from kinsim.recording.colors import UNREACHED, colormap, discrete_colors
from kinsim.recording.entities import temp_path
from kinsim.recording.workspace import FLOOR_COLOR, ROBOT_COLOR, floor_z, key_title
from kinsim.workspace.section import height_line
from kinsim.workspace.view import WorkspaceView

DPI = 120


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
        ax.plot([], [], color="k", lw=0.6, label="envelope's edge")
    u, v = sec.plane.basis()
    origin = np.array(sec.plane.point)
    robot = _hex(ROBOT_COLOR)
    for k, strip in enumerate(view.skeleton):
        rel = strip - origin
        name = "robot at home" if k == 0 else None
        ax.plot(rel @ u, rel @ v, "-o", color=robot, lw=2.0, ms=3.5, label=name)
    u_lo, u_hi, v_lo, v_hi = sec.extent
    floor = floor_z(view.mechanism)
    line = None
    if floor is not None:
        # The floor line runs across the whole picture, which grows to hold it.
        pad = 10.0 * sec.pixel
        line = height_line(sec, floor, (u_lo - pad, u_hi + pad, v_lo - pad, v_hi + pad))
    if line is not None:
        ax.plot(
            line[:, 0],
            line[:, 1],
            "-",
            color=_hex(FLOOR_COLOR),
            lw=2.2,
            label=f"floor z = {floor:.3g} m",
        )
        u_lo, u_hi = min(u_lo, float(line[:, 0].min())), max(u_hi, float(line[:, 0].max()))
        v_lo = min(v_lo, float(line[:, 1].min()) - 2.0 * sec.pixel)
        v_hi = max(v_hi, float(line[:, 1].max()) + 2.0 * sec.pixel)
    bar = fig.colorbar(image, ax=ax, ticks=ticks, shrink=0.85)
    bar.set_label(key_title(view))
    names = sec.plane.axis_names()
    ax.set_xlabel(names[0])
    ax.set_ylabel(names[1])
    ax.set_aspect("equal")
    ax.set_xlim(sec.extent[0], sec.extent[1])
    ax.set_ylim(min(sec.extent[2], v_lo), max(sec.extent[3], v_hi))
    ax.legend(loc="upper left", fontsize=8, framealpha=0.85)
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


def _hex(rgb: tuple[int, int, int]) -> str:
    return "#{:02x}{:02x}{:02x}".format(*rgb)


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
