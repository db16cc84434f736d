"""Workspace pictures: the Rerun recording read back (entities, counts, values), the PNG
decoded, and the overlay a run's recording carries."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from rerun.chunk import RrdReader

import kinsim
from kinsim.jobs.run import run_scenario
from kinsim.jobs.workspace import workspace_job
from kinsim.recording import workspace as rw
from kinsim.recording.read import read_recording
from kinsim.scenario.load import load_scenario

REPO = Path(__file__).resolve().parents[2]


def static_components(path: Path) -> dict[str, dict[str, Any]]:
    """Entity -> component -> its first row (a pyarrow scalar list), static chunks only."""
    out: dict[str, dict[str, Any]] = {}
    for chunk in RrdReader(path).stream():
        batch = chunk.to_record_batch()
        for name in batch.schema.names:
            if ":" in name:
                out.setdefault(chunk.entity_path.lstrip("/"), {})[name] = batch.column(name)[0]
    return out


def values(column: Any) -> np.ndarray:
    return np.array(column.as_py())


@pytest.fixture(scope="module")
def job(tmp_path_factory: pytest.TempPathFactory) -> Any:
    folder = tmp_path_factory.mktemp("ws")
    return workspace_job(
        kinsim.load_mechanism("planar_3r"),
        samples=300_000,
        voxel=0.02,
        png=str(folder / "map.png"),
        rrd=str(folder / "map.rrd"),
    )


def test_recording_holds_the_map(job: Any) -> None:
    comps = static_components(job.rrd)
    for entity in (
        rw.VOXELS,
        rw.MANIPULABILITY_CLOUD,
        rw.ENVELOPE,
        rw.SECTION_POINTS,
        rw.ROBOT,
        rw.ROBOT_JOINTS,
        rw.SECTION_IMAGE,
        rw.META_WORKSPACE,
        "world",
    ):
        assert entity in comps, entity
    wmap = job.map
    n = int(wmap.reachable.sum())
    positions = values(comps[rw.VOXELS]["Points3D:positions"])
    assert positions.shape == (n, 3)
    np.testing.assert_allclose(
        positions, wmap.grid.centres(np.flatnonzero(wmap.reachable.ravel())), atol=1e-6
    )
    class_ids = values(comps[rw.VOXELS]["Points3D:class_ids"])
    np.testing.assert_array_equal(class_ids, wmap.branch_count[wmap.reachable])
    assert values(comps[rw.MANIPULABILITY_CLOUD]["Points3D:positions"]).shape == (n, 3)
    assert len(values(comps[rw.ENVELOPE]["Points3D:positions"])) == int(wmap.envelope.sum())
    section_points = values(comps[rw.SECTION_POINTS]["Points3D:positions"])
    assert len(section_points) == int(job.section.reachable.sum())
    # The robot at home: the DH origins and the tool point, one strip.
    strips = comps[rw.ROBOT]["LineStrips3D:strips"].as_py()
    assert len(strips) == 1
    np.testing.assert_allclose(strips[0][-1], [1.1, 0.0, 0.0], atol=1e-6)
    image = comps[rw.SECTION_IMAGE]
    (fmt,) = image["Image:format"].as_py()
    h, w = job.section.reachable.shape
    assert (fmt["height"], fmt["width"]) == (h, w)
    (buffer,) = image["Image:buffer"].as_py()
    np.testing.assert_array_equal(
        np.array(buffer, dtype=np.uint8).reshape(h, w, 3), rw.section_rgb(job.view)
    )
    meta = json.loads(comps[rw.META_WORKSPACE]["TextDocument:text"].as_py()[0])
    assert meta["summary"]["reachable_voxels"] == n
    assert meta["plane"] == "z = 0 m"


@pytest.mark.slow
def test_png_is_a_picture_of_the_section(job: Any) -> None:
    import matplotlib.image

    data = job.png.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    pixels = matplotlib.image.imread(job.png)
    assert pixels.shape[:2] == (720, 900)
    # Colours, not a blank canvas: the section, the colour bar and the robot.
    assert len(np.unique(pixels.reshape(-1, pixels.shape[-1]), axis=0)) > 50


def test_section_image_rows_run_top_down(job: Any) -> None:
    rgb = rw.section_rgb(job.view)
    h, w = job.section.reachable.shape
    assert rgb.shape == (h, w, 3)
    unreached = np.array([235, 235, 235])
    # Row 0 of the image is the section's highest v (y): compare with the mask flipped.
    np.testing.assert_array_equal(np.any(rgb != unreached, axis=-1), job.section.reachable[::-1])


@pytest.mark.slow
def test_run_recording_carries_the_workspace_overlay(tmp_path: Path) -> None:
    scenario = load_scenario(REPO / "scenarios" / "planar_rpr_stroke.toml")
    result = run_scenario(scenario, tmp_path, workspace=True)
    rec = read_recording(result.recording)
    assert rw.SECTION_POINTS in rec.entities
    assert rw.META_WORKSPACE in rec.entities
    assert result.workspace
    assert "leaves the workspace" in result.workspace[0]
    assert rec.summary["workspace"] == " | ".join(result.workspace)
    plain = run_scenario(scenario, tmp_path / "plain")
    assert rw.SECTION_POINTS not in read_recording(plain.recording).entities
