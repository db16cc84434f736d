"""Measurements: joint readings and the measured tool pose, and their CSV file.

The file, one measurement a row::

    # angle_unit = "deg", length_unit = "mm"
    q1,q2,q3,q4,q5,q6,x,y,z
    0.0,-45.0,...,512.3,101.2,300.4

Columns: the joint readings ``q1..qn`` (revolute in ``angle_unit``, prismatic in
``length_unit``), the measured tool position ``x, y, z`` (``length_unit``) in the world
frame of the model, and optionally the tool's orientation as a unit quaternion ``qw, qx,
qy, qz`` (wxyz, kinsim's order everywhere). The unit comment is required (like a model
file's ``angle_unit`` and ``length_unit``); the header row of names is optional (when
present it is checked: ``q1..qn`` or the model's joint names, then ``x,y,z[,qw,qx,qy,qz]``).
Lines starting with ``#`` and blank lines are skipped. Every mistake is one
:class:`~kinsim.errors.MeasurementError` naming the file, the line and what was expected.
"""

from __future__ import annotations

import math
import os
import re
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike

from kinsim.errors import MeasurementError
from kinsim.model.chain import SerialChain
from kinsim.model.transforms import FloatArray

LENGTH_UNITS = {"m": 1.0, "mm": 1e-3}
"""``length_unit`` values and their size [m]."""
ANGLE_UNITS = {"rad": 1.0, "deg": math.pi / 180.0}
"""``angle_unit`` values and their size [rad]."""
QUAT_TOLERANCE = 1e-3
"""How far from 1 a measured quaternion's norm may be (it is normalised)."""
LIMIT_SLACK = 1e-9
"""Joint readings this far outside a limit [rad | m] still count as within it."""

_UNIT = re.compile(r'(angle_unit|length_unit)\s*=\s*"([^"]*)"')


def _readonly(a: ArrayLike) -> FloatArray:
    out = np.array(a, dtype=float)
    out.setflags(write=False)
    return out


