"""Workspace maps as Rerun recordings (a :class:`~kinsim.workspace.view.WorkspaceView`,
written as static entities; no kinematics here).

The default view is the section: its image with axes in metres, a colour key, the floor,
the envelope's edge and the robot at home; beside it the section in 3D (its pixels as a
flat slab, so the robot at home shows through), the floor, an explicit eye, and the
summary. The whole cloud of voxels is there too, hidden (toggle it in the blueprint
panel): drawn by default it is a solid ball that hides the robot and the section.

Entity paths (static; no timeline):

- ``world``: view coordinates (right-handed, z up)
- ``world/workspace``: the legend (``AnnotationContext``: class id = count, its label and
  colour) for the discrete fields (branches, orientations)
- ``world/workspace/voxels``: ``Points3D`` at the reached voxels' centres, coloured by the
  view's field (class ids = branch counts, labelled, when coloured by branches); hidden
- ``world/workspace/manipulability``: the same points coloured by the best manipulability;
  hidden
- ``world/workspace/envelope``: ``Points3D`` at the envelope voxels (grey); hidden
- ``world/workspace/section``: ``Points3D`` at the reached pixels of the cross-section
  (what a run's overlay draws too); hidden in the map's own view, which draws the slab
- ``world/workspace/slab``: ``Mesh3D``: the reached pixels of the section as flat squares
- ``world/workspace/outline``: ``LineStrips3D``: the reached region's edge in the plane
- ``world/floor``: ``Boxes3D``: the floor of the robot's scene at its height, flat
- ``world/robot``: ``LineStrips3D`` of the mechanism at home, ``world/robot/joints`` its
  joints as points, ``world/robot/pedestal`` the pedestal of an arm that stands on one
- ``section``: the legend again, for the 2D view; ``section/image``: the cross-section as
  an RGB image (row 0 at the top: highest ``v``; one image pixel per section pixel);
  ``section/classes``: the same pixels as a ``SegmentationImage`` of counts (hovering
  names them); ``section/key``: the colour key (swatches, labelled) and its title;
  ``section/axes``: axes, ticks and tick labels in metres; ``section/floor``,
  ``section/outline``, ``section/robot``: the floor line, the envelope's edge, the robot
  at home, projected onto the plane
- ``workspace/summary``: Markdown: the summary's figures and the legend, in words
- ``meta/workspace``: static JSON: the map's summary and the section's plane

A run's recording can carry the section too (:func:`log_overlay`, under
``world/workspace/section``).

Past the ~500-line guide on purpose: one recording, the workspace map's, whose section
image, key, 3D view and blueprint share its colours, ticks and entity paths.
"""

from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from kinsim.errors import RecordingError
from kinsim.model.mechanism import Mechanism
from kinsim.model.transforms import FloatArray
from kinsim.recording.colors import UNREACHED, count_colors, discrete_colors, measure_colors
from kinsim.recording.entities import APP_ID, WORLD, temp_path
from kinsim.workspace.section import Section, height_line, in_plane, outline, to_world
from kinsim.workspace.view import WorkspaceView

WORKSPACE = "world/workspace"
VOXELS = "world/workspace/voxels"
MANIPULABILITY_CLOUD = "world/workspace/manipulability"
ENVELOPE = "world/workspace/envelope"
SECTION_POINTS = "world/workspace/section"
SLAB = "world/workspace/slab"
OUTLINE_3D = "world/workspace/outline"
FLOOR = "world/floor"
ROBOT = "world/robot"
ROBOT_JOINTS = "world/robot/joints"
PEDESTAL = "world/robot/pedestal"
SECTION = "section"
SECTION_IMAGE = "section/image"
SECTION_CLASSES = "section/classes"
SECTION_KEY = "section/key"
SECTION_AXES = "section/axes"
SECTION_FLOOR = "section/floor"
SECTION_OUTLINE = "section/outline"
SECTION_ROBOT = "section/robot"
SUMMARY = "workspace/summary"
META_WORKSPACE = "meta/workspace"

