"""``kinsim import`` keeps the file's dynamics: link masses, centres of mass, inertias,
torque and velocity limits; inertias MuJoCo refuses never stop an import.

Reference: MuJoCo's own compile of the vendor's URDF (meshes removed, nothing else), its
``subtree_com`` and ``body_subtreemass`` at the same joint values: the centre of mass of
link *k* with everything fixed to it is the subtree of joint *k*'s body less the subtree of
joint *k* + 1's body. The vendor files are unmodified copies (``tests/data/urdf``).
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import mujoco
import numpy as np
import pytest

from kinsim.cli import main
from kinsim.ik.robot import load_robot
from kinsim.model.chain import SerialChain
from kinsim.physics.description import find_chain, load_description
from kinsim.physics.importer import import_robot

URDF = Path(__file__).resolve().parents[1] / "data" / "urdf"

# file, tip: arms whose moving bodies all hang below the first joint
ARMS = [
    ("ur5_robot.urdf", "tool0"),
    ("panda.urdf", "panda_link8"),
    ("z1.urdf", "gripperStator"),
    ("kinova.urdf", "j2s6s200_end_effector"),
]
# file, tip, what the notice says: MuJoCo refused these for their inertias
REFUSED = [
    ("anymal-kinova.urdf", "j2s6s200_end_effector", "balanced by MuJoCo"),
    ("b1-z1.urdf", "gripperStator", "balanced by MuJoCo"),
    ("romeo_small.urdf", "RWristYawLink", "balanced by MuJoCo"),
    ("tiago.urdf", "arm_7_link", "dropped (kinematics only"),
]


def mujoco_of_the_file(path: Path, balance: bool = True) -> Any:
    """The URDF as MuJoCo compiles it: only the (missing) mesh geoms removed."""
    spec = mujoco.MjSpec.from_file(str(path))
    for geom in list(spec.geoms):
        if geom.type == mujoco.mjtGeom.mjGEOM_MESH:
            spec.delete(geom)
    for mesh in list(spec.meshes):
        spec.delete(mesh)
    spec.compiler.balanceinertia = balance
    return spec.compile()


@pytest.mark.parametrize(("file", "tip"), ARMS, ids=[a[0] for a in ARMS])
def test_link_masses_and_world_centres_of_mass_are_the_files(file: str, tip: str) -> None:
    got = import_robot(URDF / file, tip=tip)
    assert got.certificate.passed
    model = mujoco_of_the_file(URDF / file)
    data = mujoco.MjData(model)
    chain = find_chain(load_description(URDF / file), None, tip)
    bodies = [int(model.jnt_bodyid[j]) for j in chain.joints]
    qadr = [int(model.jnt_qposadr[j]) for j in chain.joints]
    links = [row.link for row in got.table.rows]
    assert all(link is not None for link in links)
    # Masses: joint k's subtree less joint k + 1's (the fixed links summed in).
    sub = [float(model.body_subtreemass[b]) for b in bodies] + [0.0]
    for k, link in enumerate(links):
        assert link is not None
        assert link.mass == pytest.approx(sub[k] - sub[k + 1], rel=1e-12, abs=1e-12)
        assert link.source == f"imported from {file}"
    # The whole moving arm: the file's total mass less what does not move (the base).
    fixed = sum(
        float(model.body_mass[b]) for b in range(model.nbody) if not _below(model, b, bodies[0])
    )
    total = sum(link.mass for link in links if link is not None)
    assert total == pytest.approx(mujoco.mj_getTotalmass(model) - fixed, rel=1e-12)
    chain_k = SerialChain(got.table.to_modified())
    worst: list[float] = []
    rng = np.random.default_rng(20)
    for q in rng.uniform(-math.pi, math.pi, (20, got.table.dof)):
        q = np.clip(q, [r.lower for r in got.table.rows], [r.upper for r in got.table.rows])
        data.qpos[:] = model.qpos0
        data.qpos[qadr] = q
        mujoco.mj_forward(model, data)
        frames = chain_k.fk_all(q)
        for k, link in enumerate(links):
            assert link is not None
            ours = frames[k + 1][:3, :3] @ np.array(link.com) + frames[k + 1][:3, 3]
            m1 = sub[k]
            m2 = sub[k + 1]
            theirs = m1 * data.subtree_com[bodies[k]]
            if k + 1 < len(bodies):
                theirs = theirs - m2 * data.subtree_com[bodies[k + 1]]
            theirs = theirs / (m1 - m2)
            assert np.abs(ours - theirs).max() <= 1e-9, (file, k)
            worst.append(float(np.abs(ours - theirs).max()))
            if m1 - m2 == float(model.body_mass[bodies[k]]):
                # One body alone (nothing fixed to it): MuJoCo's xipos itself.
                assert np.abs(ours - data.xipos[bodies[k]]).max() <= 1e-9, (file, k)
    assert max(worst) <= 1e-9  # seen: 4e-16 (z1) to 7e-12 m (UR5)


def _below(model: Any, b: int, top: int) -> bool:
    while b > 0:
        if b == top:
            return True
        b = int(model.body_parentid[b])
    return False


def test_torque_and_velocity_limits_are_the_files() -> None:
    got = import_robot(URDF / "ur5_robot.urdf", tip="tool0")
    assert [r.torque for r in got.table.rows] == [150.0] * 3 + [28.0] * 3
    assert [r.velocity for r in got.table.rows] == pytest.approx([3.15] * 3 + [3.2] * 3)
    panda = import_robot(URDF / "panda.urdf", tip="panda_link8")
    assert [r.torque for r in panda.table.rows] == [87.0] * 4 + [12.0] * 3


def test_effort_zero_is_no_limit_and_a_fixed_flange_adds_its_mass(tmp_path: Path) -> None:
    inertial = (
        '<inertial><origin xyz="{x} 0 0"/><mass value="{m}"/>'
        '<inertia ixx="0.01" iyy="0.02" izz="0.02" ixy="0" ixz="0" iyz="0"/></inertial>'
    )
    path = tmp_path / "hand.urdf"
    path.write_text(
        '<robot name="hand"><link name="base"/>'
        '<joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>'
        '<axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="0" velocity="2"/></joint>'
        f'<link name="l1">{inertial.format(x=0.25, m=2)}</link>'
        '<joint name="f" type="fixed"><parent link="l1"/><child link="flange"/>'
        '<origin xyz="0.5 0 0"/></joint>'
        f'<link name="flange">{inertial.format(x=0.0, m=1)}</link></robot>'
    )
    got = import_robot(path, tip="flange")
    row = got.table.rows[0]
    assert row.torque == math.inf
    assert "joint j1: effort 0, taken as no torque limit" in got.notes
    assert row.velocity == pytest.approx(2.0)
    link = row.link
    assert link is not None
    # Hand-derived: 2 kg at x = 0.25 and 1 kg at x = 0.5: 3 kg at x = 1/3; about it
    # iyy = izz = 0.02 + 0.02 + 2 (1/12)^2 + 1 (1/6)^2 = 0.04 + 1/24, ixx = 0.02.
    assert link.mass == 3.0
    assert link.com == pytest.approx((1 / 3, 0.0, 0.0), abs=1e-15)
    assert link.inertia == pytest.approx((0.02, 0.04 + 1 / 24, 0.04 + 1 / 24, 0, 0, 0), abs=1e-15)


@pytest.mark.slow
@pytest.mark.parametrize(("file", "tip", "notice"), REFUSED, ids=[r[0] for r in REFUSED])
def test_files_mujoco_refused_for_their_inertias_import(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, file: str, tip: str, notice: str
) -> None:
    with pytest.raises(ValueError, match="inertia"):
        mujoco_of_the_file(URDF / file, balance=False)
    argv = ["import", str(URDF / file), "--tip", tip, "--models", str(tmp_path), "--json"]
    assert main([*argv, "--name", "arm"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["certificate"]["passed"] is True
    assert out["certificate"]["position_error_m"] <= 1e-9
    assert out["certificate"]["rotation_error_rad"] <= 1e-9
    assert any(notice in n for n in out["notes"])
    assert all("\n" not in n for n in out["notes"])
    robot = load_robot(tmp_path / "arm" / "arm.toml")
    assert all(row.link is not None for row in robot.table.rows)


@pytest.mark.slow
@pytest.mark.parametrize("convention", ["modified", "standard"])
def test_the_written_model_file_round_trips_the_dynamics(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, convention: str
) -> None:
    for file, tip in ARMS[:2]:
        got = import_robot(URDF / file, tip=tip, convention=convention)
        argv = ["import", str(URDF / file), "--tip", tip, "--name", "arm", "--force"]
        assert main([*argv, "--models", str(tmp_path), "--convention", convention]) == 0
        capsys.readouterr()
        back = load_robot(tmp_path / "arm" / "arm.toml").table
        for ours, theirs in zip(got.table.rows, back.rows, strict=True):
            assert ours.link is not None
            assert theirs.link is not None
            assert theirs.link.mass == pytest.approx(ours.link.mass, rel=1e-12)
            assert theirs.link.com == pytest.approx(ours.link.com, abs=1e-12)
            assert theirs.link.inertia == pytest.approx(ours.link.inertia, abs=1e-12)
            assert theirs.link.source == ours.link.source
            assert theirs.torque == ours.torque
            assert theirs.velocity == pytest.approx(ours.velocity, rel=1e-12)