@dataclass(frozen=True)
class Measurements:
    """Joint readings and measured tool poses, SI units.

    Attributes:
        q: ``(N, n)`` joint readings [rad | m].
        position: ``(N, 3)`` measured tool positions in the world frame [m].
        orientation: ``(N, 4)`` measured tool orientations, unit quaternions ``wxyz``;
            None for position-only measurements.
        source: Where they come from (a file, or ``<measurements>``), for messages.
        lines: The file line of each row (1-based), for messages; empty: row numbers.
    """

    q: FloatArray
    position: FloatArray
    orientation: FloatArray | None = None
    source: str = "<measurements>"
    lines: tuple[int, ...] = field(default=())

    def __post_init__(self) -> None:
        object.__setattr__(self, "q", _readonly(np.atleast_2d(self.q)))
        object.__setattr__(self, "position", _readonly(np.atleast_2d(self.position)))
        if self.orientation is not None:
            quat = np.atleast_2d(np.asarray(self.orientation, dtype=float))
            object.__setattr__(self, "orientation", _readonly(quat))
        object.__setattr__(self, "lines", tuple(int(v) for v in self.lines))

    def __len__(self) -> int:
        return int(self.q.shape[0])

    @property
    def has_orientation(self) -> bool:
        """True when the tool's orientation is measured too."""
        return self.orientation is not None

    def where(self, i: int) -> str:
        """The field naming row ``i``: ``line 7`` of a file, ``row 3`` otherwise (1-based)."""
        return f"line {self.lines[i]}" if self.lines else f"row {i + 1}"

    def fail(self, i: int | None, reason: str) -> MeasurementError:
        """The error naming this source, row ``i`` (None: the whole set) and ``reason``."""
        return MeasurementError(self.source, "" if i is None else self.where(i), reason)

    def check(self, chain: SerialChain) -> None:
        """Shapes, finite values, unit quaternions, joint readings within the limits.

        Raises:
            MeasurementError: naming the source, the row and what was expected.
        """
        n = chain.dof
        if self.q.ndim != 2 or self.q.shape[1] != n:
            raise self.fail(None, f"expected {n} joint readings a row for {chain.name}")
        if self.position.shape != (len(self), 3):
            raise self.fail(None, "expected one measured position (x, y, z) a row")
        if self.orientation is not None and self.orientation.shape != (len(self), 4):
            raise self.fail(None, "expected one measured quaternion (qw, qx, qy, qz) a row")
        if len(self) == 0:
            raise self.fail(None, "expected at least one measurement, got none")
        arrays = [self.q, self.position] + ([] if self.orientation is None else [self.orientation])
        bad = ~np.all(np.isfinite(np.concatenate(arrays, axis=1)), axis=1)
        if bad.any():
            raise self.fail(int(np.argmax(bad)), "expected finite numbers")
        if self.orientation is not None:
            norm = np.linalg.norm(self.orientation, axis=1)
            bad = np.abs(norm - 1.0) > QUAT_TOLERANCE
            if bad.any():
                i = int(np.argmax(bad))
                raise self.fail(
                    i, f"expected a unit quaternion (qw, qx, qy, qz), its norm is {norm[i]:.6g}"
                )
        lo, hi = chain.limits[:, 0], chain.limits[:, 1]
        outside = (self.q < lo - LIMIT_SLACK) | (self.q > hi + LIMIT_SLACK)
        if outside.any():
            i, j = (int(v) for v in np.argwhere(outside)[0])
            unit, factor = ("m", 1.0) if chain.prismatic[j] else ("deg", 180.0 / math.pi)
            raise self.fail(
                i,
                f"{chain.joint_names[j]} reads {self.q[i, j] * factor:.6g} {unit}, "
                f"outside its limits [{lo[j] * factor:.6g}, {hi[j] * factor:.6g}] {unit}",
            )

    def quaternions_normalised(self) -> FloatArray | None:
        """The orientations scaled to unit norm (None for position-only measurements)."""
        if self.orientation is None:
            return None
        return self.orientation / np.linalg.norm(self.orientation, axis=1, keepdims=True)


def _units(path: Path, lines: list[str]) -> tuple[str, str, float, float]:
    found: dict[str, str] = {}
    for line in lines:
        text = line.strip()
        if text.startswith("#"):
            found.update(dict(_UNIT.findall(text)))
        elif text:
            break
    if "angle_unit" not in found or "length_unit" not in found:
        raise MeasurementError(
            path,
            "line 1",
            'expected a header comment naming the units, e.g. # angle_unit = "deg", '
            'length_unit = "mm"',
        )
    au, lu = found["angle_unit"], found["length_unit"]
    if au not in ANGLE_UNITS:
        raise MeasurementError(path, "angle_unit", f'expected "deg" or "rad", got {au!r}')
    if lu not in LENGTH_UNITS:
        raise MeasurementError(path, "length_unit", f'expected "m" or "mm", got {lu!r}')
    return au, lu, ANGLE_UNITS[au], LENGTH_UNITS[lu]


def column_names(chain: SerialChain, orientation: bool) -> list[str]:
    """``q1..qn, x, y, z`` and, with ``orientation``, ``qw, qx, qy, qz``."""
    names = [f"q{i + 1}" for i in range(chain.dof)] + ["x", "y", "z"]
    return names + (["qw", "qx", "qy", "qz"] if orientation else [])