HIDDEN = (VOXELS, MANIPULABILITY_CLOUD, ENVELOPE, SECTION_POINTS)
"""Entities in the 3D view that start hidden (toggled on in the blueprint panel)."""

ROBOT_COLOR = (230, 90, 40)
FLOOR_COLOR = (150, 105, 60)
"""The floor line (2D, PNG) and the floor's edge (3D): brown, unlike any viridis colour."""
FLOOR_FILL = (120, 120, 125, 150)
OUTLINE_COLOR = (20, 20, 20)
AXES_COLOR = (200, 200, 200)


def floor_z(mech: Mechanism | None) -> float | None:
    """The height [m] of the floor of ``mech``'s scene (the MuJoCo scene's floor, its rig's
    :meth:`~kinsim.physics.rig.Rig.floor`: under a serial arm's pedestal or own base, z = 0
    for a linkage); None without a mechanism."""
    if mech is None:
        return None
    from kinsim.physics.rigs import rig_for  # loads MuJoCo: only when a picture is drawn

    return rig_for(mech).floor()


@dataclass(frozen=True)
class KeyEntry:
    """One line of a colour key: the label and its colour."""

    label: str
    color: tuple[int, int, int]


def key_title(view: WorkspaceView) -> str:
    """What the colours count or measure, with the unit."""
    if view.field == "branches":
        return "IK branches reaching the voxel [count]"
    if view.field == "orientations":
        return f"{view.oriented_label} [count]"
    return "best manipulability (Yoshikawa, sqrt det J J^T)"


def _ticks(levels: int) -> list[int]:
    if levels <= 16:
        return list(range(1, levels + 1))
    return [int(t) for t in np.unique(np.linspace(1, levels, 9).round())]


def _count_label(view: WorkspaceView, k: int) -> str:
    if view.field == "branches":
        return f"{k} branch{'es' if k != 1 else ''}"
    if view.oriented_label.startswith("IK branches"):
        return f"{k} branch{'es' if k != 1 else ''} with the orientation"
    return f"{k} orientation{'s' if k != 1 else ''}"


def key_entries(view: WorkspaceView) -> list[KeyEntry]:
    """The colour key: one entry per count shown (every count up to 16) for the discrete
    fields, six values from 0 to the best for manipulability."""
    if view.field == "manipulability":
        values = np.linspace(0.0, view.measure_top, 6)
        rgb = measure_colors(values, view.measure_top)
        return [
            KeyEntry(f"{v:.3g}", (int(c[0]), int(c[1]), int(c[2])))
            for v, c in zip(values[::-1], rgb[::-1], strict=True)
        ]
    table = discrete_colors(view.levels)
    return [
        KeyEntry(_count_label(view, k), (int(table[k][0]), int(table[k][1]), int(table[k][2])))
        for k in reversed(_ticks(view.levels))
    ]


def annotation(view: WorkspaceView) -> Any:
    """The legend as an ``AnnotationContext`` (class id = count, 0 = unreached), or None
    for a continuous field."""
    if view.field == "manipulability":
        return None
    table = discrete_colors(view.levels)
    infos = [(0, "unreached", UNREACHED)] + [
        (k, _count_label(view, k), tuple(int(c) for c in table[k]))
        for k in range(1, view.levels + 1)
    ]
    return rr.AnnotationContext(infos)


def _colors(view: WorkspaceView, values: np.ndarray) -> np.ndarray:
    if view.field == "manipulability":
        return measure_colors(values, view.measure_top)
    return count_colors(np.where(values > 0, values, -1), view.levels)


def section_rgb(view: WorkspaceView) -> np.ndarray:
    """``(H, W, 3)`` uint8 image of the section, row 0 at the top (highest ``v``)."""
    return np.ascontiguousarray(_colors(view, view.section_values())[::-1])


