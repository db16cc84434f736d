"""Reading scenario files (``scenarios/*.toml``) into validated :class:`Scenario` objects.

The schema is documented in the README; each TOML table has its own parser
(:mod:`kinsim.scenario.tables`), and every mistake raises
:class:`~kinsim.errors.ScenarioError` naming the file, the field and what was expected.
Values are converted to SI units once, at loading: angles by ``angle_unit`` (revolute
joint values, rpy, tolerances on rotation), lengths by ``length_unit`` (positions, radii,
prismatic joint values, tolerances on position). Loading a scenario imports no MuJoCo,
dm_control or Rerun.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from kinsim.errors import ScenarioError
from kinsim.model.fields import Fields
from kinsim.scenario.spec import Scenario
from kinsim.scenario.tables import parse_tables


def load_scenario(path: str | Path) -> Scenario:
    """Read and validate a scenario file.

    Raises:
        ScenarioError: naming the file, the field and what was expected.
    """
    f = Fields(path, ScenarioError)
    text = f.read_text()
    return parse_tables(f.parse(text), Path(path), text)


def parse_scenario(data: dict[str, Any], path: Path, source: str = "") -> Scenario:
    """Validate parsed TOML of a scenario file (see :func:`load_scenario`)."""
    return parse_tables(data, path, source)


def scenario_files(folder: str | Path | None = None) -> list[Path]:
    """The scenario files of ``folder`` (default: ``scenarios/`` here or in the source tree)."""
    if folder is None:
        here = Path.cwd() / "scenarios"
        folder = here if here.is_dir() else Path(__file__).resolve().parents[2] / "scenarios"
    return sorted(Path(folder).glob("*.toml"))
