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
    detail below it, in DejaVu Sans (matplotlib's own font files).

    Drawn with Pillow (~10 ms, the first included): matplotlib's figure and canvas took
    ~0.6 s to import, which the first recording of every process paid."""
    from PIL import Image, ImageDraw

    head = headline(summary)
    image = Image.new("RGB", (width, height), head.color)
    draw = ImageDraw.Draw(image)
    # Sizes as matplotlib drew them at 100 dpi (34 pt and 13 pt); left-middle anchors.
    scale = height / 120
    left = round(0.03 * width)
    draw.text(
        (left, round(0.38 * height)), head.word, "white", _font("DejaVuSans-Bold", 47 * scale), "lm"
    )
    draw.text(
        (left, round(0.8 * height)), head.detail, "white", _font("DejaVuSans", 18 * scale), "lm"
    )
    return np.ascontiguousarray(np.asarray(image, dtype=np.uint8))


def _font(name: str, size: float) -> Any:
    """``name``.ttf of matplotlib's fonts at ``size`` px, found without importing
    matplotlib; Pillow's own default font where the file cannot be read."""
    import importlib.util
    from pathlib import Path

    from PIL import ImageFont

    spec = importlib.util.find_spec("matplotlib")
    if spec is not None and spec.origin is not None:
        path = Path(spec.origin).parent / "mpl-data" / "fonts" / "ttf" / f"{name}.ttf"
        try:
            return ImageFont.truetype(str(path), max(1, round(size)))
        except OSError:
            pass
    return ImageFont.load_default(max(1, round(size)))
