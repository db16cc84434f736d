"""MuJoCo simulation: scenes step cleanly, servos track, traces are consistent."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from kinsim.errors import SettingsError, ShapeError, SimulationError
from kinsim.ik.robot import Robot, load_robot
from kinsim.model.catalog import builtin_robot_names, models_root
from kinsim.model.transforms import pose_error
from kinsim.physics.engine import mujoco
from kinsim.physics.harness import Obstacle, Simulation
from kinsim.physics.settings import SimSettings

ROBOTS = builtin_robot_names()


@pytest.mark.parametrize("name", ROBOTS)
def test_scene_steps_one_second_without_warnings(name: str) -> None:
    model = mujoco.MjModel.from_xml_path(str(models_root() / name / "scene.xml"))
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, 0)
    rng = np.random.default_rng(5)
    lo, hi = model.actuator_ctrlrange.T
    steps = round(1.0 / model.opt.timestep)
    for k in range(steps):
        if k % 50 == 0:
            data.ctrl[:] = rng.uniform(lo, hi)
        mujoco.mj_step(model, data)
    assert [data.warning[w].number for w in range(int(mujoco.mjtWarning.mjNWARNING))] == [0] * 7
    assert np.all(np.isfinite(data.qpos))


def _puma_sines(sim: Simulation, seconds: float = 4.0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    dt = sim.settings.timestep
    t = np.arange(round(seconds / dt) + 1) * dt
    centre = np.array([0.0, -0.6, 0.4, 0.0, 0.3, 0.0])
    w = 2 * math.pi * 0.5
    q = centre + 0.5 * np.sin(w * t)[:, None] * np.ones(6)
    qd = 0.5 * w * np.cos(w * t)[:, None] * np.ones(6)
    return t, q, qd


def test_puma_tracks_sines_within_a_millimetre() -> None:
    robot = load_robot("puma560")
    sim = Simulation(robot, SimSettings(gravity=True))
    t, q, qd = _puma_sines(sim)
    trace = sim.run(t, q, qd)
    err = pose_error(trace.tool_poses, robot.fk(q)).position
    after = t >= 0.2
    assert err[after].max() <= 1e-3, f"max tool error {err[after].max() * 1e3:.3f} mm"
    # Without velocity setpoints (differentiated from q_cmd) it still tracks.
    trace2 = sim.run(t, q)
    err2 = pose_error(trace2.tool_poses, robot.fk(q)).position
    assert err2[after].max() <= 1e-3


def test_trace_poses_belong_to_their_qpos() -> None:
    robot = load_robot("ur5e")
    # Step commands: no feed-forward (differentiating a step gives impulses).
    sim = Simulation(robot, SimSettings(feedforward=False))
    rng = np.random.default_rng(2)
    t = np.arange(400) * sim.settings.timestep
    q = np.repeat(robot.random_q(4, rng), 100, axis=0)  # steps: the arm moves after each
    trace = sim.run(t, q)
    assert trace.site_poses.shape == (400, robot.dof + 2, 4, 4)
    assert trace.body_poses.shape == (400, robot.dof + 1, 4, 4)
    assert trace.body_names[0] == "base"
    frames = pose_error(trace.site_poses[:, :-1], robot.fk_all(trace.qpos))
    tool = pose_error(trace.tool_poses, robot.fk(trace.qpos))
    assert max(frames.position.max(), tool.position.max()) <= 1e-12
    assert max(frames.rotation.max(), tool.rotation.max()) <= 1e-12
    assert np.mean(np.abs(np.diff(trace.qpos, axis=0)).max(axis=1) > 1e-6) > 0.5
    np.testing.assert_allclose(trace.time, t)
    # data holds the last sample's state, with kinematics up to date.
    np.testing.assert_array_equal(sim.data.qpos, trace.qpos[-1])
    np.testing.assert_allclose(
        sim.data.site_xpos[sim.model.site("tool").id], trace.tool_poses[-1, :3, 3]
    )


def _without_motor_limits(name: str) -> Robot:
    """A built-in arm whose motors have no torque limit: only then can an unstable servo
    diverge (a limited motor clamps what it gives, and the run fails on its torque)."""
    table = load_robot(name).table
    rows = tuple(dataclasses.replace(r, torque=math.inf) for r in table.rows)
    return Robot(dataclasses.replace(table, rows=rows))


def test_divergence_names_time_and_joint() -> None:
    robot = _without_motor_limits("puma560")
    sim = Simulation(robot, SimSettings(bandwidth=2 * math.pi * 2000, integrator="Euler"))
    t = np.arange(500) * sim.settings.timestep
    q = np.repeat(robot.random_q(1, np.random.default_rng(1)), 500, axis=0)
    # A slow ramp: the unstable servo has something to amplify (at exact rest it stays put).
    q += np.linspace(0.0, 1e-3, 500)[:, None]
    with pytest.raises(SimulationError) as info:
        sim.run(t, q)
    err = info.value
    assert err.warning == "mjWARN_BADQACC"
    assert err.joint in robot.joint_names
    assert 0.0 < err.time < 0.5
    assert f"{err.time:.6g} s" in str(err)
    assert err.joint in str(err)


def test_kinematics_and_collisions() -> None:
    robot = load_robot("puma560")
    box = Obstacle("box", "wall", (0.6, 0.0, 0.0), (0.05, 1.0, 1.0))
    sim = Simulation(robot, obstacles=[box, Obstacle("sphere", "ball", (0, 0, -1.5), (0.1,))])
    rng = np.random.default_rng(4)
    q = robot.random_q(2000, rng).reshape(40, 50, 6)
    poses = sim.kinematics(q)
    assert poses.shape == (40, 50, 8, 4, 4)
    assert pose_error(poses[..., -1, :, :], robot.fk(q)).position.max() <= 1e-12
    hit = sim.collisions(q)
    assert hit.shape == (40, 50)
    # A configuration reaching through the wall collides; the folded home does not.
    reach_x = np.array([0.0, 0.0, -math.pi / 2, 0.0, 0.0, 0.0])
    assert robot.fk(reach_x)[0, 3] > 0.6
    assert bool(sim.collisions(reach_x))
    assert not bool(sim.collisions(np.array([math.pi, 0.0, 0.0, 0.0, 0.0, 0.0])))
    assert 0.0 < hit.mean() < 1.0


def test_bad_inputs() -> None:
    robot = load_robot("planar_3r")
    sim = Simulation(robot)
    with pytest.raises(ShapeError, match="q_cmd"):
        sim.run(np.arange(3) * 1e-3, np.zeros((3, 2)))
    with pytest.raises(SettingsError, match="timestep"):
        sim.run(np.arange(3) * 2e-3, np.zeros((3, 3)))
    with pytest.raises(ShapeError, match="q"):
        sim.kinematics(np.zeros(4))
    with pytest.raises(SettingsError, match="size"):
        Obstacle("sphere", "s", (0, 0, 0), (1.0, 2.0))
    with pytest.raises(SettingsError, match="kind"):
        Obstacle("cone", "c", (0, 0, 0), (1.0,))
    with pytest.raises(SettingsError, match="unique"):
        Simulation(robot, obstacles=[Obstacle("sphere", "s", (0, 0, 0), (1.0,))] * 2)


def test_run_many_matches_single_runs() -> None:
    robot = load_robot("planar_rpr")
    sim = Simulation(robot)
    t = np.arange(300) * sim.settings.timestep
    rng = np.random.default_rng(8)
    starts, ends = robot.random_q(3, rng), robot.random_q(3, rng)
    s = 0.5 - 0.5 * np.cos(np.pi * t / t[-1])  # smooth start and stop
    q = starts[:, None] + (ends - starts)[:, None] * s[None, :, None]
    many = sim.run_many(t, q)
    assert len(many) == 3
    for i in (2, 0):
        one = sim.run(t, q[i])
        np.testing.assert_array_equal(one.qpos, many[i].qpos)
        np.testing.assert_array_equal(one.site_poses, many[i].site_poses)
    np.testing.assert_array_equal(sim.data.qpos, many[0].qpos[-1])


def _reference_self_contact(sim: Simulation, q: np.ndarray) -> np.ndarray:
    """Self-contact by signed geom distances (mj_geomDistance), pair by pair."""
    m = sim._variant("col")
    d = mujoco.MjData(m)
    excluded = {int(s) for s in m.exclude_signature}
    # Every colliding geom: the links, and the world parts (floor on the world body,
    # pedestal on the base, welded to it) that the collision variant adds.
    geoms = [g for g in range(m.ngeom) if m.geom_contype[g]]
    pairs = []
    for i, a in enumerate(geoms):
        for b in geoms[i + 1 :]:
            ba, bb = int(m.geom_bodyid[a]), int(m.geom_bodyid[b])
            if {ba, bb} <= {0, 1}:  # the world and the base are one welded body
                continue
            if ba == bb or (
                min(ba, bb) > 0 and (m.body_parentid[ba] == bb or m.body_parentid[bb] == ba)
            ):
                continue
            if (min(ba, bb) << 16) + max(ba, bb) in excluded:
                continue
            pairs.append((a, b))
    out = np.zeros(q.shape[0], dtype=bool)
    for k in range(q.shape[0]):
        d.qpos[:] = q[k]
        mujoco.mj_kinematics(m, d)
        out[k] = any(mujoco.mj_geomDistance(m, d, a, b, 0.5, None) < 0 for a, b in pairs)
    return out


@pytest.mark.parametrize("name", ROBOTS)
def test_self_collisions_match_geom_distances(name: str) -> None:
    from kinsim.physics.serial_model import home_q

    robot = load_robot(name)
    sim = Simulation(robot)
    assert not bool(sim.collisions(home_q(robot)))
    q = robot.random_q(300, np.random.default_rng(12))
    np.testing.assert_array_equal(sim.collisions(q), _reference_self_contact(sim, q))


@pytest.mark.parametrize("name", ROBOTS)
def test_every_robot_tracks_sines_within_a_millimetre(name: str) -> None:
    robot = load_robot(name)
    sim = Simulation(robot)
    dt = sim.settings.timestep
    t = np.arange(round(2.0 / dt) + 1) * dt
    w = 2 * math.pi * 0.5
    lo, hi = robot.limits[:, 0], robot.limits[:, 1]
    centre = np.where(robot.prismatic, (lo + hi) / 2, np.clip((lo + hi) / 2, lo + 0.5, hi - 0.5))
    amp = np.where(robot.prismatic, 0.1, 0.5)
    q = centre + amp * np.sin(w * t)[:, None]
    qd = amp * w * np.cos(w * t)[:, None]
    trace = sim.run(t, q, qd)
    err = pose_error(trace.tool_poses, robot.fk(q)).position
    assert err[t >= 0.2].max() <= 1e-3


def test_late_divergence_is_timed_across_chunks() -> None:
    robot = _without_motor_limits("planar_3r")
    settings = SimSettings(
        bandwidth=2 * math.pi * 2000, integrator="Euler", gravity=False, feedforward=False
    )
    sim = Simulation(robot, settings)
    t = np.arange(6000) * sim.settings.timestep
    q = np.zeros((6000, 3))
    q[3000:] = 0.5  # at rest until a step at 3 s kicks the unstable servo
    with pytest.raises(SimulationError) as info:
        sim.run(t, q)
    assert 3.0 <= info.value.time <= 3.05


def test_trace_poses_are_mujocos_own_bit_for_bit_with_numba_loaded() -> None:
    """Once numba is loaded a rollout copies its records into 4x4 poses with a compiled
    loop: the poses are MuJoCo's kinematics at each recorded qpos, to the bit."""
    pytest.importorskip("numba")
    robot = load_robot("puma560")
    sim = Simulation(robot)
    rng = np.random.default_rng(4)
    t = np.arange(300) * sim.settings.timestep
    q = np.repeat(robot.random_q(3, rng), 100, axis=0)
    trace = sim.run(t, q)
    model, data = sim.model, mujoco.MjData(sim.model)
    sites = [model.site(n).id for n in trace.site_names]
    bodies = [model.body(n).id for n in trace.body_names]
    for k in (0, 1, 150, 298):
        data.qpos[:] = trace.qpos[k]
        mujoco.mj_kinematics(model, data)
        for ids, poses, xpos, xmat in (
            (sites, trace.site_poses[k], data.site_xpos, data.site_xmat),
            (bodies, trace.body_poses[k], data.xpos, data.xmat),
        ):
            want = np.zeros((len(ids), 4, 4))
            want[:, :3, :3] = xmat[ids].reshape(-1, 3, 3)
            want[:, :3, 3] = xpos[ids]
            want[:, 3, 3] = 1.0
            np.testing.assert_array_equal(poses, want)
