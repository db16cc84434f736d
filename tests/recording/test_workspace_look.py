"""Workspace pictures looked at: what the PNG and the recording promise a reader is there,
checked by the PNG's pixels and matplotlib's own artists, and by the recording read back
(its entities and its blueprint)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from rerun.chunk import RrdReader

import kinsim
from kinsim.jobs.workspace import workspace_job
from kinsim.physics.serial_dress import stand
from kinsim.recording import figure
from kinsim.recording import workspace as rw
from kinsim.recording.colors import discrete_colors

pytestmark = pytest.mark.slow

# The PUMA 560's floor: frame 0 at the origin on a pedestal of stand()'s height.
PUMA_FLOOR = -stand(kinsim.load_robot("puma560")).height


@pytest.fixture(scope="module")
def puma(tmp_path_factory: pytest.TempPathFactory) -> Any:
    folder = tmp_path_factory.mktemp("look")
    return workspace_job(
        kinsim.load_mechanism("puma560"),
        samples=400_000,
        voxel=0.05,
        png=str(folder / "puma.png"),
        rrd=str(folder / "puma.rrd"),
    )


def _first_rows(chunks: Any) -> dict[str, dict[str, Any]]:
    """Entity -> component -> its first row as Python, over some chunks."""
    out: dict[str, dict[str, Any]] = {}
    for chunk in chunks:
        batch = chunk.to_record_batch()
        for name in batch.schema.names:
            if ":" in name:
                row = batch.column(name)[0].as_py()
                out.setdefault(chunk.entity_path.lstrip("/"), {})[name] = row
    return out


def _static(path: Path) -> dict[str, dict[str, Any]]:
    """The recording's chunks (:func:`_first_rows`)."""
    return _first_rows(RrdReader(path).stream())


def _blueprint(path: Path) -> dict[str, dict[str, Any]]:
    """The recording's blueprint chunks (:func:`_first_rows`)."""
    reader = RrdReader(path)
    (store,) = reader.blueprints()
    return _first_rows(reader.stream(store=store))


def _png_rgb(path: Path) -> np.ndarray:
    import matplotlib.image

    pixels = matplotlib.image.imread(path)
    return np.round(pixels[..., :3] * 255).astype(np.uint8)


def test_floor_is_the_scene_floor(puma: Any) -> None:
    assert rw.floor_z(puma.view.mechanism) == pytest.approx(PUMA_FLOOR)
    assert pytest.approx(-0.66) == PUMA_FLOOR
    # The map reaches below the floor, so the line cuts the section.
    assert puma.map.grid.lower()[2] < PUMA_FLOOR
    assert rw.floor_z(kinsim.load_mechanism("ur5e")) == 0.0
    assert rw.floor_z(kinsim.load_mechanism("fivebar")) == 0.0


def test_png_has_axes_key_floor_robot_and_title(puma: Any) -> None:
    fig = figure._draw(puma.view)
    fig.canvas.draw()
    ax, bar = fig.axes
    assert ax.get_xlabel() == "x [m]"
    assert ax.get_ylabel() == "z [m]"
    ticks = [t.get_text() for t in ax.get_xticklabels() if t.get_text()]
    assert len(ticks) >= 4
    assert all(
        t.replace("\N{MINUS SIGN}", "-").replace(".", "").lstrip("-").isdigit() for t in ticks
    )
    assert [t.get_text() for t in ax.get_yticklabels() if t.get_text()]
    assert "puma560" in ax.get_title()
    assert "y = 0 m" in ax.get_title()
    assert bar.get_ylabel() == "IK branches reaching the voxel [count]"
    assert [t.get_text() for t in bar.get_yticklabels()] == [str(k) for k in range(1, 9)]
    legend = [t.get_text() for t in ax.get_legend().get_texts()]
    assert legend == ["envelope's edge", "robot at home", "floor z = -0.66 m"]
    rgb = _png_rgb(puma.png)
    assert rgb.shape[:2] == (720, 900)
    colours = {tuple(c) for c in rgb.reshape(-1, 3)}
    # Every colour of the key is in the picture (the colour bar at least).
    for k in range(1, 9):
        assert tuple(discrete_colors(8)[k]) in colours, k
    assert rw.ROBOT_COLOR in colours
    # The floor line's row, where the axes put z = -0.66, is the floor's colour across the
    # plot (the pixel rows of the PNG count from the top).
    h = rgb.shape[0]
    (x0, y), (x1, _) = ax.transData.transform([(-0.9, PUMA_FLOOR), (0.9, PUMA_FLOOR)])
    row = rgb[round(h - y), round(x0) : round(x1)]
    floor = np.all(row == rw.FLOOR_COLOR, axis=-1)
    assert floor.mean() > 0.9
    # And not a row far from it.
    assert not np.all(rgb[round(h - y) - 30, round(x0) : round(x1)] == rw.FLOOR_COLOR, -1).any()


