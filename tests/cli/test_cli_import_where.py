"""``kinsim import`` where the user works (issue 23): it writes to ``./models/`` of the
current folder (found there by name afterwards), never into kinsim's own models; a
built-in name is refused; a missing or wrong ``--tip`` lists the candidate links and
sites; a URDF loads in memory with the model ``kinsim import`` writes, and both agree
with MuJoCo's own FK of the file."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import mujoco
import numpy as np
import pytest

from kinsim.cli import main
from kinsim.ik.robot import load_robot
from kinsim.model.catalog import MODELS_ENV, models_root
from kinsim.model.transforms import pose_error
from kinsim.physics.importer import load_description_robot

URDF = Path(__file__).resolve().parents[1] / "data" / "urdf"
UR5 = URDF / "ur5_robot.urdf"

MJCF = """<mujoco model="twig">
  <worldbody>
    <body name="a">
      <joint name="j1" type="hinge" axis="0 0 1" range="-1 1"/>
      <geom type="capsule" fromto="0 0 0 0.3 0 0" size="0.02"/>
      <site name="a_end" pos="0.3 0 0"/>
      <body name="b" pos="0.3 0 0">
        <joint name="j2" type="hinge" axis="0 1 0" range="-1 1"/>
        <geom type="capsule" fromto="0 0 0 0.2 0 0" size="0.02"/>
        <site name="tip_site" pos="0.2 0 0"/>
      </body>
    </body>
    <body name="lamp" pos="1 0 0">
      <geom type="sphere" size="0.05"/>
    </body>
  </worldbody>
