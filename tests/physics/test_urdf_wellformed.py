"""``kinsim export --urdf`` writes well-formed XML (issue 23): Python's parser and lxml read
every export, a name with ``--`` included, and kinsim's own export goes through the
importer's limit pre-check (which skips files Python's parser refuses)."""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Any

import pytest
from lxml import etree  # type: ignore[import-untyped]  # no stubs installed

from kinsim.cli import main
from kinsim.errors import ModelFileError
from kinsim.ik.robot import load_robot
from kinsim.model.catalog import builtin_robot_names, models_root
from kinsim.physics.importer import import_robot
from kinsim.physics.urdf_export import urdf_text


def parse_both(text: str) -> tuple[ET.Element, Any]:
    """The text parsed by ``xml.etree`` and by lxml (each raises on ill-formed XML)."""
    return ET.fromstring(text), etree.fromstring(text.encode("utf-8"))


@pytest.mark.parametrize("name", builtin_robot_names())
def test_every_builtin_export_parses(name: str) -> None:
    robot = load_robot(name)
    std, lx = parse_both(urdf_text(robot))
    for root in (std, lx):
        assert root.tag == "robot"
        assert root.attrib["name"] == name
        moving = [j for j in root.findall("joint") if j.attrib["type"] != "fixed"]
        assert [j.attrib["name"] for j in moving] == list(robot.joint_names)


def test_a_name_with_double_dashes_parses(tmp_path: Path) -> None:
    text = (models_root() / "planar_3r" / "planar_3r.toml").read_text()
    text = re.sub(r'^name = "planar_3r"$', 'name = "arm--2-"', text, flags=re.M)
    path = tmp_path / "arm.toml"
    path.write_text(text)
    std, lx = parse_both(urdf_text(load_robot(path)))
    assert std.attrib["name"] == lx.attrib["name"] == "arm--2-"


@pytest.mark.parametrize("name", ["puma560", "stanford", "panda"])
def test_the_written_file_parses_and_imports_through_the_precheck(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], name: str
) -> None:
    out = tmp_path / f"{name}.urdf"
    assert main(["export", name, "--urdf", "-o", str(out)]) == 0
    capsys.readouterr()
    ET.parse(out)
    etree.parse(str(out))
    robot = load_robot(name)
    back = import_robot(out, tip=f"{name}_tool")
    assert back.certificate.passed
    # The pre-check reads kinsim's own export now: a limit turned upside down is refused
    # (MuJoCo alone would drop that range and take the joint as continuous).
    joint = robot.joint_names[0]
    text = out.read_text()
    head, rest = text.split(f'<joint name="{joint}"', 1)
    rest = re.sub(r'lower="[^"]*" upper="[^"]*"', 'lower="1" upper="-1"', rest, count=1)
    bad = tmp_path / "bad.urdf"
    bad.write_text(f'{head}<joint name="{joint}"{rest}')
    with pytest.raises(ModelFileError, match=f"joint '{joint}'.*lower is above upper"):
        import_robot(bad, tip=f"{name}_tool")