def _px(sec: Section, uv: FloatArray) -> FloatArray:
    """Image coordinates (x right, y down; one unit a pixel, ``(0, 0)`` the image's top
    left corner) of in-plane coordinates ``uv`` [m]."""
    u_lo, _, _, v_hi = sec.extent
    q = np.asarray(uv, dtype=float)
    return np.stack([(q[..., 0] - u_lo) / sec.pixel, (v_hi - q[..., 1]) / sec.pixel], axis=-1)


def nice_ticks(lo: float, hi: float) -> FloatArray:
    """Round tick values [m] within ``lo .. hi``: 4 to 10 of them, steps 1, 2, 2.5 or 5
    times a power of ten."""
    span = max(hi - lo, 1e-9)
    top = math.floor(math.log10(span))
    for exp in range(top - 1, top + 2):
        for m in (1.0, 2.0, 2.5, 5.0):
            step = m * 10.0**exp
            ticks = step * np.arange(math.ceil(lo / step - 1e-9), math.floor(hi / step + 1e-9) + 1)
            if len(ticks) <= 10:
                return np.round(ticks, 12) + 0.0
    return np.array([lo, hi])


def _log_section_2d(rec: Any, view: WorkspaceView, floor: float | None) -> None:
    """The section's 2D view: the image, its class ids, the key, the axes, the floor, the
    envelope's edge and the robot at home, in image coordinates."""
    sec = view.section
    h, w = sec.reachable.shape
    values = view.section_values()
    line = max(h, w) / 200.0  # line widths scale with the image: one pixel is a voxel
    rec.log(SECTION_IMAGE, rr.Image(section_rgb(view), draw_order=-20.0), static=True)
    if view.field != "manipulability":
        ids = np.where(values > 0, values, 0).astype(np.uint16)[::-1]
        rec.log(
            SECTION_CLASSES,
            rr.SegmentationImage(np.ascontiguousarray(ids), opacity=0.0, draw_order=-10.0),
            static=True,
        )
    # The colour key right of the image: a column of swatches (an RGBA image, a gap of
    # transparent rows between them) with their labels beside, its title above, and below
    # it the lines drawn over the section, on a patch of the unreached colour.
    entries = key_entries(view)
    size = max(1.0, min(0.08 * h, 0.7 * h / max(len(entries), 1)))
    x0, y0 = w + 0.06 * w, 0.08 * h
    rows = np.zeros((5 * len(entries), 1, 4), dtype=np.uint8)
    for k, e in enumerate(entries):
        rows[5 * k : 5 * k + 4, 0] = (*e.color, 255)
    swatches = f"{SECTION_KEY}/swatches"
    rec.log(
        swatches,
        rr.Transform3D(translation=(x0, y0, 0.0), scale=(size, 0.25 * size, 1.0)),
        static=True,
    )
    rec.log(swatches, rr.Image(rows, color_model="RGBA", draw_order=10.0), static=True)
    centres = y0 + 1.25 * size * np.arange(len(entries)) + 0.5 * size
    lines_top = y0 + 1.25 * size * len(entries) + 0.5 * size
    samples = [("robot at home", ROBOT_COLOR), ("envelope's edge", OUTLINE_COLOR)]
    if floor is not None and height_line(sec, floor) is not None:
        samples.append(("floor", FLOOR_COLOR))
    patch = f"{SECTION_KEY}/lines"
    ys = lines_top + 1.25 * size * np.arange(len(samples)) + 0.5 * size
    rec.log(
        patch,
        rr.Transform3D(
            translation=(x0 - 0.15 * size, lines_top, 0.0),
            scale=(1.3 * size, 1.25 * size * len(samples) - 0.25 * size, 1.0),
        ),
        static=True,
    )
    rec.log(
        patch, rr.Image(np.full((1, 1, 3), UNREACHED, dtype=np.uint8), draw_order=10.0), static=True
    )
    rec.log(
        f"{SECTION_KEY}/line_samples",
        rr.LineStrips2D(
            [np.array([(x0, y), (x0 + size, y)]) for y in ys],
            radii=[line * r for r in (1.0, 0.4, 0.8)][: len(samples)],
            colors=[c for _, c in samples],
            draw_order=45.0,
        ),
        static=True,
    )
    # A point's label hangs centred below it: the points sit right of the swatches and a
    # little above their centres, so each label reads beside its swatch.
    rec.log(
        f"{SECTION_KEY}/labels",
        rr.Points2D(
            [(x0 + 2.7 * size, y - 0.3 * size) for y in [*centres, *ys]],
            radii=0.01,
            colors=AXES_COLOR,
            labels=[e.label for e in entries] + [n for n, _ in samples],
            show_labels=True,
        ),
        static=True,
    )
    rec.log(
        f"{SECTION_KEY}/title",
        rr.Points2D(
            [(x0 + 2.5 * size, y0 - 0.9 * size)],
            radii=0.01,
            labels=[key_title(view)],
            show_labels=True,
            colors=AXES_COLOR,
        ),
        static=True,
    )
    # Axes in metres along the image's bottom and left edges, ticks outward.
    u_lo, u_hi, v_lo, v_hi = sec.extent
    tick = 0.015 * max(h, w)
    strips = [np.array([(0.0, h), (w, h)]), np.array([(0.0, 0.0), (0.0, h)])]
    labels, spots = [], []
    for t in nice_ticks(u_lo, u_hi):
        x = (t - u_lo) / sec.pixel
        strips.append(np.array([(x, h), (x, h + tick)]))
        labels.append(f"{t:g}")
        spots.append((x, h + 3.0 * tick))
    for t in nice_ticks(v_lo, v_hi):
        y = (v_hi - t) / sec.pixel
        strips.append(np.array([(0.0, y), (-tick, y)]))
        labels.append(f"{t:g}")
        spots.append((-4.0 * tick, y))
    names = sec.plane.axis_names()
    labels += [names[0], names[1]]
    spots += [(0.5 * w, h + 7.0 * tick), (-4.0 * tick, -3.0 * tick)]
    rec.log(
        f"{SECTION_AXES}/lines",
        rr.LineStrips2D(strips, radii=0.1 * tick, colors=AXES_COLOR, draw_order=20.0),
        static=True,
    )
    rec.log(
        f"{SECTION_AXES}/labels",
        rr.Points2D(spots, radii=0.01, colors=AXES_COLOR, labels=labels, show_labels=True),
        static=True,
    )
    edge = outline(sec)
    if len(edge):
        rec.log(
            SECTION_OUTLINE,
            rr.LineStrips2D(
                list(_px(sec, edge)), radii=0.06, colors=OUTLINE_COLOR, draw_order=25.0
            ),
            static=True,
        )
    floor_line = None if floor is None else height_line(sec, floor)
    if floor_line is not None:
        rec.log(
            SECTION_FLOOR,
            rr.LineStrips2D(
                [_px(sec, floor_line)],
                radii=0.8 * line,
                colors=FLOOR_COLOR,
                labels=[f"floor z = {floor:.3g} m"],
                show_labels=False,
                draw_order=30.0,
            ),
            static=True,
        )
        ends = _px(sec, floor_line)
        left = ends[np.argmin(ends[:, 0])]
        rec.log(
            f"{SECTION_FLOOR}/label",
            rr.Points2D(
                [(left[0] + 0.12 * w, left[1] - 0.07 * h)],
                radii=0.01,
                colors=AXES_COLOR,
                labels=[f"floor z = {floor:.3g} m"],
                show_labels=True,
            ),
            static=True,
        )
    strips_2d = [_px(sec, in_plane(sec, s)) for s in view.skeleton]
    rec.log(
        SECTION_ROBOT,
        rr.LineStrips2D(
            strips_2d,
            radii=line,
            colors=ROBOT_COLOR,
            labels=["robot at home"] * len(strips_2d),
            show_labels=False,
            draw_order=40.0,
        ),
        static=True,
    )
    rec.log(
        f"{SECTION_ROBOT}/joints",
        rr.Points2D(np.vstack(strips_2d), radii=1.5 * line, colors=(40, 40, 40), draw_order=41.0),
        static=True,
    )