</mujoco>
"""


def urdf_tip_candidates(path: Path) -> list[str]:
    """Links of a URDF with a moving joint between the root and them, from the XML."""
    root = ET.parse(path).getroot()
    parent: dict[str, tuple[str, bool]] = {}
    for joint in root.findall("joint"):
        child = joint.find("child").attrib["link"]  # type: ignore[union-attr]
        up = joint.find("parent").attrib["link"]  # type: ignore[union-attr]
        parent[child] = (up, joint.attrib["type"] != "fixed")

    def moved(link: str) -> bool:
        while link in parent:
            link, moving = parent[link]
            if moving:
                return True
        return False

    return [link.attrib["name"] for link in root.findall("link") if moved(link.attrib["name"])]


@pytest.fixture
def here(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    work = tmp_path / "work"
    work.mkdir()
    monkeypatch.chdir(work)
    monkeypatch.delenv(MODELS_ENV, raising=False)
    return work


@pytest.mark.slow  # two certificates of 10,000 MuJoCo configurations
def test_import_writes_to_the_current_folder_and_the_name_finds_it(
    here: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    elsewhere = tmp_path / "catalog"
    monkeypatch.setenv(MODELS_ENV, str(elsewhere))  # not where import writes
    assert main(["import", str(UR5), "--name", "arm", "--tip", "tool0"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert out[-1] == "  wrote models/arm/arm.toml, models/arm/arm.xml, models/arm/scene.xml"
    assert not any("note: " in line and "not searched" in line for line in out)
    assert sorted(p.name for p in (here / "models" / "arm").iterdir()) == [
        "arm.toml",
        "arm.xml",
        "scene.xml",
    ]
    assert not (models_root() / "arm").exists()
    assert not elsewhere.exists()
    robot = load_robot("arm")
    assert robot.source == here / "models" / "arm" / "arm.toml"
    assert main(["check", "arm", "--samples", "2000"]) == 0


def test_a_builtin_name_is_refused_and_an_unsearched_folder_noted(
    here: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["import", str(UR5), "--name", "puma560"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1
    assert "--name: 'puma560' is a built-in model" in err
    assert not (here / "models").exists()
    other = tmp_path / "other"
    assert main(["import", str(UR5), "--name", "arm", "--models", str(other)]) == 0
    out = capsys.readouterr().out
    assert f"note: {other} is not searched by name" in out
    assert f"add {other} to ${MODELS_ENV}" in out
    assert (other / "arm" / "arm.toml").is_file()
    # A folder of one's choosing may hold a built-in name; the note says how to load it.
    assert main(["import", str(UR5), "--name", "puma560", "--models", str(other)]) == 0
    out = capsys.readouterr().out
    assert "note: 'puma560' is a built-in model, which that name finds first" in out
    assert f"load {other / 'puma560' / 'puma560.toml'} by its path" in out


def test_the_default_folder_is_never_kinsims_own(
    capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    # Run from a kinsim checkout, ./models is the built-in catalog: refused by default.
    monkeypatch.chdir(models_root().parent)
    target = models_root() / "zz_never_written"
    try:
        assert main(["import", str(UR5), "--name", "zz_never_written"]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1
        assert "--models: ./models here is kinsim's own built-in models folder" in err
        assert not target.exists()
    finally:
        if target.exists():  # never leave a stray model in the checkout
            for f in target.iterdir():
                f.unlink()
            target.rmdir()


def test_a_wrong_tip_lists_the_candidate_links(
    here: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["import", str(UR5), "--tip", "nowhere"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1
    assert "--tip: no link, body or site named 'nowhere'" in err
    listed = err.split("candidate tips: links ", 1)[1].strip().split(", ")
    expected = urdf_tip_candidates(UR5)
    assert "tool0" in expected
    assert "base_link" not in expected
    assert sorted(listed) == sorted(expected)
    assert not (here / "models").exists()


def test_a_missing_tip_of_a_branched_tree_lists_the_candidates(
    here: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["import", str(URDF / "panda.urdf"), "--name", "arm"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1
    assert "the tree branches at 'panda_hand'" in err
    listed = err.split("candidate tips: links ", 1)[1].strip().split(", ")
    assert sorted(listed) == sorted(urdf_tip_candidates(URDF / "panda.urdf"))


def test_a_wrong_tip_of_an_mjcf_lists_links_and_sites(
    here: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    (here / "twig.xml").write_text(MJCF)
    assert main(["import", "twig.xml", "--tip", "lamp"]) == 2  # no joint on its way
    err = capsys.readouterr().err
    assert err.count("\n") == 1
    assert err.rstrip().endswith("candidate tips: links a, b; sites a_end, tip_site")
    assert main(["import", "twig.xml", "--tip", "tip_sit"]) == 2
    assert "candidate tips: links a, b; sites a_end, tip_site" in capsys.readouterr().err
    assert main(["import", "twig.xml", "--tip", "tip_site"]) == 0


def mujoco_fk(path: Path, body: str, joints: tuple[str, ...], q: np.ndarray) -> np.ndarray:
    """``world_T_body`` by MuJoCo alone, of the URDF without its meshes, at each ``q``."""
    root = ET.parse(path).getroot()
    for link in root.findall("link"):
        for tag in ("visual", "collision"):
            for element in link.findall(tag):
                link.remove(element)
    model = mujoco.MjModel.from_xml_string(ET.tostring(root, encoding="unicode"))
    data = mujoco.MjData(model)
    adr = [int(model.jnt_qposadr[model.joint(j).id]) for j in joints]
    out = np.zeros((len(q), 4, 4))
    for i, qi in enumerate(q):
        data.qpos[:] = 0.0
        data.qpos[adr] = qi
        mujoco.mj_kinematics(model, data)
        out[i, :3, :3] = data.body(body).xmat.reshape(3, 3)
        out[i, :3, 3] = data.body(body).xpos
        out[i, 3, 3] = 1.0
    return out


@pytest.mark.slow  # two certificates of 10,000 MuJoCo configurations
def test_a_urdf_in_memory_equals_the_imported_model_and_mujoco(
    here: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    in_memory = load_description_robot(UR5, tip="wrist_3_link", name="arm")
    assert main(["import", str(UR5), "--name", "arm", "--tip", "wrist_3_link"]) == 0
    capsys.readouterr()
    imported = load_robot("arm")
    q = in_memory.random_q(2000, np.random.default_rng(2312))
    same = pose_error(in_memory.fk(q), imported.fk(q))
    assert same.position.max() <= 1e-12
    assert same.rotation.max() <= 1e-12
    ref = mujoco_fk(UR5, "wrist_3_link", in_memory.joint_names, q)
    err = pose_error(in_memory.fk(q), ref)
    assert err.position.max() <= 1e-9
    assert err.rotation.max() <= 1e-9