def read_measurements(path: str | Path, chain: SerialChain) -> Measurements:
    """Read and check a measurements CSV file for ``chain`` (see the module doc).

    Raises:
        MeasurementError: naming the file, the line and what was expected.
    """
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise MeasurementError(path, "", "file not found") from None
    except (OSError, UnicodeDecodeError) as exc:
        reason = getattr(exc, "strerror", None) or str(exc)
        raise MeasurementError(path, "", f"cannot be read ({reason})") from None
    lines = text.splitlines()
    _, _, angle, length = _units(path, lines)
    n = chain.dof
    short, full = n + 3, n + 7
    expected = f"expected {short} columns (q1..q{n}, x, y, z) or {full} (with qw, qx, qy, qz)"
    rows: list[list[float]] = []
    at: list[int] = []
    width: int | None = None
    header_seen = False
    for number, line in enumerate(lines, start=1):
        text_line = line.strip()
        if not text_line or text_line.startswith("#"):
            continue
        cells = [c.strip() for c in text_line.split(",")]
        if len(cells) not in (short, full):
            raise MeasurementError(path, f"line {number}", f"{expected}, got {len(cells)}")
        if width is not None and len(cells) != width:
            raise MeasurementError(
                path,
                f"line {number}",
                f"expected {width} columns as the rows above, got {len(cells)}",
            )
        try:
            values = [float(c) for c in cells]
        except ValueError:
            if header_seen or rows:
                bad = next(c for c in cells if not _is_number(c))
                raise MeasurementError(
                    path, f"line {number}", f"expected numbers, got {bad!r}"
                ) from None
            _check_header(path, number, cells, chain)
            header_seen = True
            width = len(cells)
            continue
        width = len(cells)
        rows.append(values)
        at.append(number)
    if not rows:
        raise MeasurementError(path, "", "expected at least one measurement row, got none")
    data = np.array(rows)
    bad_rows = ~np.all(np.isfinite(data), axis=1)
    if bad_rows.any():
        i = int(np.argmax(bad_rows))
        raise MeasurementError(path, f"line {at[i]}", "expected finite numbers")
    factors = np.where(chain.prismatic, length, angle)
    meas = Measurements(
        q=data[:, :n] * factors,
        position=data[:, n : n + 3] * length,
        orientation=data[:, n + 3 :] if data.shape[1] == full else None,
        source=str(path),
        lines=tuple(at),
    )
    meas.check(chain)
    return meas


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def _check_header(path: Path, number: int, cells: list[str], chain: SerialChain) -> None:
    n = chain.dof
    tail = ["x", "y", "z", "qw", "qx", "qy", "qz"][: len(cells) - n]
    ok_q = [c.lower() for c in cells[:n]] in (
        [f"q{i + 1}" for i in range(n)],
        [j.lower() for j in chain.joint_names],
    )
    if not ok_q or [c.lower() for c in cells[n:]] != tail:
        want = ",".join(column_names(chain, len(cells) > n + 3))
        raise MeasurementError(
            path, f"line {number}", f"expected numbers or the header {want}, got {','.join(cells)}"
        )


def csv_text(
    chain: SerialChain,
    q: FloatArray,
    position: FloatArray | None = None,
    orientation: FloatArray | None = None,
    comments: Sequence[str] = (),
) -> str:
    """A measurements file (or, without positions, a plan of joint readings to take) in
    degrees and millimetres, every number exact to the double (``repr``)."""
    factors = np.where(chain.prismatic, 1e3, 180.0 / math.pi)
    names = [f"q{i + 1}" for i in range(chain.dof)]
    cols = [np.asarray(q, dtype=float) * factors]
    if position is not None:
        names += ["x", "y", "z"]
        cols.append(np.asarray(position, dtype=float) * 1e3)
        if orientation is not None:
            names += ["qw", "qx", "qy", "qz"]
            cols.append(np.asarray(orientation, dtype=float))
    lines = ['# angle_unit = "deg", length_unit = "mm"']
    lines += [f"# {c}".rstrip() for c in comments]
    lines.append(",".join(names))
    for row in np.concatenate(cols, axis=1):
        lines.append(",".join(repr(float(v) + 0.0) for v in row))
    return "\n".join(lines) + "\n"


def write_text_atomically(path: str | Path, text: str) -> Path:
    """Write ``text`` to ``path`` through a temporary file beside it (``os.replace``): a
    failure leaves nothing half-written.

    Raises:
        OSError: the file cannot be written.
    """
    path = Path(path)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        tmp.write_text(text, encoding="utf-8")
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)
    return path
