"""A run's verdict is decided in one place (:func:`kinsim.scenario.verdict.judge`): no
other module of kinsim makes a :class:`~kinsim.scenario.verdict.Verdict`, names one
(``decide``), compares a verdict with what its scenario expects or a figure with a judged
tolerance; and a :class:`~kinsim.scenario.result.ScenarioResult` holds its verdict rather
than copies of its figures."""

from __future__ import annotations

import ast
import dataclasses
import math
from pathlib import Path

import pytest

from kinsim.scenario.result import ScenarioResult
from kinsim.scenario.verdict import Verdict

PACKAGE = Path(__file__).resolve().parents[2] / "kinsim"

DECIDERS = {"scenario/verdict.py"}
"""The modules allowed to decide a verdict."""

JUDGED_TOLERANCES = {"consistency", "tracking", "tracking_rot", "task", "task_rot", "clearance"}
"""The :class:`~kinsim.scenario.spec.Tolerances` a verdict judges figures against."""


def _name(node: ast.AST) -> str:
    """What an operand is called: a name, an attribute, a string key (``s["verdict"]``,
    ``s.get("verdict")``); empty otherwise."""
    if isinstance(node, ast.Name):
        return node.id
    if isinstance(node, ast.Attribute):
        return node.attr
    key: ast.AST | None = None
    if isinstance(node, ast.Subscript):
        key = node.slice
    elif isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute) and node.args:
        key = node.args[0]
    if isinstance(key, ast.Constant) and isinstance(key.value, str):
        return key.value
    return ""


def _is_tolerance(node: ast.AST) -> bool:
    """``tol.tracking``, ``scenario.tolerances.task``, ...: a judged tolerance."""
    return (
        isinstance(node, ast.Attribute)
        and node.attr in JUDGED_TOLERANCES
        and _name(node.value) in ("tol", "tolerances")
    )


def decisions(source: str) -> list[str]:
    """Where ``source`` decides a verdict: ``line: what``."""
    found = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Call) and _name(node.func) in ("Verdict", "decide"):
            found.append(f"{node.lineno}: {_name(node.func)}(...)")
        if isinstance(node, ast.Compare):
            names = [_name(n).lower() for n in (node.left, *node.comparators)]
            if any("verdict" in n for n in names) and any("expect" in n for n in names):
                found.append(f"{node.lineno}: a verdict compared with its expectation")
            if any(_is_tolerance(n) for n in (node.left, *node.comparators)):
                found.append(f"{node.lineno}: a figure compared with a tolerance")
    return found


@pytest.mark.parametrize(
    "source",
    [
        "v = Verdict('pass', 'pass', ())",
        "v = verdict.Verdict(**figures)",
        "kind = decide((), (), (), (), 0)",
        "ok = self.verdict == self.expected",
        "ok = summary['verdict'] != summary.get('expected')",
        "ok = verdict == expected == 'pass'",
        "if tmax > tol.tracking: pass",
        "bad = distance < scenario.tolerances.clearance",
    ],
)
def test_each_way_of_deciding_a_verdict_is_found(source: str) -> None:
    assert decisions(source)


@pytest.mark.parametrize(
    "source",
    [
        "ok = result.ok",
        "ok = all(r.ok for r in results)",
        "v = judge(tally, tol, expect, task=task)",
        "same = a.verdict == b.verdict",
        "late = tol.settle > t",
    ],
)
def test_reading_a_verdict_is_not_deciding_one(source: str) -> None:
    assert not decisions(source)


def test_only_the_verdict_module_decides_a_verdict() -> None:
    where = {}
    for path in sorted(PACKAGE.rglob("*.py")):
        found = decisions(path.read_text(encoding="utf-8"))
        if found:
            where[path.relative_to(PACKAGE).as_posix()] = found
    assert set(where) == DECIDERS, {k: v for k, v in where.items() if k not in DECIDERS}


def test_a_result_holds_its_verdict_and_declares_none_of_its_figures() -> None:
    own = {f.name for f in dataclasses.fields(ScenarioResult)}
    figures = {f.name for f in dataclasses.fields(Verdict)}
    assert not own & figures, own & figures
    assert [f.name for f in dataclasses.fields(ScenarioResult) if f.type == "Verdict"] == [
        "outcome"
    ]


def test_a_result_reads_every_figure_of_its_verdict_by_the_same_name() -> None:
    physical = {"min_clearance": 0.01, "min_clearance_pair": "floor / link3"}
    verdict = Verdict(
        "collision", "pass", ("a", "b"), 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, math.nan, 7, 8,
        physical=physical, limits={"max_tracking": 1e-3},
    )  # fmt: skip
    result = ScenarioResult("s", "puma560", 10, verdict)
    for f in dataclasses.fields(Verdict):
        mine, its = getattr(result, f.name), getattr(verdict, f.name)
        assert mine is its, f.name
    assert result.ok is False
    with pytest.raises(dataclasses.FrozenInstanceError):
        result.max_tracking = 0.0  # type: ignore[misc]
