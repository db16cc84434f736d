"""Real vendor descriptions through the whole pipeline: ``kinsim import`` (certificate
<= 1e-9 against MuJoCo's FK of the vendor's own URDF), kinsim's IK on the imported table
checked against the vendor file's kinematics, ``kinsim check``, and one short scenario in
physics (``kinsim run``).

The URDFs are unmodified copies from ``example-robot-data`` 6.0.0 (``tests/data/urdf``,
with their licences); the meshes they name are absent, which must not matter.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from kinsim.cli import main
from kinsim.ik.robot import Robot, load_robot
from kinsim.model.transforms import matrix_to_rpy, pose_error
from kinsim.physics.description import chain_fk, find_chain, load_description

URDF = Path(__file__).resolve().parents[1] / "data" / "urdf"

# file, model name, tip link (None: the end of the one chain), joints
ARMS = [
    ("ur3_robot.urdf", "ur3", "tool0", 6),
    ("ur5_robot.urdf", "ur5", "tool0", 6),
    ("ur10_robot.urdf", "ur10", "tool0", 6),
    ("panda.urdf", "panda_erd", "panda_link8", 7),
    ("kinova.urdf", "jaco2", "j2s6s200_end_effector", 6),
    ("xarm7.urdf", "xarm7", None, 7),
    ("z1.urdf", "z1", "gripperStator", 6),
    ("so100.urdf", "so100", "gripper", 5),
]
IDS = [a[1] for a in ARMS]


@pytest.fixture(scope="module")
def models(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tmp_path_factory.mktemp("vendor_models")


def imported(models: Path, name: str) -> Robot:
    path = models / name / f"{name}.toml"
    if not path.exists():
        pytest.skip(f"{name} was not imported (its import test failed)")
    return load_robot(path)


@pytest.mark.parametrize(("file", "name", "tip", "dof"), ARMS, ids=IDS)
def test_import_certificate(
    capsys: pytest.CaptureFixture[str],
    models: Path,
    file: str,
    name: str,
    tip: str | None,
    dof: int,
) -> None:
    argv = ["import", str(URDF / file), "--name", name, "--models", str(models), "--json"]
    assert main(argv + (["--tip", tip] if tip else [])) == 0
    out = json.loads(capsys.readouterr().out)
    cert = out["certificate"]
    assert cert["samples"] >= 10_000
    assert cert["position_error_m"] <= 1e-9
    assert cert["rotation_error_rad"] <= 1e-9
    assert cert["passed"] is True
    assert len(out["joints"]) == dof
    assert [Path(p).name for p in out["written"]] == [f"{name}.toml", f"{name}.xml", "scene.xml"]


@pytest.mark.parametrize(("file", "name", "tip", "dof"), ARMS, ids=IDS)
def test_ik_reaches_targets_in_the_vendor_file(
    models: Path, file: str, name: str, tip: str | None, dof: int
) -> None:
    robot = imported(models, name)
    rng = np.random.default_rng(4)
    q = robot.random_q(200, rng)
    targets = robot.fk(q)
    batch = robot.ik_batch(targets)
    assert batch.reachable.all(), f"{name}: {batch.method} missed {int((~batch.reachable).sum())}"
    k = np.argmax(batch.valid, axis=1)
    solved = batch.q[np.arange(len(q)), k]
    assert robot.within_limits(solved).all()
    # The solutions, put into the vendor's own file as MuJoCo loads it, reach the targets.
    desc = load_description(URDF / file)
    chain = find_chain(desc, None, tip)
    err = pose_error(chain_fk(desc, chain, solved), targets)
    assert err.position.max() <= 1e-9
    assert err.rotation.max() <= 1e-9


@pytest.mark.parametrize(("file", "name", "tip", "dof"), ARMS, ids=IDS)
def test_kinsim_check(
    capsys: pytest.CaptureFixture[str],
    models: Path,
    file: str,
    name: str,
    tip: str | None,
    dof: int,
) -> None:
    robot = imported(models, name)
    assert main(["check", str(robot.source), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["passed"] is True
    assert out["samples"] == 10_000


def scenario_text(robot: Robot) -> str:
    """A short line from a well-conditioned pose (a branch tour of one pose for an arm of
    fewer than six joints, which cannot hold an orientation along a line)."""
    rng = np.random.default_rng(2)
    mid = robot.limits.mean(axis=1)
    qs = mid + (robot.random_q(64, rng) - mid) * 0.6
    q0 = qs[int(np.argmax(robot.manipulability(qs)))]
    start = robot.fk(q0)

    def vec(v: np.ndarray) -> str:
        return ", ".join(repr(float(x)) for x in v)

    pose = f"{{ xyz = [{vec(start[:3, 3])}], rpy = [{vec(matrix_to_rpy(start[:3, :3]))}] }}"
    head = f'robot = "{robot.source}"\nangle_unit = "rad"\nlength_unit = "m"\n[path]\n'
    if robot.dof < 6:
        return head + f'kind = "branch_tour"\nduration = 1.0\npose = {pose}\n'
    end = start[:3, 3] + np.array([0.03, 0.02, -0.02])
    return head + (
        f'kind = "line"\nduration = 1.0\nstart = {pose}\nend = {{ xyz = [{vec(end)}] }}\n'
        f"[ik]\nq_start = [{vec(q0)}]\n"
    )


@pytest.mark.slow
@pytest.mark.parametrize(("file", "name", "tip", "dof"), ARMS, ids=IDS)
def test_one_scenario_in_physics(
    capsys: pytest.CaptureFixture[str],
    models: Path,
    file: str,
    name: str,
    tip: str | None,
    dof: int,
) -> None:
    robot = imported(models, name)
    path = models / f"{name}_short.toml"
    path.write_text(scenario_text(robot))
    assert main(["run", str(path), "--no-record", "--json"]) == 0
    result = json.loads(capsys.readouterr().out)["results"][0]
    assert result["verdict"] == "pass", result["reasons"]
    assert result["ik_failures"] == 0
    assert result["max_consistency_m"] <= 1e-9
    assert result["max_task_mm"] <= 1.0
