"""How a run's verdict is shown: one headline word, its colour, the reasons, every figure
beside the bound it keeps to.

* ``PASS`` (green): the verdict is ``pass`` and the scenario expected it;
* ``EXPECTED-FAIL`` (green): the run failed the way its scenario says it must
  (``unreachable``, ``collision``, ``torque``);
* ``FAIL`` (red): the verdict is not what the scenario expects.

:func:`banner` draws the headline as an image (the colour a glance takes in: Rerun's text
views have one colour); :func:`report_markdown` is the report beside it. Both read the
summary a recording stores (:meth:`kinsim.scenario.result.ScenarioResult.record`), SI.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from kinsim.scenario.verdict import as_expected, breaks

GREEN = (24, 150, 70)
RED = (205, 40, 40)


@dataclass(frozen=True)
class Headline:
    """What a run's verdict says at a glance."""

    word: str
    """``PASS``, ``EXPECTED-FAIL`` or ``FAIL``."""
    detail: str
    """The verdict against the expectation, in words."""
    color: tuple[int, int, int]


def headline(summary: Mapping[str, Any]) -> Headline:
    """The headline of a summary."""
    verdict = str(summary.get("verdict", "?"))
    expected = str(summary.get("expected", "pass"))
    if as_expected(verdict, expected):
        if verdict == "pass":
            return Headline("PASS", "every figure within its bound", GREEN)
        return Headline("EXPECTED-FAIL", f"{verdict}, as the scenario expects", GREEN)
    return Headline("FAIL", f"{verdict} (the scenario expects {expected})", RED)


# Figure -> (scale from SI, unit, format, the bound is a lower bound).
_SHOWN: dict[str, tuple[float, str, str, bool]] = {
    "max_consistency": (1.0, "m", ".2e", False),
    "max_tracking": (1e3, "mm", ".3f", False),
    "max_tracking_rot": (180.0 / math.pi, "deg", ".4f", False),
    "max_task": (1e3, "mm", ".3f", False),
    "max_task_rot": (180.0 / math.pi, "deg", ".4f", False),
    "min_clearance": (1e3, "mm", ".1f", True),
    "max_torque_ratio": (1.0, "x motor limit", ".2f", False),
}


def judged_rows(summary: Mapping[str, Any]) -> list[tuple[str, str, str, bool]]:
    """``(figure [unit], value, bound, within)`` of each figure with a bound."""
    rows = []
    for key, (scale, unit, fmt, lower) in _SHOWN.items():
        bound = summary.get(f"limit_{key}")
        value = summary.get(key)
        if not isinstance(bound, int | float) or not isinstance(value, int | float):
            continue
        shown = "-" if math.isnan(value) else f"{value * scale:{fmt}}"
        ok = not breaks(value, bound, lower=lower)
        if math.isnan(value):
            ok = key == "max_task"  # no Cartesian target judged: nothing to break
        sign = ">=" if lower else "<="
        rows.append((f"{key} [{unit}]", shown, f"{sign} {bound * scale:{fmt}}", bool(ok)))
    return rows


def report_markdown(summary: Mapping[str, Any], rest: list[tuple[str, str]]) -> str:
    """The headline, the reasons, the judged figures with their bounds, then ``rest``
    (``(name, text)`` of the other summary entries), as Markdown."""
    head = headline(summary)
    lines = [f"# {head.word}", "", f"**{summary.get('scenario', '')}**: {head.detail}", ""]
    reasons = [r for r in str(summary.get("reasons", "")).split(" | ") if r]
    if reasons:
        lines += ["**Why:**", ""] + [f"- {r}" for r in reasons] + [""]
    rows = judged_rows(summary)
    if rows:
        lines += ["| judged | value | bound | |", "|---|---|---|---|"]
        lines += [f"| {n} | {v} | {b} | {'ok' if ok else '**BROKEN**'} |" for n, v, b, ok in rows]
        lines.append("")
    if rest:
        lines += ["| figure | value |", "|---|---|"]
        lines += [f"| {n} | {t} |" for n, t in rest]
    return "\n".join(lines)


def banner(summary: Mapping[str, Any], width: int = 720, height: int = 120) -> np.ndarray:
    """``(height, width, 3)`` uint8: the headline word in white on its colour, the
    detail below it."""
    from matplotlib.figure import Figure

    head = headline(summary)
    # matplotlib is heavy: imported when a banner is drawn, on its own Agg canvas.
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    dpi = 100
    fig = Figure(figsize=(width / dpi, height / dpi), dpi=dpi)
    r, g, b = (c / 255 for c in head.color)
    fig.patch.set_facecolor((r, g, b))
    fig.text(0.03, 0.62, head.word, color="white", fontsize=34, weight="bold", va="center")
    fig.text(0.03, 0.2, head.detail, color="white", fontsize=13, va="center")
    canvas: Any = FigureCanvasAgg(fig)
    canvas.draw()
    return np.ascontiguousarray(np.asarray(canvas.buffer_rgba())[..., :3])
