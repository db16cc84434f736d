"""The workspace map's bookkeeping: determinism, streaming, the numpy fallback, the grid and
its memory bound, the summary, the envelope, sections, distances and path crossings."""

from __future__ import annotations

import math

import numpy as np
import pytest

import kinsim
from kinsim.errors import ParameterError
from kinsim.model import fastfk
from kinsim.model.bounds import MAX_VOXELS
from kinsim.workspace import grid as grid_module
from kinsim.workspace import serial
from kinsim.workspace.build import workspace_map
from kinsim.workspace.crossing import crossing_notes, crossings
from kinsim.workspace.distance import signed_distance
from kinsim.workspace.grid import grid_for
from kinsim.workspace.map import WorkspaceMap, fractions
from kinsim.workspace.section import Plane, default_plane, section


@pytest.fixture(scope="module")
def disc() -> WorkspaceMap:
    """The planar 3R's map: the disc r <= 1.1 (l1 + l2 + l3), reached everywhere inside."""
    return workspace_map(kinsim.load_robot("planar_3r"), samples=2_000_000, voxel=0.02)


@pytest.mark.slow
def test_same_seed_same_map_and_chunking_does_not_matter(monkeypatch: pytest.MonkeyPatch) -> None:
    robot = kinsim.load_robot("puma560")
    a = workspace_map(robot, samples=50_000, voxel=0.1, seed=7)
    monkeypatch.setattr(serial, "CHUNK", 4096)
    b = workspace_map(robot, samples=50_000, voxel=0.1, seed=7)
    np.testing.assert_array_equal(a.hits, b.hits)
    np.testing.assert_array_equal(a.branch_mask, b.branch_mask)  # type: ignore[arg-type]
    np.testing.assert_array_equal(a.manipulability, b.manipulability)
    c = workspace_map(robot, samples=50_000, voxel=0.1, seed=8)
    assert not np.array_equal(a.hits, c.hits)


def test_numpy_fallback_gives_the_same_map(monkeypatch: pytest.MonkeyPatch) -> None:
    robot = kinsim.load_robot("stanford")
    a = workspace_map(robot, samples=40_000, voxel=0.1)
    monkeypatch.setenv(fastfk.DISABLE_ENV, "1")
    b = workspace_map(robot, samples=40_000, voxel=0.1)
    np.testing.assert_array_equal(a.hits, b.hits)
    np.testing.assert_array_equal(a.branch_mask, b.branch_mask)  # type: ignore[arg-type]
    scale = float(np.nanmax(b.manipulability))
    np.testing.assert_allclose(a.manipulability, b.manipulability, rtol=0, atol=1e-9 * scale)
    assert a.max_reach == b.max_reach


def test_every_sample_is_counted_once_and_none_escapes() -> None:
    for name in ("panda", "ur5e", "stanford"):
        wmap = workspace_map(kinsim.load_robot(name), samples=30_000, voxel=0.1)
        assert int(wmap.hits.sum()) == 30_000
        assert wmap.escaped == 0
        assert wmap.branch_mask is None or wmap.branch_labels


def test_summary_figures(disc: WorkspaceMap) -> None:
    s = disc.summary()
    v = disc.grid.voxel
    assert s["dimension"] == 2
    assert s["area_m2"] == pytest.approx(disc.reachable.sum() * v * v)
    assert s["area_m2"] == pytest.approx(math.pi * 1.1**2, rel=0.03)
    assert s["max_reach_m"] == pytest.approx(1.1, abs=1e-3)
    assert sum(s["branch_fractions"].values()) == pytest.approx(1.0)
    assert set(s["branch_fractions"]) == {"1", "2"}
    assert s["escaped_samples"] == 0
    assert s["pinholes"] == 0
    assert s["reachable_voxels"] == int(disc.reachable.sum())


def test_fractions_always_state_1_2_4_8() -> None:
    out = fractions(np.array([8, 8, 4, 6]), 8)
    assert list(out) == ["1", "2", "4", "6", "8"]
    assert out["8"] == 0.5
    assert out["6"] == 0.25
    assert out["1"] == 0.0


def test_envelope_is_the_reached_rim(disc: WorkspaceMap) -> None:
    c = disc.grid.centres(np.flatnonzero(disc.envelope.ravel()))
    r = np.hypot(c[:, 0], c[:, 1])
    v = disc.grid.voxel
    assert np.all(np.abs(r - 1.1) <= 1.5 * v)
    assert disc.envelope.sum() == pytest.approx(2 * math.pi * 1.1 / v, rel=0.35)


def test_signed_distance_from_the_disc(disc: WorkspaceMap) -> None:
    rng = np.random.default_rng(9)
    angle = rng.uniform(-np.pi, np.pi, 400)
    radius = rng.uniform(0.5, 2.0, 400)
    points = np.stack([radius * np.cos(angle), radius * np.sin(angle), np.zeros(400)], -1)
    got = signed_distance(disc, points)
    # Within a voxel diagonal of the exact distance from the circle r = 1.1.
    assert np.max(np.abs(got - (radius - 1.1))) <= disc.grid.voxel * math.sqrt(2.0)
    # Off the plane of a planar map is outside it.
    assert signed_distance(disc, np.array([[0.0, 0.0, 0.3]]))[0] == pytest.approx(0.3)