def _slab(sec: Section, colors: np.ndarray) -> Any:
    """The reached pixels of ``sec`` as flat squares in the plane (``colors`` ``(H, W, 3)``)."""
    i, j = np.nonzero(sec.reachable)
    half = 0.5 * sec.pixel
    uc, vc = sec.u0 + j * sec.pixel, sec.v0 + i * sec.pixel
    corners = np.stack(
        [
            np.stack([uc - half, vc - half], -1),
            np.stack([uc + half, vc - half], -1),
            np.stack([uc + half, vc + half], -1),
            np.stack([uc - half, vc + half], -1),
        ],
        1,
    )
    verts = to_world(sec, corners).reshape(-1, 3)
    base = 4 * np.arange(len(i), dtype=np.uint32)[:, None]
    tri = np.concatenate([base + [0, 1, 2], base + [0, 2, 3]]).astype(np.uint32)
    rgb = np.repeat(colors[i, j], 4, axis=0)
    return rr.Mesh3D(vertex_positions=verts, triangle_indices=tri, vertex_colors=rgb)


def map_box(view: WorkspaceView, floor: float | None) -> tuple[FloatArray, FloatArray]:
    """The box [m] the 3D view frames: the reached voxels, the robot, and the floor's
    height."""
    pts = [view.points, *view.skeleton]
    if not len(view.points):
        pts.append(np.zeros((1, 3)))
    allp = np.concatenate(pts)
    lo, hi = allp.min(axis=0) - view.voxel, allp.max(axis=0) + view.voxel
    if floor is not None:
        lo[2], hi[2] = min(lo[2], floor), max(hi[2], floor)
    return lo, hi


