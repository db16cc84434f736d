"""Every committed scene, rendered offscreen at home: framed, lit, standing on its floor.

The references are MuJoCo's own: its renderer's segmentation pixels (which geom each
pixel shows) for the framing, its RGB pixels for the exposure, and its signed geom
distances (``mj_geomDistance``) to the floor plane for standing on it.
"""

from __future__ import annotations

import time
from typing import Any

import mujoco
import numpy as np
import pytest

from kinsim.ik.robot import Robot, load_mechanism
from kinsim.model.catalog import builtin_models, models_root
from kinsim.physics.geoms import geoms_from_model
from kinsim.physics.harness import Simulation
from kinsim.physics.serial_dress import stand
from kinsim.physics.serial_model import zero_q
from kinsim.physics.xml import FLOOR

NAMES = sorted(builtin_models())
WIDTH, HEIGHT = 320, 240
FLOOR_TOLERANCE = 0.002  # [m] "on the floor": the lowest geom within 2 mm of it
MIN_BOX = 0.25  # the robot's pixel box covers at least this fraction of the frame
MAX_SATURATED = 0.01  # fraction of robot pixels with a channel at 250 or more


def _scene(name: str) -> tuple[Any, Any]:
    model = mujoco.MjModel.from_xml_path(str(models_root() / name / "scene.xml"))
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("home").id)
    mujoco.mj_forward(model, data)
    return model, data


def _robot_geoms(model: Any) -> list[int]:
    """Geoms drawn by default (groups 0-2), the floor excluded."""
    floor = model.geom(FLOOR).id
    return [g for g in range(model.ngeom) if g != floor and model.geom_group[g] <= 2]


@pytest.fixture(scope="module")
def renders() -> dict[str, Any]:
    """Every scene at home through its ``overview`` camera: model, data, RGB, segmentation;
    ``"seconds"``: the CPU time it took (this process's, all threads: other work on a loaded
    machine stretches the wall time, not this)."""
    out: dict[str, Any] = {}
    start = time.process_time()
    for name in NAMES:
        model, data = _scene(name)
        with mujoco.Renderer(model, HEIGHT, WIDTH) as renderer:
            renderer.update_scene(data, camera="overview")
            rgb = renderer.render().copy()
            renderer.enable_segmentation_rendering()
            renderer.update_scene(data, camera="overview")
            seg = renderer.render().copy()
        out[name] = (model, data, rgb, seg)
    out["seconds"] = time.process_time() - start
    return out


@pytest.mark.slow
def test_every_scene_renders_quickly(renders: dict[str, Any]) -> None:
    # The whole file stays within ~20 s on two cores: the renders are most of it. Measured
    # as CPU seconds (6.3 s of wall time under a load of 6-30 on 2 cores, 2026-12-23), so a
    # busy machine does not fail it and a render that got several times dearer still does.
    assert renders["seconds"] < 15.0


def _robot_mask(model: Any, seg: np.ndarray) -> np.ndarray:
    robot = np.zeros(model.ngeom + 1, dtype=bool)
    robot[_robot_geoms(model)] = True
    is_geom = seg[..., 1] == int(mujoco.mjtObj.mjOBJ_GEOM)
    ids = np.where(is_geom, seg[..., 0], model.ngeom)
    return np.asarray(robot[ids], dtype=bool)


@pytest.mark.slow
@pytest.mark.parametrize("name", NAMES)
def test_overview_camera_frames_the_robot(renders: dict[str, Any], name: str) -> None:
    model, _, _, seg = renders[name]
    mask = _robot_mask(model, seg)
    rows, cols = np.nonzero(mask)
    assert rows.size, f"{name}: the robot is not in the picture"
    box = (rows.max() - rows.min() + 1) * (cols.max() - cols.min() + 1) / mask.size
    assert box >= MIN_BOX, f"{name}: the robot's box covers {box:.0%} of the frame"
    edges = mask[0].any() or mask[-1].any() or mask[:, 0].any() or mask[:, -1].any()
    assert not edges, f"{name}: the robot touches the border of the frame"


@pytest.mark.slow
@pytest.mark.parametrize("name", NAMES)
def test_overview_is_not_over_exposed(renders: dict[str, Any], name: str) -> None:
    model, _, rgb, seg = renders[name]
    mask = _robot_mask(model, seg)
    saturated = float((rgb[mask] >= 250).any(axis=-1).mean())
    assert saturated <= MAX_SATURATED, f"{name}: {saturated:.1%} of the robot's pixels saturate"


