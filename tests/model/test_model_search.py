"""Where a model name is found (issue 23): the built-in models, then ``./models/<name>/`` of
the current folder, then each folder of ``$KINSIM_MODELS``; the first wins. Which model was
found is told by its FK: each folder holds a two-link planar arm of other link lengths, and
its tool position is the planar arm's closed form, written here by hand."""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np
import pytest

import kinsim
from kinsim.cli import main
from kinsim.errors import ModelFileError, UnknownRobotError
from kinsim.model.catalog import MODELS_ENV, builtin_models, found_models, model_path, models_root

ARM = """name = "{name}"
convention = "modified"
angle_unit = "deg"
length_unit = "m"

[[joints]]
type = "R"
alpha = 0.0
a = 0.0
d = 0.0
theta = 0.0
limits = [-180.0, 180.0]

[[joints]]
type = "R"
alpha = 0.0
a = {l1}
d = 0.0
theta = 0.0
limits = [-180.0, 180.0]

[tool]
xyz = [{l2}, 0.0, 0.0]
rpy = [0.0, 0.0, 0.0]
"""


def write_arm(folder: Path, name: str, l1: float, l2: float) -> Path:
    """``folder/<name>/<name>.toml``: a planar 2R arm of links ``l1``, ``l2`` [m]."""
    path = folder / name / f"{name}.toml"
    path.parent.mkdir(parents=True)
    path.write_text(ARM.format(name=name, l1=l1, l2=l2))
    return path


def assert_is_arm(robot: kinsim.Robot, l1: float, l2: float) -> None:
    """The tool position is the planar 2R arm's: ``l1 (c1, s1) + l2 (c12, s12)``."""
    q = np.random.default_rng(23).uniform(-np.pi, np.pi, (200, 2))
    p = robot.fk(q)[:, :3, 3]
    q12 = q[:, 0] + q[:, 1]
    x = l1 * np.cos(q[:, 0]) + l2 * np.cos(q12)
    y = l1 * np.sin(q[:, 0]) + l2 * np.sin(q12)
    assert np.abs(p[:, 0] - x).max() <= 1e-12
    assert np.abs(p[:, 1] - y).max() <= 1e-12
    assert np.abs(p[:, 2]).max() <= 1e-12


