"""Workspace maps against shapes known in closed form (references.py: the textbook IK
written out in the test, never kinsim's), boundary error within one voxel, and branch
counts against IK at voxel centres.

"Within one voxel": a voxel the map classifies differently from the reference at its
centre must have the reference boundary within one voxel edge of its centre.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from references import (
    fivebar_modes,
    planar_3r_branches,
    planar_3r_dexterous_radii,
    planar_3r_reach_radii,
    puma_arm_branches,
    puma_outer_reach,
)

import kinsim
from kinsim.workspace.build import workspace_map
from kinsim.workspace.map import WorkspaceMap
from kinsim.workspace.oriented import tried_voxels

L1, L2, L3 = 0.5, 0.4, 0.2  # models/planar_3r/planar_3r.toml


def centres(wmap: WorkspaceMap) -> np.ndarray:
    return wmap.grid.centres(np.arange(wmap.grid.size))


def radial_boundary_error(
    wmap: WorkspaceMap, mask: np.ndarray, bands: list[tuple[float, float]]
) -> float:
    """Largest distance [voxels] from a misclassified voxel's centre to the nearest
    reference circle (0 when none is misclassified); ``mask`` the map's classification,
    ``bands`` the reference region as radius intervals about the origin."""
    c = centres(wmap)
    r = np.hypot(c[:, 0], c[:, 1])
    inside = np.zeros(len(r), dtype=bool)
    for lo, hi in bands:
        inside |= (r >= lo) & (r <= hi)
    wrong = mask.ravel() != inside
    if not wrong.any():
        return 0.0
    radii = np.array([x for band in bands for x in band if x > 0.0])
    gap = np.min(np.abs(r[wrong, None] - radii[None]), axis=1)
    return float(gap.max() / wmap.grid.voxel)


def unlimited_3r(tmp_path: Path) -> kinsim.Robot:
    text = (Path(kinsim.load_robot("planar_3r").source or "")).read_text()
    text = text.replace("[-170.0, 170.0]", "[-180.0, 180.0]")
    path = tmp_path / "planar_3r_free.toml"
    path.write_text(text.replace('name = "planar_3r"', 'name = "planar_3r_free"'))
    return kinsim.load_robot(path)


# ---------------------------------------------------------------------------------------
# Planar 3R: the lecture's annuli


@pytest.mark.slow
def test_planar_3r_without_limits_gives_the_textbook_annuli(tmp_path: Path) -> None:
    robot = unlimited_3r(tmp_path)
    wmap = workspace_map(robot, samples=3_000_000, voxel=0.02, orientations=72)
    assert wmap.grid.dimension == 2
    assert wmap.grid.flat == (False, False, True)
    reach = planar_3r_reach_radii(L1, L2, L3)
    assert reach == [(0.0, pytest.approx(1.1))]
    assert radial_boundary_error(wmap, wmap.reachable, reach) <= 1.0
    assert wmap.max_reach == pytest.approx(1.1, abs=1e-3)
    assert wmap.oriented is not None
    dex = planar_3r_dexterous_radii(L1, L2, L3)
    # l3 > |l1 - l2|: the disc r <= 0.1 and the annulus 0.3 <= r <= 0.7.
    assert dex == [(0.0, pytest.approx(0.1)), (pytest.approx(0.3), pytest.approx(0.7))]
    complete = wmap.oriented.complete & (wmap.oriented.reached > 0)
    assert radial_boundary_error(wmap, complete, dex) <= 1.0
    # The region's area within a ring of voxels along each boundary circle.
    area = complete.sum() * wmap.grid.voxel**2
    exact = sum(math.pi * (hi**2 - lo**2) for lo, hi in dex)
    ring = 2.0 * math.pi * (0.1 + 0.3 + 0.7) * wmap.grid.voxel
    assert abs(area - exact) <= ring


def test_planar_3r_dexterous_map_is_ik_at_every_centre() -> None:
    robot = kinsim.load_robot("planar_3r")
    wmap = workspace_map(robot, samples=400_000, voxel=0.025, orientations=24)
    assert wmap.oriented is not None
    c = centres(wmap)
    tried = wmap.oriented.reached.ravel() > 0
    reached = np.zeros(len(c), dtype=int)
    for rot in wmap.oriented.rotations:
        phi = math.atan2(rot[1, 0], rot[0, 0])
        ok = planar_3r_branches(c[:, 0], c[:, 1], np.full(len(c), phi), (L1, L2, L3), robot.limits)
        reached += ok.any(axis=1)
    # The map tries the reached voxels and their neighbours; where it tried, it agrees.
    np.testing.assert_array_equal(wmap.oriented.reached.ravel()[tried], reached[tried])
    assert not reached[~tried & ~wmap.reachable.ravel()].any()


def test_planar_3r_given_orientation_branches_are_ik_at_the_centre() -> None:
    robot = kinsim.load_robot("planar_3r")
    phi = math.radians(30.0)
    wmap = workspace_map(robot, samples=400_000, voxel=0.02, orientation=(0.0, 0.0, phi))
    assert wmap.oriented is not None
    assert wmap.oriented.branch_mask is not None
    c = centres(wmap)
    ok = planar_3r_branches(c[:, 0], c[:, 1], np.full(len(c), phi), (L1, L2, L3), robot.limits)
    tried = np.zeros(len(c), dtype=bool)
    tried[tried_voxels(wmap)] = True
    mask = wmap.oriented.branch_mask.ravel()
    np.testing.assert_array_equal((mask & 1) > 0, ok[:, 0] & tried)
    np.testing.assert_array_equal((mask & 2) > 0, ok[:, 1] & tried)


@pytest.mark.slow
def test_planar_3r_branch_counts_match_ik_at_voxel_centres() -> None:
    robot = kinsim.load_robot("planar_3r")
    wmap = workspace_map(robot, samples=3_000_000, voxel=0.03)
    counts = wmap.branch_count
    assert counts is not None
    rng = np.random.default_rng(3)
    reached = np.flatnonzero(wmap.reachable.ravel())
    pick = rng.choice(reached, 1500, replace=False)
    c = wmap.grid.centres(pick)
    phis = np.linspace(-math.pi, math.pi, 1440, endpoint=False)
    offsets = np.array([[dx, dy, 0.0] for dx in (-1, 0, 1) for dy in (-1, 0, 1)])
    ref = np.zeros((len(pick), len(offsets)), dtype=int)
    for j, off in enumerate(offsets * wmap.grid.voxel):
        p = c + off
        seen = np.zeros((len(pick), 2), dtype=bool)
        for phi in phis:
            seen |= planar_3r_branches(
                p[:, 0], p[:, 1], np.full(len(p), phi), (L1, L2, L3), robot.limits
            )
        ref[:, j] = seen.sum(axis=1)
    # Where the count is the same at the centre and its eight neighbours, the map agrees.
    stable = (ref == ref[:, [4]]).all(axis=1)
    assert stable.sum() > 1000
    np.testing.assert_array_equal(counts.ravel()[pick][stable], ref[stable, 4])


# ---------------------------------------------------------------------------------------
# Planar RPR: the stroke band


def test_planar_rpr_stroke_band() -> None:
    robot = kinsim.load_robot("planar_rpr")
    d_lo, d_hi = robot.limits[1]
    t3 = robot.limits[2, 1]
    assert (d_lo, d_hi, math.degrees(t3)) == (pytest.approx(0.2), pytest.approx(0.8), 150.0)
    # r^2 = d^2 + l3^2 + 2 d l3 cos(theta_3): largest at theta_3 = 0, d = d_hi; smallest at
    # |theta_3| = 150 deg and d = -l3 cos(150 deg) clipped into the stroke.
    d_star = min(max(-L3 * math.cos(t3), d_lo), d_hi)
    band = (math.sqrt(d_star**2 + L3**2 + 2 * d_star * L3 * math.cos(t3)), d_hi + L3)
    wmap = workspace_map(robot, samples=2_000_000, voxel=0.01)
    assert radial_boundary_error(wmap, wmap.reachable, [band]) <= 1.0
    assert wmap.min_reach == pytest.approx(band[0], abs=2e-3)
    assert wmap.max_reach == pytest.approx(band[1], abs=2e-3)
    # One branch only: d- would need a negative slide, outside the stroke.
    counts = wmap.branch_count
    assert counts is not None
    assert set(np.unique(counts[wmap.reachable])) == {1}


# ---------------------------------------------------------------------------------------
# PUMA 560: the outer reach and the hole around the first axis


@pytest.fixture(scope="module")
def puma_map() -> WorkspaceMap:
    return workspace_map(kinsim.load_robot("puma560"), samples=4_000_000, voxel=0.05)


@pytest.mark.slow
def test_puma_outer_reach_and_hole(puma_map: WorkspaceMap) -> None:
    wmap = puma_map
    v = wmap.grid.voxel
    r_max = puma_outer_reach()
    assert r_max == pytest.approx(0.8730, abs=1e-4)
    assert r_max - 1e-3 <= wmap.max_reach <= r_max
    c = wmap.grid.centres(np.flatnonzero(wmap.reachable.ravel()))
    half_diag = 0.5 * v * math.sqrt(3.0)
    # Nothing beyond the outer reach: every reached voxel's box meets the ball.
    assert np.linalg.norm(c, axis=1).max() - half_diag <= r_max
    assert np.linalg.norm(c, axis=1).max() + half_diag >= r_max
    # The hole: the wrist centre stays at least d3 from the first axis, so no reached
    # voxel lies wholly inside that cylinder, and some reached voxel touches it.
    rho = np.hypot(c[:, 0], c[:, 1])
    assert rho.min() + 0.5 * v * math.sqrt(2.0) >= 0.12446
    assert rho.min() - 0.5 * v * math.sqrt(2.0) <= 0.12446


@pytest.mark.slow
def test_puma_map_matches_craigs_ik_within_one_voxel(puma_map: WorkspaceMap) -> None:
    wmap = puma_map
    robot = kinsim.load_robot("puma560")
    v = wmap.grid.voxel
    c = centres(wmap)
    ref = puma_arm_branches(c, robot.limits).any(axis=1)
    wrong = np.flatnonzero(wmap.reachable.ravel() != ref)
    assert len(wrong) > 0  # boundary voxels differ at their centres, as they may
    # Each misclassified voxel has the boundary within one voxel: the reference changes
    # value on a 5 x 5 x 5 lattice over the cube of half-edge one voxel about its centre.
    lattice = np.stack(np.meshgrid(*[np.linspace(-1, 1, 5)] * 3), -1).reshape(-1, 3) * v
    pts = (c[wrong, None, :] + lattice[None]).reshape(-1, 3)
    vals = puma_arm_branches(pts, robot.limits).any(axis=1).reshape(len(wrong), -1)
    assert (vals.any(axis=1) & ~vals.all(axis=1)).all()


@pytest.mark.slow
def test_puma_branch_counts_match_ik_at_voxel_centres(puma_map: WorkspaceMap) -> None:
    wmap = puma_map
    robot = kinsim.load_robot("puma560")
    counts = wmap.branch_count
    assert counts is not None
    v = wmap.grid.voxel
    reached = np.flatnonzero(wmap.reachable.ravel())
    pick = np.random.default_rng(4).choice(reached, 3000, replace=False)
    c = wmap.grid.centres(pick)
    near = np.stack(np.meshgrid(*[np.array([-1.0, 0.0, 1.0])] * 3), -1).reshape(-1, 3) * v
    arm = puma_arm_branches((c[:, None] + near[None]).reshape(-1, 3), robot.limits)
    ref = arm.sum(axis=1).reshape(len(pick), -1)
    # With the wrist free, every arm branch within its limits reaches the voxel with both
    # wrist branches (noflip, flip): the count is twice the arm's.
    stable = (ref == ref[:, [13]]).all(axis=1) & (ref[:, 13] > 0)
    assert stable.sum() > 1000
    np.testing.assert_array_equal(counts.ravel()[pick][stable], 2 * ref[stable, 13])
    # kinsim's own closed form at the centres says the same about the arm joints (any
    # orientation: the arm does not depend on it). Craig's columns (shoulder sign, elbow
    # sign) are kinsim's left/up, left/down, right/down, right/up (a2 > 0).
    t = np.tile(np.eye(4), (len(pick), 1, 1))
    t[:, :3, 3] = c
    b = robot.ik_batch(t)
    within = (b.q[..., :3] >= robot.limits[:3, 0]) & (b.q[..., :3] <= robot.limits[:3, 1])
    kinsim_arm = (b.exists & within.all(axis=-1))[:, ::2]  # the noflip column of each arm
    np.testing.assert_array_equal(kinsim_arm, puma_arm_branches(c, robot.limits)[:, [0, 1, 3, 2]])


# ---------------------------------------------------------------------------------------
# Five-bar: the working region


def test_fivebar_working_region() -> None:
    fb = kinsim.load_mechanism("fivebar")
    wmap = workspace_map(fb, voxel=0.004)
    links = {k: getattr(fb, k) for k in ("l1", "l2", "l3", "l4", "l5", "d")}
    # The map's voxels are in the world; the lecture's plane is the five-bar's task frame.
    frame = fb.task_frame
    c = (centres(wmap) - frame[:3, 3]) @ frame[:3, :3]
    modes = fivebar_modes(c[:, 0], c[:, 1], links, 1.0)
    np.testing.assert_array_equal(wmap.reachable.ravel(), modes.any(axis=1))
    counts = wmap.branch_count
    assert counts is not None
    np.testing.assert_array_equal(counts.ravel(), modes.sum(axis=1))
    # Forward: cranks sampled at random, loops closed in the home mode; every end point
    # lies in a reached voxel or within one voxel of one.
    rng = np.random.default_rng(5)
    t1, t3 = rng.uniform(-np.pi, np.pi, (2, 200_000))
    b = np.stack([fb.l1 * np.cos(t1), fb.l1 * np.sin(t1)], -1)
    cc = np.stack([fb.d + fb.l3 * np.cos(t3), fb.l3 * np.sin(t3)], -1)
    bc = cc - b
    dist = np.hypot(bc[:, 0], bc[:, 1])
    cos_e = (dist**2 + fb.l5**2 - fb.l4**2) / (2 * fb.l5 * np.maximum(dist, 1e-12))
    ok = np.abs(cos_e) <= 1.0
    t2 = np.arctan2(bc[:, 1], bc[:, 0]) + np.arccos(np.clip(cos_e, -1, 1))  # A left of B->C
    e = b + fb.l2 * np.stack([np.cos(t2), np.sin(t2)], -1)
    e = np.column_stack([e[ok], np.zeros(ok.sum())]) @ frame[:3, :3].T + frame[:3, 3]
    ijk, inside = wmap.grid.cells(e)
    assert inside.all()
    near = wmap.reachable.copy()
    assert wmap.grid.flat == (False, True, False)  # the lecture's plane is world x-z
    for axis in (0, 2):
        for step in (1, -1):
            near |= np.roll(wmap.reachable, step, axis=axis)
    assert near.ravel()[wmap.grid.flat_index(ijk)].all()


# ---------------------------------------------------------------------------------------
# Quadruped: the body workspace


@pytest.mark.slow
def test_quadruped_body_workspace_is_the_disc_of_both_legs() -> None:
    # Hips at (+-0.2, 0) on the body, feet at (+-0.2, 0), legs of 0.15 + 0.15: at body
    # angle 0 each hip must lie within 0.3 of its foot, so the body origin lies within 0.3
    # of (0, 0). At any angle the two discs' centres are opposite about the origin, and
    # |x - c|, |x + c| <= 0.3 imply |x| <= 0.3 (parallelogram law): the same disc.
    dog = kinsim.load_mechanism("doggy")
    for kwargs in ({"orientation": 0.0}, {}):
        wmap = workspace_map(dog, voxel=0.006, **kwargs)  # type: ignore[arg-type]
        assert wmap.grid.flat == (False, True, False)  # the lecture's plane is world x-z
        c = centres(wmap) - dog.task_frame[:3, 3]  # the feet's pivots above the floor
        r = np.hypot(c[:, 0], c[:, 2])
        inside = r <= 0.3
        mask = wmap.reachable if wmap.oriented is None else wmap.oriented.complete
        wrong = mask.ravel() != inside
        assert np.abs(r[wrong] - 0.3).max(initial=0.0) <= wmap.grid.voxel
        assert mask.sum() * wmap.grid.voxel**2 == pytest.approx(math.pi * 0.09, rel=0.03)