def test_recording_holds_what_a_reader_needs(puma: Any) -> None:
    comps = _static(puma.rrd)
    for entity in (
        rw.SECTION_IMAGE,
        rw.SECTION_CLASSES,
        f"{rw.SECTION_KEY}/swatches",
        f"{rw.SECTION_KEY}/labels",
        f"{rw.SECTION_KEY}/title",
        f"{rw.SECTION_AXES}/lines",
        f"{rw.SECTION_AXES}/labels",
        rw.SECTION_FLOOR,
        rw.SECTION_OUTLINE,
        rw.SECTION_ROBOT,
        rw.SLAB,
        rw.OUTLINE_3D,
        rw.FLOOR,
        rw.ROBOT,
        rw.PEDESTAL,
        rw.SUMMARY,
        rw.META_WORKSPACE,
    ):
        assert entity in comps, entity
    # The legend: class ids 1..8 with their labels and the pictures' colours, for the 3D
    # voxels and for the section.
    table = discrete_colors(8)
    infos = {
        c["class_id"]: c["class_description"]["info"]
        for c in comps[rw.WORKSPACE]["AnnotationContext:context"][0]
    }
    for k in range(1, 9):
        assert infos[k]["label"] == f"{k} branch{'es' if k != 1 else ''}"
        rgba = infos[k]["color"]
        assert [(rgba >> s) & 255 for s in (24, 16, 8)] == list(table[k])
    assert (
        comps[rw.SECTION]["AnnotationContext:context"]
        == comps[rw.WORKSPACE]["AnnotationContext:context"]
    )
    # The key names every count, its quantity and unit; the axes are in metres.
    labels = comps[f"{rw.SECTION_KEY}/labels"]["Points2D:labels"]
    assert labels[:8] == [f"{k} branch{'es' if k != 1 else ''}" for k in range(8, 0, -1)]
    assert {"robot at home", "envelope's edge", "floor"} <= set(labels)
    assert comps[f"{rw.SECTION_KEY}/title"]["Points2D:labels"] == [
        "IK branches reaching the voxel [count]"
    ]
    axis_labels = comps[f"{rw.SECTION_AXES}/labels"]["Points2D:labels"]
    assert {"x [m]", "z [m]", "0", "0.5", "-0.5"} <= set(axis_labels)
    # The floor at its height, in 3D and as the section's line.
    (centre,) = comps[rw.FLOOR]["Boxes3D:centers"]
    assert centre[2] == pytest.approx(PUMA_FLOOR, abs=1e-6)
    sec = puma.section
    (strip,) = comps[rw.SECTION_FLOOR]["LineStrips2D:strips"]
    floor_row = (sec.extent[3] - PUMA_FLOOR) / sec.pixel
    np.testing.assert_allclose(np.array(strip)[:, 1], floor_row, atol=1e-4)
    # The slab: two triangles per reached pixel, in the plane y = 0.
    verts = np.array(comps[rw.SLAB]["Mesh3D:vertex_positions"])
    assert len(verts) == 4 * int(sec.reachable.sum())
    np.testing.assert_allclose(verts[:, 1], 0.0, atol=1e-6)
    summary = comps[rw.SUMMARY]["TextDocument:text"][0]
    assert "legend" in summary
    assert "8 branches" in summary
    assert "z = -0.66 m" in summary
    meta = json.loads(comps[rw.META_WORKSPACE]["TextDocument:text"][0])
    assert meta["plane"] == "y = 0 m"


def test_blueprint_opens_on_the_section_with_the_cloud_hidden(puma: Any) -> None:
    bp = _blueprint(puma.rrd)
    views = {
        k: v for k, v in bp.items() if k.startswith("view/") and "ViewBlueprint:display_name" in v
    }
    names = {v["ViewBlueprint:display_name"][0]: v for v in views.values()}
    assert "puma560: section y = 0 m, branches" in names
    assert names["puma560: section y = 0 m, branches"]["ViewBlueprint:space_origin"] == ["section"]
    hidden = {
        k.split("/overrides/", 1)[1].rsplit("/visualizers", 1)[0]
        for k, v in bp.items()
        if "/overrides/" in k and v.get("EntityBehavior:visible") == [False]
    }
    assert hidden == set(rw.HIDDEN)
    (eye,) = [v for k, v in bp.items() if k.endswith("/EyeControls3D")]
    position = np.array(eye["EyeControls3D:position"][0])
    target = np.array(eye["EyeControls3D:look_target"][0])
    # On the robot's side of the plane (its shoulder offset is at +y), looking at the map.
    assert position[1] > 1.0
    assert np.linalg.norm(position - target) > 2.0
    (grid,) = [v for k, v in bp.items() if k.endswith("/LineGrid3D")]
    assert grid["LineGrid3D:plane"]


def test_horizontal_section_has_no_floor_line(tmp_path: Path) -> None:
    job = workspace_job(
        kinsim.load_mechanism("planar_3r"),
        samples=100_000,
        voxel=0.05,
        png=str(tmp_path / "p.png"),
        rrd=str(tmp_path / "p.rrd"),
    )
    comps = _static(job.rrd)
    assert rw.SECTION_FLOOR not in comps
    assert rw.FLOOR in comps  # the floor still stands under the arm in 3D
    fig = figure._draw(job.view)
    legend = [t.get_text() for t in fig.axes[0].get_legend().get_texts()]
    assert legend == ["envelope's edge", "robot at home"]
    assert job.png.stat().st_size > 1000