@pytest.mark.parametrize("name", NAMES)
def test_robot_stands_on_the_floor(name: str) -> None:
    model, data = _scene(name)
    floor = model.geom(FLOOR).id
    fromto = np.zeros(6)
    dist = {
        model.geom(g).name: mujoco.mj_geomDistance(model, data, g, floor, 5.0, fromto)
        for g in _robot_geoms(model)
    }
    lowest = min(dist, key=lambda k: dist[k])
    assert abs(dist[lowest]) <= FLOOR_TOLERANCE, f"{name}: {lowest} is {dist[lowest]} m off"
    # What stands on the floor is the base: a pedestal, a ground block or the feet's pads.
    ground = [k for k in dist if k in ("pedestal", "pedestal_foot", "ground_link")]
    ground += [k for k in dist if k.endswith("_pad")]
    assert ground, f"{name}: no pedestal or ground geometry"
    for k in ground:
        assert abs(dist[k]) <= FLOOR_TOLERANCE, f"{name}: {k} is {dist[k]} m off the floor"


@pytest.mark.parametrize("name", NAMES)
def test_floor_is_at_zero_unless_frame0_is_the_shoulder(name: str) -> None:
    """Linkages and arms on their own base stand on z = 0; an arm whose frame 0 is its
    shoulder (PUMA) keeps frame 0 at the world origin, on a pedestal above the floor."""
    model, data = _scene(name)
    z = float(data.geom_xpos[model.geom(FLOOR).id][2])
    mech = load_mechanism(name)
    if isinstance(mech, Robot):
        base_z = float(mech.table.base.matrix[2, 3])
        mount = stand(mech)
        assert z == pytest.approx(base_z - mount.height, abs=1e-12)
        if mount.own_base:
            assert z == 0.0
        else:
            assert base_z - z >= 0.3
    else:
        assert z == 0.0


@pytest.mark.parametrize("name", [n for n in NAMES if isinstance(load_mechanism(n), Robot)])
def test_home_keyframe_is_a_free_ready_pose(name: str) -> None:
    robot = load_mechanism(name)
    assert isinstance(robot, Robot)
    sim = Simulation(robot)
    home = np.asarray(sim.model.key("home").qpos, dtype=float)
    assert robot.table.ready, f"{name}: the model file gives no ready pose"
    np.testing.assert_array_equal(home, robot.table.ready)
    assert np.all((home >= robot.limits[:, 0]) & (home <= robot.limits[:, 1]))
    assert not bool(sim.collisions(home)), f"{name}: the ready pose is in self-collision"
    # The IK's reference is not the keyframe: it stays the zero pose.
    np.testing.assert_array_equal(robot.home_config(), zero_q(robot))
    assert not np.array_equal(home, robot.home_config())


@pytest.mark.parametrize("name", NAMES)
def test_recorded_geoms_carry_floor_and_base(name: str) -> None:
    """What the recordings draw (the simulation model's geoms) holds the floor and the
    base, and none of the added geometry collides."""
    sim = Simulation(load_mechanism(name))
    geoms = {g.name: g for g in geoms_from_model(sim.model)}
    assert geoms[FLOOR].kind == "plane"
    assert geoms[FLOOR].body == ""
    added = [FLOOR, "pedestal", "pedestal_foot", "flange", "finger_left", "ground_link"]
    for key in [k for k in added if k in geoms] + [k for k in geoms if k.endswith("_pivot")]:
        g = sim.model.geom(key)
        assert (int(g.contype[0]), int(g.conaffinity[0])) == (0, 0), key
    if sim.mechanism.kind == "serial":
        assert {"pedestal", "flange", "finger_left", "finger_right"} <= set(geoms)
        tool = sim.model.site("tool")
        assert geoms["flange"].body == sim.model.body(int(tool.bodyid[0])).name


@pytest.mark.parametrize("name", ["fivebar", "doggy"])
def test_linkages_stand_in_the_vertical_xz_plane(name: str) -> None:
    _, data = _scene(name)
    sites = data.site_xpos
    np.testing.assert_allclose(sites[:, 1], 0.0, atol=1e-12)
    assert np.ptp(sites[:, 2]) > 0.1  # upright: the sites spread in height