def test_crossings_of_a_line_leaving_and_coming_back(disc: WorkspaceMap) -> None:
    t = np.linspace(0.0, 2.0, 201)
    x = np.where(t <= 1.0, 0.5 + t, 2.5 - t)  # out to 1.5 m and back to 0.5 m
    points = np.stack([x, np.full_like(x, 0.1), np.zeros_like(x)], -1)
    unreached = np.hypot(points[:, 0], points[:, 1]) > 1.1
    found = crossings(disc, t, points, unreached)
    assert [c.leaves for c in found] == [True, False]
    for c in found:
        assert math.hypot(c.point[0], c.point[1]) == pytest.approx(1.1, abs=0.01)
        assert abs(c.distance) <= disc.grid.voxel * math.sqrt(2.0)
    notes = crossing_notes(disc, t, points, unreached)
    assert "leaves the workspace at t = 0.5" in notes[0]
    assert "comes back into the workspace" in notes[1]
    assert "farthest unreached target" in notes[2]
    assert crossing_notes(disc, t, points, np.zeros_like(unreached)) == ()


def test_section_normal_to_an_axis_is_a_layer_of_voxels() -> None:
    wmap = workspace_map(kinsim.load_robot("puma560"), samples=200_000, voxel=0.08)
    g = wmap.grid
    k = g.shape[1] // 2
    y = g.origin[1] + (k + 0.5) * g.voxel
    sec = section(wmap, Plane.axis("y", y))
    np.testing.assert_array_equal(sec.reachable, wmap.reachable[:, k, :].T)
    assert sec.area == pytest.approx(wmap.reachable[:, k, :].sum() * g.voxel**2)
    assert sec.plane.axis_names() == ("x [m]", "z [m]")
    assert default_plane(wmap).label() == "y = 0 m"
    # An oblique plane through the base cuts the reached shell too.
    oblique = section(wmap, Plane((0.0, 0.0, 0.0), (1.0, 1.0, 0.0)))
    assert oblique.reachable.any()
    assert "normal" in oblique.plane.label()
    with pytest.raises(ParameterError, match="does not cut the map"):
        section(wmap, Plane.axis("z", 5.0))


def test_plane_normals_of_any_finite_size() -> None:
    assert Plane((0.0, 0.0, 0.0), (1e308, 0.0, 0.0)).normal == (1.0, 0.0, 0.0)
    assert Plane((0.0, 0.0, 0.0), (0.0, -1e-300, 0.0)).normal == (0.0, -1.0, 0.0)
    tilted = Plane((0.0, 0.0, 0.0), (1e308, 1e308, 0.0)).normal
    assert tilted == pytest.approx((math.sqrt(0.5), math.sqrt(0.5), 0.0))
    for bad in ((0.0, 0.0, 0.0), (math.inf, 0.0, 0.0), (math.nan, 1.0, 0.0)):
        with pytest.raises(ParameterError, match="non-zero normal"):
            Plane((0.0, 0.0, 0.0), bad)


def test_grid_refuses_what_memory_cannot_hold(monkeypatch: pytest.MonkeyPatch) -> None:
    with pytest.raises(ParameterError, match=f"the most is {MAX_VOXELS:,}"):
        grid_for(np.full(3, -1.0), np.full(3, 1.0), 1e-3, np.zeros(3, dtype=bool))
    monkeypatch.setattr(grid_module, "available_bytes", lambda: 1e8)
    with pytest.raises(ParameterError, match="fit in the memory free now"):
        grid_for(np.full(3, -1.0), np.full(3, 1.0), 0.01, np.zeros(3, dtype=bool))


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"samples": 0}, "samples"),
        ({"samples": 2.5}, "samples"),
        ({"samples": True}, "samples"),
        ({"seed": -1}, "seed"),
        ({"voxel": 0.0}, "voxel"),
        ({"voxel": math.nan}, "voxel"),
        ({"voxel": math.inf}, "voxel"),
        ({"orientation": (0.0, 0.0)}, "orientation"),
        ({"orientation": (math.nan, 0.0, 0.0)}, "orientation"),
        ({"orientations": 0}, "orientations"),
        ({"orientation": (0.0, 0.0, 0.0), "orientations": 3}, "orientation"),
    ],
)
def test_bad_arguments_are_refused(kwargs: dict[str, object], field: str) -> None:
    with pytest.raises(ParameterError, match=field):
        workspace_map(kinsim.load_robot("puma560"), **kwargs)  # type: ignore[arg-type]


def test_what_does_not_apply_is_refused() -> None:
    with pytest.raises(ParameterError, match="no orientation"):
        workspace_map(kinsim.load_mechanism("fivebar"), orientations=4)
    with pytest.raises(ParameterError, match="not both"):
        workspace_map(kinsim.load_mechanism("fivebar"), samples=1000, voxel=0.01)
    with pytest.raises(ParameterError, match="numeric"):
        workspace_map(kinsim.load_robot("panda"), samples=1000, voxel=0.2, orientations=2)
    with pytest.raises(ParameterError, match="one body angle"):
        workspace_map(kinsim.load_mechanism("doggy"), voxel=0.05, orientation=(0.0, 0.0, 0.0))


def test_a_kind_without_a_mapper_is_refused_in_one_line() -> None:
    class Gearbox:
        kind = "gearbox"

    for what in (Gearbox(), kinsim.load_robot("puma560").table):
        with pytest.raises(ParameterError, match="mechanism: no workspace map for a"):
            workspace_map(what)  # type: ignore[arg-type]
