"""Every package's docstring lists each of its modules, one line each (issue 22): a line
``- ``name``: what it is`` per module and subpackage, in the ``__init__.py`` docstring. A
module missing from the list, a listed one that does not exist, one listed twice or an
entry running onto a second line fails, naming the package and the module."""

from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest

KINSIM = Path(__file__).resolve().parents[1] / "kinsim"
ENTRY = re.compile(r"^- ``([A-Za-z_][A-Za-z0-9_]*)``: \S")
"""One entry: ``- ``name``: what it is``."""


def packages(root: Path) -> list[Path]:
    """Every package folder under (and including) ``root``."""
    return sorted(
        p.parent for p in root.rglob("__init__.py") if "__pycache__" not in p.parent.parts
    )


def modules(package: Path) -> set[str]:
    """The package's modules (``*.py`` but ``__init__``) and subpackages."""
    files = {p.stem for p in package.glob("*.py") if p.name != "__init__.py"}
    return files | {d.name for d in package.iterdir() if (d / "__init__.py").is_file()}


def problems(package: Path) -> list[str]:
    """What is wrong with the package docstring's list of modules (empty: nothing)."""
    doc = ast.get_docstring(ast.parse((package / "__init__.py").read_text())) or ""
    lines = doc.splitlines()
    listed: list[str] = []
    found: list[str] = []
    for i, line in enumerate(lines):
        match = ENTRY.match(line)
        if match is None:
            continue
        listed.append(match.group(1))
        after = lines[i + 1] if i + 1 < len(lines) else ""
        if after.strip() and not ENTRY.match(after):
            found.append(f"{match.group(1)}: its entry runs onto a second line")
    name = package.name
    found += [f"{m}: listed twice" for m in sorted({m for m in listed if listed.count(m) > 1})]
    have = modules(package)
    found += [
        f"{m}: a module of {name} its docstring does not list" for m in sorted(have - set(listed))
    ]
    found += [
        f"{m}: listed in {name}'s docstring, no such module" for m in sorted(set(listed) - have)
    ]
    return found


@pytest.mark.parametrize(
    "package", packages(KINSIM), ids=lambda p: p.relative_to(KINSIM.parent).as_posix()
)
def test_a_package_docstring_lists_each_of_its_modules_in_one_line(package: Path) -> None:
    assert problems(package) == []


def test_the_check_finds_a_missing_a_ghost_a_twice_listed_and_a_long_entry(tmp_path: Path) -> None:
    (tmp_path / "a.py").write_text("")
    (tmp_path / "b.py").write_text("")
    (tmp_path / "c.py").write_text("")
    (tmp_path / "sub").mkdir()
    (tmp_path / "sub" / "__init__.py").write_text('"""Sub."""\n')
    (tmp_path / "__init__.py").write_text(
        '"""Pkg.\n\n- ``a``: one\n- ``a``: again\n- ``c``: starts here\n  and goes on\n'
        '- ``ghost``: gone\n- ``sub``: a subpackage\n"""\n'
    )
    assert problems(tmp_path) == [
        "c: its entry runs onto a second line",
        "a: listed twice",
        f"b: a module of {tmp_path.name} its docstring does not list",
        f"ghost: listed in {tmp_path.name}'s docstring, no such module",
    ]
    assert packages(tmp_path) == [tmp_path, tmp_path / "sub"]


LONG = 500
"""The guide for one module (issue 22): past it, its docstring says why."""


def test_a_module_past_500_lines_says_why_in_its_docstring() -> None:
    """One concept per module; one that runs past ~500 lines says why it is one concept
    ("past the ~500-line guide" in its docstring, with the reason)."""
    silent = []
    for path in sorted(KINSIM.rglob("*.py")):
        text = path.read_text(encoding="utf-8")
        if text.count("\n") <= LONG:
            continue
        doc = " ".join((ast.get_docstring(ast.parse(text)) or "").split())
        if not re.search(r"past the ~500(-line)? guide", doc, re.IGNORECASE):
            silent.append(f"{path.relative_to(KINSIM.parent)} ({text.count(chr(10))} lines)")
    assert silent == []
