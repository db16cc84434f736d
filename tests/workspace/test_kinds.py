"""Each mechanism kind answers for its own workspace (issue 22): the modules that build,
show, record and ask for workspace maps hold no ``isinstance`` on a mechanism kind; they
ask the kind's mapper (``kinsim.workspace.kinds.mapper_for``). Read from the source."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

KINSIM = Path(__file__).resolve().parents[2] / "kinsim"
KINDS = {"Robot", "RedundantRobot", "SerialChain", "FiveBar", "Quadruped", "DHTable"}
"""The classes a mechanism kind is (and what a serial one is made of)."""
CALLERS = sorted(
    [*(KINSIM / "workspace").glob("*.py")]
    + [KINSIM / "cli" / "workspace.py", KINSIM / "recording" / "workspace.py"]
    + [KINSIM / "jobs" / "workspace.py"]
)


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


@pytest.mark.parametrize("path", CALLERS, ids=lambda p: p.relative_to(KINSIM.parent).as_posix())
def test_no_isinstance_on_a_kind(path: Path) -> None:
    assert kind_checks(path.read_text()) == []


def test_the_scan_finds_every_spelling_of_a_kind_check() -> None:
    source = (
        "isinstance(m, Robot)\n"
        "isinstance(m, FiveBar | Quadruped)\n"
        "isinstance(m, (SerialChain, int))\n"
        "isinstance(m, robot.Robot)\n"
        "isinstance(value, int)\n"
    )
    assert kind_checks(source) == [1, 2, 3, 4]
