"""Closed chains in MuJoCo: five-bar and quadruped models, loop closure, `kinsim check`."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from kinsim.cli import main
from kinsim.model.catalog import builtin_linkage_names, load_linkage, models_root
from kinsim.model.fivebar import fivebar_forward, fivebar_joint_angles
from kinsim.model.mechanism import planar_coordinates
from kinsim.model.quadruped import quadruped_ik
from kinsim.physics.check import check
from kinsim.physics.engine import mujoco
from kinsim.physics.harness import Simulation
from kinsim.physics.rig_linkage import loop_gap
from kinsim.physics.rigs import rig_for

LINKAGES = builtin_linkage_names()


@pytest.mark.parametrize("name", LINKAGES)
def test_committed_model_matches_and_steps_cleanly(name: str) -> None:
    linkage = load_linkage(name)
    path = models_root() / name / f"{name}.xml"
    assert path.read_text() == rig_for(linkage).model_xml()
    model = mujoco.MjModel.from_xml_path(str(models_root() / name / "scene.xml"))
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, 0)
    rng = np.random.default_rng(3)
    home = model.key_ctrl[0].copy()
    for k in range(round(1.0 / model.opt.timestep)):
        if k % 100 == 0:
            data.ctrl[:] = home + rng.uniform(-0.3, 0.3, model.nu)
        mujoco.mj_step(model, data)
    assert [data.warning[w].number for w in range(int(mujoco.mjtWarning.mjNWARNING))] == [0] * 7


def test_fivebar_home_keyframe_is_assembled() -> None:
    fb = load_linkage("fivebar")
    sim = Simulation(fb)
    m, d = sim.model, mujoco.MjData(sim.model)
    mujoco.mj_resetDataKeyframe(m, d, 0)
    mujoco.mj_kinematics(m, d)
    gap = np.linalg.norm(d.site_xpos[m.site("A").id] - d.site_xpos[m.site("A_right").id])
    assert gap <= 1e-12
    want = fivebar_forward(fb, [fb.home[0]], [fb.home[1]])
    k = want.modes.index(fb.home_mode)
    # The lecture's plane stands in the world through the task frame (vertical, x-z).
    world = fb.task_frame @ np.array([*want.end[0, k], 0.0, 1.0])
    np.testing.assert_allclose(d.site_xpos[m.site("E").id], world[:3], atol=1e-12)


def test_fivebar_loop_closes_while_moving() -> None:
    fb = load_linkage("fivebar")
    sim = Simulation(fb)
    dt = sim.settings.timestep
    t = np.arange(round(3.0 / dt) + 1) * dt
    w = 2 * math.pi * 0.5
    cmd = sim.model.key_ctrl[0][:2] + 0.3 * np.sin(w * t)[:, None] * np.array([1.0, -1.0])
    vel = 0.3 * w * np.cos(w * t)[:, None] * np.array([1.0, -1.0])
    trace = sim.run(t, cmd, vel)
    steady = t >= 0.2
    assert loop_gap(trace, (("A", "A_right"),))[steady].max() <= 1e-5  # 0.01 mm
    # The simulated passive joints follow the solver's forward solution of the cranks.
    pose = fivebar_forward(fb, trace.actuated[:, 0], trace.actuated[:, 1])
    k = pose.modes.index(fb.home_mode)
    want = fivebar_joint_angles(pose.angles[:, k])[:, :4]
    err = np.abs(np.angle(np.exp(1j * (trace.qpos - want))))
    assert err[steady].max() <= 1e-4
    # E in the world, against the solver's end point placed by the task frame (x-z plane).
    want_end = np.c_[pose.end[:, k], np.zeros(len(t)), np.ones(len(t))] @ fb.task_frame.T
    end = trace.site("E")[:, :3, 3]
    assert np.linalg.norm(end - want_end[:, :3], axis=1)[steady].max() <= 1e-5


def test_quadruped_body_follows_the_ik() -> None:
    qd = load_linkage("doggy")
    sim = Simulation(qd)
    dt = sim.settings.timestep
    t = np.arange(round(2.0 / dt) + 1) * dt
    home = np.array(qd.home)
    body = home + np.outer(np.sin(2 * math.pi * 0.5 * t), [0.03, 0.02, math.radians(5.0)])
    ik = quadruped_ik(qd, body)
    k = ik.branches.index(f"{qd.rear.knee}/{qd.front.knee}")
    assert ik.valid[:, k].all()
    trace = sim.run(t, ik.angles[:, k])
    steady = t >= 0.2
    gaps = loop_gap(trace, (("rear_foot", "rear_ground"), ("front_foot", "front_ground")))
    assert gaps[steady].max() <= 1e-5
    end = np.stack(planar_coordinates(sim.rig.output(trace)), axis=-1)
    assert np.abs(end - body)[steady].max() <= 1e-3
    assert end.shape == (t.size, 3)


@pytest.mark.parametrize("name", LINKAGES)
def test_linkage_check_passes(name: str) -> None:
    result = check(load_linkage(name), samples=16, seed=2)
    assert result.passed
    assert result.figures["closure_error"] <= 1e-5
    assert "tracking_error" not in result.judged


def test_cli_check_linkage(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["check", "fivebar", "--samples", "8", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["passed"] is True
    assert data["samples"] == 8
    assert main(["check", "doggy", "--samples", "4"]) == 0
    assert "max loop gap [m]" in capsys.readouterr().out