HALF_FIELD_OF_VIEW = math.radians(25.0)
"""Half the vertical field of view the eye fits the map in (the viewer's is 27.5 deg)."""
VIEW_ASPECT = 1.3
"""Width over height the map is fitted to (the layout's 3D view is about 1.3)."""


def eye(view: WorkspaceView, floor: float | None) -> tuple[FloatArray, FloatArray]:
    """``(position, look_target)`` [m] of the 3D eye: on the side of the section's plane
    the robot stands (above a horizontal one), turned a little and raised, at the least
    distance that keeps every corner of :func:`map_box` in view (:data:`VIEW_ASPECT`)."""
    lo, hi = map_box(view, floor)
    centre = 0.5 * (lo + hi)
    n = np.array(view.section.plane.normal)
    offset = float(np.mean(np.concatenate(view.skeleton) @ n - np.dot(view.section.plane.point, n)))
    up = np.array([0.0, 0.0, 1.0])
    if abs(n[2]) > 0.9:
        side = 1.0 if n[2] > 0 else -1.0
        direction = side * n + np.array([0.35, -0.6, 0.0])
    else:
        side = -1.0 if offset < -1e-6 else 1.0
        across = np.cross(up, n)
        across /= np.linalg.norm(across)
        direction = side * n + 0.45 * across * side + 0.5 * up
    direction /= np.linalg.norm(direction)
    corners = np.array(
        [[a, b, c] for a in (lo[0], hi[0]) for b in (lo[1], hi[1]) for c in (lo[2], hi[2])]
    )
    rel = corners - centre
    sight = -direction
    right = np.cross(sight, up)
    if np.linalg.norm(right) < 1e-9:
        right = np.array([1.0, 0.0, 0.0])
    right /= np.linalg.norm(right)
    top = np.cross(right, sight)
    tan = math.tan(HALF_FIELD_OF_VIEW)
    need = np.maximum(np.abs(rel @ top), np.abs(rel @ right) / VIEW_ASPECT) / tan
    distance = float(np.max(need - rel @ sight))
    return centre + distance * direction, centre


