"""No private imports across modules (the package's rule, kept by reading every module).

A name with a leading underscore belongs to its module: another module of kinsim that
imports it (``from kinsim.ik.numeric.lm import _step``) or reaches for it through the module
(``trig._COS``) ties itself to what the owner may change without notice. Names shared
between modules are public ones, documented where they are defined.
"""

from __future__ import annotations

import ast
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[1] / "kinsim"


def _private(name: str) -> bool:
    return name.startswith("_") and not (name.startswith("__") and name.endswith("__"))


def _breaches(path: Path) -> list[str]:
    """Each private name ``path`` takes from another kinsim module, as ``line: module.name``."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    modules: set[str] = set()  # local names bound to kinsim modules (or their members)
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                if alias.name.split(".")[0] == "kinsim":
                    modules.add(alias.asname or "kinsim")
        elif isinstance(node, ast.ImportFrom):
            source = "." * node.level + (node.module or "")
            if node.level == 0 and not source.startswith("kinsim"):
                continue
            for alias in node.names:
                if _private(alias.name):
                    found.append(f"{node.lineno}: {source}.{alias.name}")
                modules.add(alias.asname or alias.name)
    for node in ast.walk(tree):
        if (
            isinstance(node, ast.Attribute)
            and isinstance(node.value, ast.Name)
            and node.value.id in modules
            and _private(node.attr)
        ):
            found.append(f"{node.lineno}: {node.value.id}.{node.attr}")
    return found


def test_no_module_imports_another_modules_private_names() -> None:
    files = sorted(PACKAGE.rglob("*.py"))
    assert len(files) > 100  # the walk found the package
    breaches = {str(p.relative_to(PACKAGE.parent)): b for p in files if (b := _breaches(p))}
    assert breaches == {}


def test_the_check_sees_both_kinds_of_breach(tmp_path: Path) -> None:
    """The reader above finds a private ``from`` import and a private attribute of an
    imported module, and lets a module's own private names and dunders pass."""
    bad = tmp_path / "bad.py"
    bad.write_text(
        "from kinsim.ik.numeric.lm import _step, walk\n"
        "from kinsim.model import trig\n"
        "import kinsim.model.fastfk as ff\n"
        "x = trig._COS\n"
        "y = ff._table\n"
        "z = trig.__doc__\n"
        "def _mine():\n    return walk\n"
    )
    assert _breaches(bad) == ["1: kinsim.ik.numeric.lm._step", "4: trig._COS", "5: ff._table"]
