"""Each mechanism kind answers for itself (issue 22): outside a kind's own modules no
module of kinsim holds an ``isinstance`` on a mechanism kind. Workspace maps ask the kind's
mapper (``kinsim.workspace.kinds``), MuJoCo its rig (``kinsim.physics.rigs``), planning the
mechanism's ``path_solver``, joint rates, perturbations and a user's IK its ``chain``.
Read from the source."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

KINSIM = Path(__file__).resolve().parents[1] / "kinsim"
KINDS = {
    "Robot",
    "RedundantRobot",
    "UserIK",
    "SerialChain",
    "PlanarLinkage",
    "FiveBar",
    "Quadruped",
    "DHTable",
}
"""The classes a mechanism kind is (and what a serial one is made of)."""
OWN = {
    "model/modelfile.py": "reads each kind from its model file",
    "model/catalog.py": "finds a model file and reads it (a linkage asked for, a table found)",
    "ik/robot.py": "makes the serial kind (a Robot) of a DH table read from a file",
}
"""The modules where a kind is made, and why they may ask which kind they read."""
MODULES = sorted(KINSIM.rglob("*.py"))


def kind_checks(source: str) -> list[int]:
    """Lines of ``isinstance(x, K)`` (``K`` or a tuple or union of them) with ``K`` a kind."""
    lines = []
    for node in ast.walk(ast.parse(source)):
        if not (isinstance(node, ast.Call) and getattr(node.func, "id", None) == "isinstance"):
            continue
        if len(node.args) == 2:
            names = {getattr(n, "id", getattr(n, "attr", None)) for n in ast.walk(node.args[1])}
            if names & KINDS:
                lines.append(node.lineno)
    return lines


def test_no_module_asks_which_kind_a_mechanism_is() -> None:
    found = {
        p.relative_to(KINSIM).as_posix(): kind_checks(p.read_text())
        for p in MODULES
        if p.relative_to(KINSIM).as_posix() not in OWN
    }
    assert {k: v for k, v in found.items() if v} == {}


@pytest.mark.parametrize("module", sorted(OWN))
def test_the_modules_allowed_to_ask_still_do(module: str) -> None:
    """An entry of OWN that no longer asks is stale: remove it."""
    assert kind_checks((KINSIM / module).read_text())


def test_the_scan_finds_every_spelling_of_a_kind_check() -> None:
    source = (
        "isinstance(m, Robot)\n"
        "isinstance(m, FiveBar | Quadruped)\n"
        "isinstance(m, (SerialChain, int))\n"
        "isinstance(m, robot.Robot)\n"
        "isinstance(value, int)\n"
    )
    assert kind_checks(source) == [1, 2, 3, 4]