def summary_markdown(view: WorkspaceView, floor: float | None) -> str:
    """The summary's figures and the legend, in words."""
    s = view.summary
    lines = [f"## {view.robot} workspace", ""]
    if "volume_m3" in s:
        lines.append(f"- reachable volume: **{s['volume_m3']:.4g} m^3**")
    else:
        lines.append(f"- reachable area: **{s['area_m2']:.4g} m^2**")
    lines += [
        f"- max reach: {s['max_reach_m']:.4f} m (closest {s['min_reach_m']:.4f} m)",
        f"- {s['samples']:,} samples ({s['method']}), voxel {view.voxel * 1e3:.3g} mm, "
        f"{s['reachable_voxels']:,} voxels reached, {s['pinholes']:,} pinholes",
        f"- best manipulability: {s['best_measure']:.4g}",
    ]
    fractions = s.get("branch_fractions")
    if fractions:
        shares = ", ".join(f"{k}: {100.0 * v:.1f}%" for k, v in fractions.items())
        lines.append(f"- IK branches, share of the voxels: {shares}")
    if floor is not None:
        lines.append(f"- floor of the robot's scene: z = {floor:.4g} m")
    lines += [
        f"- section {view.section.plane.label()}: {view.section.area:.4g} m^2 reached",
        "",
        f"### legend: {key_title(view)}",
        "",
        "| colour | meaning |",
        "|---|---|",
    ]
    lines += [
        f"| #{e.color[0]:02x}{e.color[1]:02x}{e.color[2]:02x} | {e.label} |"
        for e in key_entries(view)
    ]
    lines += [
        "| #ebebeb | not reached |",
        "| orange line | the robot at home |",
        "| black line | the edge of the reached region (envelope) |",
        "| brown | the floor |",
        "",
        "The 3D view shows the section's slab; the whole cloud (voxels, manipulability, "
        "envelope) is in the blueprint panel, hidden: toggle its eye to show it.",
    ]
    return "\n".join(lines)


