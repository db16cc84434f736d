"""A serial model file's text from a :class:`~kinsim.model.dh.DHTable`: what ``kinsim
import`` writes, read back by :func:`kinsim.model.modelfile.parse_model` to the same table.

Angles are written in degrees (``angle_unit = "deg"``) and lengths in metres, every number
as the shortest decimal that reads back as the same double; the trip through degrees
costs at most a unit in the last place. The dynamics are written in SI (as the loader
reads them); a link's inertia is written in the table's own convention's frame *k*
(moved back from the modified frame kinsim keeps it in: exact for twists that are
multiples of 90 deg, a unit in the last place otherwise).
"""

from __future__ import annotations

import json
import math
from collections.abc import Sequence

from kinsim.model.dh import Convention, DHRow, DHTable, Frame
from kinsim.model.dynamics import modified_to_standard


def _num(value: float) -> str:
    """Shortest exact decimal, never ``-0.0``; TOML needs a digit after the point."""
    text = repr(float(value) + 0.0)
    return text if ("." in text or "e" in text or "inf" in text or "nan" in text) else text + ".0"


def _deg(value: float) -> str:
    return _num(math.degrees(value))


def _string(text: str) -> str:
    """A TOML basic string (JSON's escaping is valid TOML for printable text)."""
    return json.dumps(text, ensure_ascii=False)


def _frame_lines(key: str, frame: Frame) -> list[str]:
    if frame.is_identity:
        return []
    xyz = ", ".join(_num(v) for v in frame.translation)
    rpy = ", ".join(_deg(v) for v in frame.rpy)
    return ["", f"[{key}]", f"xyz = [{xyz}]", f"rpy = [{rpy}]"]


def _dynamics_lines(row: DHRow, convention: Convention) -> list[str]:
    lines = []
    if row.torque != math.inf:
        lines.append(f"torque = {_num(row.torque)}")
    if row.armature is not None:
        lines.append(f"armature = {_num(row.armature)}")
    for key in ("damping", "friction"):
        if getattr(row, key) != 0.0:
            lines.append(f"{key} = {_num(getattr(row, key))}")
    link = row.link
    if link is None:
        return lines
    if convention is Convention.STANDARD:
        link = modified_to_standard(link, row.alpha, row.a)
    lines += [
        "[joints.link]",
        f"mass = {_num(link.mass)}",
        f"com = [{', '.join(_num(v) for v in link.com)}]",
        f"inertia = [{', '.join(_num(v) for v in link.inertia)}]",
        f"source = {_string(link.source or 'not stated')}",
    ]
    return lines


def model_text(table: DHTable, *, comments: Sequence[str] = (), sources: Sequence[str] = ()) -> str:
    """The model file of ``table`` (``kind = "serial"``, degrees and metres).

    Args:
        table: The robot.
        comments: Lines written as ``#`` comments at the top (where it came from).
        sources: The file's ``sources`` entries.
    """
    lines = [f"# {c}".rstrip() for c in comments]
    lines += [
        'kind = "serial"',
        f"name = {_string(table.name)}",
    ]
    if table.description:
        lines.append(f"description = {_string(table.description)}")
    if sources:
        lines.append(f"sources = [{', '.join(_string(s) for s in sources)}]")
    lines += [
        f'convention = "{table.convention.value}"',
        'angle_unit = "deg"',
        'length_unit = "m"',
    ]
    if table.ready:
        values = (
            _num(v) if row.is_prismatic else _deg(v)
            for row, v in zip(table.rows, table.ready, strict=True)
        )
        lines.append(f"ready = [{', '.join(values)}]")
    for row, name in zip(table.rows, table.joint_names, strict=True):
        limits = (
            f"[{_num(row.lower)}, {_num(row.upper)}]"
            if row.is_prismatic
            else f"[{_deg(row.lower)}, {_deg(row.upper)}]"
        )
        lines += [
            "",
            "[[joints]]",
            f"name = {_string(name)}",
            f'type = "{row.joint_type.value}"',
            f"alpha = {_deg(row.alpha)}",
            f"a = {_num(row.a)}",
            f"d = {_num(row.d)}",
            f"theta = {_deg(row.theta)}",
            f"limits = {limits}",
        ]
        for key in ("velocity", "acceleration", "jerk"):
            value = getattr(row, key)
            if value != math.inf:
                lines.append(f"{key} = {_num(value) if row.is_prismatic else _deg(value)}")
        lines += _dynamics_lines(row, table.convention)
    lines += _frame_lines("base", table.base)
    lines += _frame_lines("tool", table.tool)
    return "\n".join(lines) + "\n"