@pytest.fixture
def here(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """A fresh current folder, no ``$KINSIM_MODELS``."""
    work = tmp_path / "work"
    work.mkdir()
    monkeypatch.chdir(work)
    monkeypatch.delenv(MODELS_ENV, raising=False)
    return work


def test_a_name_finds_the_current_folders_models(here: Path) -> None:
    write_arm(here / "models", "arm", 0.7, 0.3)
    assert_is_arm(kinsim.load_robot("arm"), 0.7, 0.3)
    mech = kinsim.load_mechanism("arm")
    assert isinstance(mech, kinsim.Robot)
    assert_is_arm(mech, 0.7, 0.3)
    assert model_path("arm") == here / "models" / "arm" / "arm.toml"


def test_a_builtin_name_shadows_a_local_folder(here: Path) -> None:
    # A two-link arm named puma560 in ./models: the name still means the built-in PUMA.
    write_arm(here / "models", "puma560", 0.7, 0.3)
    robot = kinsim.load_robot("puma560")
    assert robot.dof == 6
    assert robot.source == models_root() / "puma560" / "puma560.toml"
    # By its path the local file is still what it is.
    assert_is_arm(kinsim.load_robot(here / "models" / "puma560" / "puma560.toml"), 0.7, 0.3)


def test_kinsim_models_with_two_folders(
    here: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    first, second = tmp_path / "first", tmp_path / "second"
    write_arm(first, "both", 0.4, 0.1)
    write_arm(second, "both", 0.9, 0.2)
    write_arm(second, "only2", 0.6, 0.5)
    monkeypatch.setenv(MODELS_ENV, os.pathsep.join([str(first), "", str(second)]))
    assert_is_arm(kinsim.load_robot("both"), 0.4, 0.1)  # the first folder wins
    assert_is_arm(kinsim.load_robot("only2"), 0.6, 0.5)  # the second is searched too
    # ./models comes before $KINSIM_MODELS.
    write_arm(here / "models", "both", 0.8, 0.05)
    assert_is_arm(kinsim.load_robot("both"), 0.8, 0.05)


def test_an_unknown_name_lists_where_it_looked(
    here: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    with pytest.raises(UnknownRobotError) as info:
        kinsim.load_robot("nosuch")
    text = str(info.value)
    assert text.startswith("nosuch: no such robot; expected a built-in name (")
    assert f"{models_root()} (built-in)" in text
    assert f"{here / 'models'} (./models)" in text
    assert text.endswith(f"${MODELS_ENV} is not set")
    a, b = tmp_path / "a", tmp_path / "b"
    monkeypatch.setenv(MODELS_ENV, f"{a}{os.pathsep}{b}")
    for load in (kinsim.load_robot, kinsim.load_mechanism, kinsim.load_linkage):
        with pytest.raises(kinsim.KinsimError) as raised:
            load("nosuch")
        text = str(raised.value)
        assert "\n" not in text
        assert text.endswith(
            f"looked for nosuch/nosuch.toml in {models_root()} (built-in), "
            f"{here / 'models'} (./models), {a} (${MODELS_ENV}), {b} (${MODELS_ENV})"
        ), text


def test_a_urdf_or_mjcf_path_says_how_to_import_it(here: Path) -> None:
    (here / "arm.urdf").write_text('<robot name="arm"><link name="base"/></robot>\n')
    (here / "arm.xml").write_text("<mujoco/>\n")
    for file, kind in (("arm.urdf", "a URDF"), ("arm.xml", "an MJCF")):
        with pytest.raises(ModelFileError) as info:
            kinsim.load_robot(file)
        text = str(info.value)
        assert "TOML" not in text
        assert text.startswith(f"{file}: {kind}")
        assert f"`kinsim import {file} --name arm`" in text
        assert "load_robot('arm')" in text
        assert "load_description_robot" in text
    # kinsim's own MJCF of a model points to the model file beside it.
    with pytest.raises(ModelFileError, match=r"puma560\.toml: expected that model file"):
        kinsim.load_robot(models_root() / "puma560" / "puma560.xml")


def test_the_cli_finds_local_names_and_lists_the_places(
    here: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    write_arm(here / "models", "arm", 0.7, 0.3)
    assert main(["fk", "arm", "--q", "90,0", "--deg", "--json"]) == 0
    tool = np.array(json.loads(capsys.readouterr().out)["tool"]["matrix"])
    assert np.abs(tool[:3, 3] - [0.0, 1.0, 0.0]).max() <= 1e-12  # both links along y
    assert main(["fk", "nosuch", "--q", "0,0"]) == 2
    err = capsys.readouterr().err
    assert len(err.splitlines()) == 1
    assert f"{here / 'models'} (./models)" in err
    assert main(["fk", "arm.urdf", "--q", "0,0"]) == 2  # no such file: no how-to
    assert "no such robot" in capsys.readouterr().err


def test_a_scenario_relative_path_stays_relative_to_its_folder(here: Path, tmp_path: Path) -> None:
    write_arm(tmp_path / "scen", "arm", 0.7, 0.3)
    found = model_path("arm/arm.toml", relative_to=tmp_path / "scen")
    assert found == tmp_path / "scen" / "arm" / "arm.toml"
    # A name is a name wherever the scenario lies: the built-in one.
    assert model_path("puma560", relative_to=tmp_path) == models_root() / "puma560" / "puma560.toml"


def test_found_models_lists_each_name_once_in_search_order(
    here: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    env = tmp_path / "env"
    write_arm(here / "models", "puma560", 0.7, 0.3)  # shadowed by the built-in
    write_arm(here / "models", "zeta", 0.7, 0.3)
    write_arm(env, "alpha", 0.7, 0.3)
    write_arm(env, "zeta", 0.4, 0.3)  # shadowed by ./models
    (env / "notes").mkdir()  # a folder without <name>.toml is no model
    monkeypatch.setenv(MODELS_ENV, str(env))
    found = found_models()
    builtin = list(builtin_models())
    assert list(found) == [*builtin, "zeta", "alpha"]
    assert found["puma560"] == models_root() / "puma560" / "puma560.toml"
    assert found["zeta"] == here / "models" / "zeta" / "zeta.toml"
    assert found["alpha"] == env / "alpha" / "alpha.toml"
    assert all(model_path(name) == path for name, path in found.items())
