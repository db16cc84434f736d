"""A calibration's report as text lines (mm and deg): what the command prints and what the
recording shows beside the residuals."""

from __future__ import annotations

import math

from kinsim.calibration.parameters import Kind
from kinsim.calibration.result import Calibration, Estimate, Residuals

_DEG = 180.0 / math.pi


def _value(kind: Kind, v: float, signed: bool = False) -> str:
    if kind is Kind.LENGTH:
        return f"{v * 1e3:+.4f} mm" if signed else f"{v * 1e3:.4f} mm"
    return f"{v * _DEG:+.5f} deg" if signed else f"{v * _DEG:.5f} deg"


def _residual_row(label: str, r: Residuals) -> str:
    text = f"  {label:<8}{r.position_rms * 1e3:>10.4f} mm {r.position_max * 1e3:>10.4f} mm"
    if not math.isnan(r.rotation_rms):
        text += f" {r.rotation_rms * _DEG:>10.5f} deg {r.rotation_max * _DEG:>10.5f} deg"
    return text


def _estimate_row(e: Estimate) -> str:
    note = "" if e.in_table else "  (Hayati; not in a DH table)"
    return (
        f"  {e.name:<16}{_value(e.kind, e.nominal):>16}{_value(e.kind, e.value):>16}"
        f"{_value(e.kind, e.change, True):>16}{_value(e.kind, e.sigma):>14}{note}"
    )


def report_lines(cal: Calibration, source: str = "") -> list[str]:
    """The report: residuals before and after, noise, conditioning, every identified
    parameter with its standard deviation, what was held and why."""
    kind = "pose" if cal.orientation else "position"
    where = f" ({source})" if source else ""
    lines = [
        f"{cal.robot}: calibrated from {cal.measurements} {kind} measurements{where}",
        "  residual      RMS position    max position"
        + ("    RMS rotation    max rotation" if cal.orientation else ""),
        _residual_row("before", cal.before),
        _residual_row("after", cal.after),
    ]
    if any(not e.in_table for e in cal.estimates):
        lines.append(_residual_row("+ beta", cal.after_hayati))
        lines.append(
            "  (+ beta: with the Hayati parameters, which a DH table cannot hold; the "
            "calibrated table is refitted without them)"
        )
    noise = f"  noise estimate: {cal.noise[0] * 1e3:.4f} mm per coordinate"
    if not math.isnan(cal.noise[1]):
        noise += f", {cal.noise[1] * _DEG:.5f} deg per rotation component"
    lines.append(noise)
    lines.append(
        f"  {len(cal.estimates)} parameters identified: condition number "
        f"{cal.condition:.4g}, observability O1 {cal.observability:.4g} m, "
        f"{cal.iterations} Levenberg-Marquardt iterations"
    )
    lines.append(f"  {'parameter':<16}{'nominal':>16}{'identified':>16}{'change':>16}{'sigma':>14}")
    lines += [_estimate_row(e) for e in cal.estimates]
    if cal.unidentifiable:
        lines.append("  not identifiable from these measurements, held at nominal:")
        lines += [f"    {u.name}: {u.reason}" for u in cal.unidentifiable]
    if cal.held:
        lines.append("  held by construction:")
        lines += [f"    {h.name}: {h.reason}" for h in cal.held]
    return lines