def _log(rec: Any, view: WorkspaceView) -> None:
    rec.log(WORLD, rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
    floor = floor_z(view.mechanism)
    radius = 0.5 * view.voxel
    legend = annotation(view)
    if legend is not None:
        rec.log(WORKSPACE, legend, static=True)
        rec.log(SECTION, legend, static=True)
    if view.field == "branches" and view.branches is not None:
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
    sec = view.section
    colors = _colors(view, view.section_values())
    if sec.reachable.any():
        rec.log(SLAB, _slab(sec, colors), static=True)
    edge = outline(sec)
    if len(edge):
        rec.log(
            OUTLINE_3D,
            rr.LineStrips3D(
                list(to_world(sec, edge)), radii=0.06 * view.voxel, colors=OUTLINE_COLOR
            ),
            static=True,
        )
    if floor is not None:
        lo, hi = map_box(view, floor)
        half = 0.5 * (hi - lo)[:2] + 0.1
        centre = 0.5 * (hi + lo)
        rec.log(
            FLOOR,
            rr.Boxes3D(
                centers=[(centre[0], centre[1], floor)],
                half_sizes=[(half[0], half[1], 0.0)],
                colors=[FLOOR_FILL],
                fill_mode="solid",
                labels=[f"floor z = {floor:.3g} m"],
                show_labels=False,
            ),
            static=True,
        )
    scale = max(view.voxel, 0.01)
    rec.log(
        ROBOT,
        rr.LineStrips3D(view.skeleton, radii=0.5 * scale, colors=ROBOT_COLOR),
        static=True,
    )
    rec.log(
        ROBOT_JOINTS,
        rr.Points3D(np.vstack(view.skeleton), radii=0.75 * scale, colors=(40, 40, 40)),
        static=True,
    )
    pedestal = None
    if view.mechanism is not None:
        from kinsim.physics.rigs import rig_for  # loads MuJoCo: only when a picture is drawn

        pedestal = rig_for(view.mechanism).pedestal()
    if floor is not None and pedestal is not None:
        # The pedestal the arm stands on in its scene, from the floor to frame 0.
        axis, radius = pedestal
        rec.log(
            PEDESTAL,
            rr.LineStrips3D([axis], radii=radius, colors=(92, 97, 107)),
            static=True,
        )
    _log_section_2d(rec, view, floor)
    rec.log(
        SUMMARY,
        rr.TextDocument(summary_markdown(view, floor), media_type="text/markdown"),
        static=True,
    )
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


def blueprint(view: WorkspaceView | None = None) -> Any:
    """The layout: the section (image, key, axes, floor, robot) beside the 3D view (the
    section's slab, the floor, the robot at home, the whole cloud hidden) above the
    summary. ``view`` frames the 3D eye and the 2D bounds (None: the viewer's own)."""
    floor = None if view is None else floor_z(view.mechanism)
    eye_controls = None
    bounds = None
    name_2d = "section"
    name_3d = "section in 3D, floor, robot at home"
    if view is not None:
        position, target = eye(view, floor)
        eye_controls = rrb.EyeControls3D(
            position=tuple(float(x) for x in position),
            look_target=tuple(float(x) for x in target),
            eye_up=(0.0, 0.0, 1.0),
        )
        h, w = view.section.reachable.shape
        bounds = rrb.VisualBounds2D(x_range=(-0.16 * w, 1.75 * w), y_range=(-0.1 * h, 1.22 * h))
        name_2d = f"{view.robot}: section {view.section.plane.label()}, {view.field}"
    grid = (
        None
        if floor is None
        else rrb.LineGrid3D(plane=rr.components.Plane3D.XY.with_distance(floor))
    )
    section_2d = rrb.Spatial2DView(origin=SECTION, name=name_2d, visual_bounds=bounds)
    space = rrb.Spatial3DView(
        origin=WORLD,
        name=name_3d,
        contents=["+ world/**"],
        overrides={path: rrb.EntityBehavior(visible=False) for path in HIDDEN},
        eye_controls=eye_controls,
        line_grid=grid,
    )
    return rrb.Blueprint(
        rrb.Horizontal(
            section_2d,
            rrb.Vertical(
                space,
                rrb.TextDocumentView(origin=SUMMARY, name="summary and legend"),
                row_shares=[3, 2],
            ),
            column_shares=[5, 4],
        ),
        collapse_panels=True,
    )


def write_workspace(view: WorkspaceView, path: str | Path) -> Path:
    """Write ``view`` to a Rerun ``.rrd`` file atomically (temp file + ``os.replace``).

    The recording is encoded in memory (a few MB) and written by Python, not by Rerun's
    file sink: on a disk too full for its first bytes that sink's ``save`` waited forever
    for a writer thread that had already stopped (kinsim hung, SIGTERM unheard).

    Raises:
        RecordingError: the file cannot be written (the temporary file is removed).
    """
    path = Path(path)
    tmp = temp_path(path)
    try:
        fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)
    except OSError as exc:
        raise RecordingError(f"{path}: cannot write the recording: {exc.strerror}") from None
    rec = rr.RecordingStream(APP_ID)
    try:
        try:
            stream = rr.binary_stream(recording=rec)
            rec.send_blueprint(blueprint(view), make_active=False, make_default=True)
            rec.send_recording_name(f"{view.robot} workspace")
            _log(rec, view)
            rec.flush()
            data = stream.read() or b""
            rec.disconnect()
            data += stream.read(flush=False) or b""
            left = memoryview(data)
            while left:
                left = left[os.write(fd, left) :]
        finally:
            os.close(fd)
        os.replace(tmp, path)
    except (RuntimeError, OSError) as exc:
        rec.disconnect()
        tmp.unlink(missing_ok=True)
        why = getattr(exc, "strerror", None) or exc
        raise RecordingError(
            f"{path}: cannot write the recording ({why}); nothing was written"
        ) from None
    except BaseException:
        rec.disconnect()
        tmp.unlink(missing_ok=True)
        raise
    return path
