"""What ``kinsim grade`` reports: each check's verdict, summary and worst case, the
problems the calls ran into and the function's speed; as text and as JSON."""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np


@dataclass(frozen=True)
class GradeCheck:
    """One check: its verdict, a one-line summary and its worst case (JSON-ready)."""

    name: str
    passed: bool
    summary: str
    worst: Mapping[str, Any] | None = None


@dataclass(frozen=True)
class GradeReport:
    """Every check of one grade, the problems the calls ran into and the function's speed."""

    kind: str
    function: str
    robot: str
    calls: int
    checks: tuple[GradeCheck, ...]
    problems: tuple[str, ...] = ()
    speed_us: Mapping[str, float] = field(default_factory=dict)

    @property
    def passed(self) -> bool:
        """Every check passed (and there was at least one)."""
        return bool(self.checks) and all(c.passed for c in self.checks)

    def lines(self) -> list[str]:
        """The report as text: a line per check, its worst case when it failed, the
        problems, the verdict."""
        speed = self.speed_us
        timing = (
            f"{speed['median']:.0f} us median, {speed['max']:.0f} us max a call"
            if speed
            else "no call finished"
        )
        out = [
            f"kinsim grade {self.kind} {self.function} --robot {self.robot}: "
            f"{self.calls} calls, {timing}"
        ]
        for check in self.checks:
            out.append(f"  {'PASS' if check.passed else 'FAIL'}  {check.name}: {check.summary}")
            worst = check.worst or {}
            if not check.passed and worst:
                shown = ", ".join(
                    f"{k} = {_short(v)}" for k, v in worst.items() if k not in ("got", "want")
                )
                out.append(f"        worst: {shown}")
        out += [f"  problem: {p}" for p in self.problems]
        failed = sum(not c.passed for c in self.checks)
        verdict = "PASS" if self.passed else f"FAIL ({failed} of {len(self.checks)} checks)"
        return [*out, f"verdict: {verdict}"]

    def to_dict(self) -> dict[str, Any]:
        """Plain dictionary, for JSON."""
        return {
            "kind": self.kind,
            "function": self.function,
            "robot": self.robot,
            "calls": self.calls,
            "passed": self.passed,
            "checks": [
                {"name": c.name, "passed": c.passed, "summary": c.summary, "worst": c.worst}
                for c in self.checks
            ],
            "problems": list(self.problems),
            "speed_us": dict(self.speed_us),
        }


def _short(value: object) -> str:
    """A worst-case figure, short: numbers to 6 digits, a pose as its position."""
    if isinstance(value, list) and value and isinstance(value[0], list):
        return "pose at [" + ", ".join(_num(row[3]) for row in value[:3]) + "]"
    if isinstance(value, list):
        return "[" + ", ".join(_num(v) for v in value) + "]"
    return _num(value)


def _num(v: object) -> str:
    return f"{v:.6g}" if isinstance(v, float) else str(v)


def floats(a: Any) -> Any:
    """JSON-ready numbers: lists of floats, NaN as None."""
    arr = np.asarray(a, dtype=float)
    if arr.ndim == 0:
        v = float(arr)
        return v if math.isfinite(v) else None
    return [floats(x) for x in arr]
