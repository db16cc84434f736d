"""A DH table as a reader sees it: plain text for ``print(robot)`` and an HTML table for
Jupyter (``robot._repr_html_()``), as Robotics Toolbox prints its robots.

Lengths are shown in mm and angles in degrees, each column headed by its unit; the
columns follow the table's own convention (modified: ``alpha_{i-1}, a_{i-1}, theta_i,
d_i``; standard: ``theta_i, d_i, a_i, alpha_i``). The joint variable ``q_i`` appears in
``theta`` (R) or ``d`` (P), with the table's constant offset added to it.
:func:`text_table` and :func:`html_table` lay out any such table (the closed chains'
parameters too, :mod:`kinsim.model.linkage`).
"""

from __future__ import annotations

import html
import math

from kinsim.model.dh import Convention, DHRow, DHTable, Frame

_MM = 1000.0


def _num(value: float, scale: float) -> str:
    v = value * scale
    if math.isinf(v):
        return "inf" if v > 0 else "-inf"
    return f"{round(v, 4) + 0.0:g}"


def _variable(i: int, offset: float, scale: float) -> str:
    """``q<i>`` plus a constant offset (in display units)."""
    if offset == 0.0:
        return f"q{i}"
    sign = "-" if offset < 0 else "+"
    return f"q{i} {sign} {_num(abs(offset), scale)}"


def _limits(row: DHRow) -> str:
    scale = _MM if row.is_prismatic else 180.0 / math.pi
    unit = "mm" if row.is_prismatic else "deg"
    return f"[{_num(row.lower, scale)}, {_num(row.upper, scale)}] {unit}"


def columns(table: DHTable) -> tuple[list[str], list[list[str]]]:
    """The header and the rows of ``table``, as strings in display units."""
    deg = 180.0 / math.pi
    modified = table.convention is Convention.MODIFIED
    if modified:
        head = ["j", "name", "type", "alpha_{i-1} [deg]", "a_{i-1} [mm]", "theta_i [deg]"]
        head += ["d_i [mm]", "limits"]
    else:
        head = ["j", "name", "type", "theta_i [deg]", "d_i [mm]", "a_i [mm]", "alpha_i [deg]"]
        head += ["limits"]
    body = []
    for i, (row, name) in enumerate(zip(table.rows, table.joint_names, strict=True), start=1):
        if row.is_prismatic:
            theta, d = _num(row.theta, deg), _variable(i, row.d, _MM)
        else:
            theta, d = _variable(i, row.theta, deg), _num(row.d, _MM)
        alpha, a = _num(row.alpha, deg), _num(row.a, _MM)
        cells = [alpha, a, theta, d] if modified else [theta, d, a, alpha]
        body.append([str(i), name, row.joint_type.value, *cells, _limits(row)])
    return head, body


def _frame_line(label: str, frame: Frame) -> str:
    xyz = ", ".join(_num(v, _MM) for v in frame.translation)
    rpy = ", ".join(_num(v, 180.0 / math.pi) for v in frame.rpy)
    return f"{label}: xyz = [{xyz}] mm, rpy = [{rpy}] deg"


def _title(table: DHTable) -> str:
    convention = "modified (Craig)" if table.convention is Convention.MODIFIED else "standard"
    return f"{table.name}: {table.dof} joints {table.joint_types}, {convention} DH"


def _extras(table: DHTable) -> list[str]:
    lines = []
    if not table.base.is_identity:
        lines.append(_frame_line("base (world_T_0)", table.base))
    if not table.tool.is_identity:
        lines.append(_frame_line(f"tool ({table.dof}_T_tool)", table.tool))
    return lines


def text_table(
    title: str, head: list[str], body: list[list[str]], left: set[int], notes: list[str]
) -> str:
    """A table as aligned plain-text columns: ``title``, the head, the rows (columns in
    ``left`` left-aligned, the others right-aligned), then ``notes``, a line each."""
    widths = [max(len(r[c]) for r in [head, *body]) for c in range(len(head))]

    def line(cells: list[str]) -> str:
        parts = [
            c.ljust(w) if k in left else c.rjust(w)
            for k, (c, w) in enumerate(zip(cells, widths, strict=True))
        ]
        return "  ".join(parts).rstrip()

    return "\n".join([title, line(head), *(line(r) for r in body), *notes])


def html_table(title: str, head: list[str], body: list[list[str]], notes: list[str]) -> str:
    """The same table as an HTML ``<table>`` (the title as its caption), for Jupyter."""
    esc = html.escape
    rows = "".join("<tr>" + "".join(f"<td>{esc(c)}</td>" for c in r) + "</tr>" for r in body)
    extras = "".join(f"<p>{esc(x)}</p>" for x in notes)
    return (
        f"<table><caption>{esc(title)}</caption>"
        f"<thead><tr>{''.join(f'<th>{esc(h)}</th>' for h in head)}</tr></thead>"
        f"<tbody>{rows}</tbody></table>{extras}"
    )


def dh_text(table: DHTable) -> str:
    """``table`` as aligned plain-text columns, a title line first."""
    head, body = columns(table)
    left = {1, 2, len(head) - 1}  # name, type, limits: left-aligned
    return text_table(_title(table), head, body, left, _extras(table))


def dh_html(table: DHTable) -> str:
    """``table`` as an HTML ``<table>`` (the title as its caption), for Jupyter."""
    head, body = columns(table)
    return html_table(_title(table), head, body, _extras(table))
