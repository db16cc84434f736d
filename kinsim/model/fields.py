"""Reading typed fields out of parsed TOML, with errors that name file and field.

Shared by the model-file and scenario-file loaders so that both speak the same way:
``<file>: <field>: <what was expected>``.
"""

from __future__ import annotations

import math
import re
import stat
import tomllib
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from kinsim.errors import FileFieldError
from kinsim.model.bounds import MAX_LENGTH, MAX_TWIST, name_problem

MAX_FILE_BYTES = 1 << 20
"""Largest model or scenario file kinsim reads [bytes]."""
ANGLE_UNITS = {"deg": math.pi / 180.0, "rad": 1.0}
"""``angle_unit`` values and their factor to radians."""
LENGTH_UNITS = {"m": 1.0, "mm": 1e-3}
"""``length_unit`` values and their factor to metres."""


class Fields:
    """Reads fields of one file and raises ``error_type(path, field, reason)`` on a mistake."""

    def __init__(self, path: str | Path, error_type: type[FileFieldError]) -> None:
        self.path = path
        self.error_type = error_type
        # The file's units once :meth:`units` has read them (SI until then).
        self.angle_unit, self.angle_factor = "rad", 1.0
        self.length_unit, self.length_factor = "m", 1.0

    def fail(self, field: str, reason: str) -> FileFieldError:
        """Build (not raise) the error for ``field``."""
        return self.error_type(self.path, field, reason)

    def load(self) -> dict[str, Any]:
        """Read and parse the TOML file."""
        return self.parse(self.read_text())

    def read_text(self) -> str:
        """The file's text: a regular file of at most :data:`MAX_FILE_BYTES`, UTF-8.

        Checked before it is opened, so that a FIFO does not hang and ``/dev/zero`` is
        not read until memory runs out.
        """
        path = Path(self.path)
        try:
            info = path.stat()
        except FileNotFoundError:
            raise self.fail("", "file not found") from None
        except (OSError, ValueError) as exc:
            raise self.fail("", f"cannot be read ({_os_reason(exc)})") from None
        if not stat.S_ISREG(info.st_mode):
            raise self.fail("", f"expected a regular file, got {_file_kind(info.st_mode)}")
        if info.st_size > MAX_FILE_BYTES:
            raise self.fail("", f"expected at most {MAX_FILE_BYTES:,} bytes, got {info.st_size:,}")
        try:
            with path.open("rb") as fh:
                raw = fh.read(MAX_FILE_BYTES + 1)
        except OSError as exc:
            raise self.fail("", f"cannot be read ({_os_reason(exc)})") from None
        if len(raw) > MAX_FILE_BYTES:
            raise self.fail("", f"expected at most {MAX_FILE_BYTES:,} bytes")
        try:
            return raw.decode("utf-8")
        except UnicodeDecodeError as exc:
            raise self.fail("", f"cannot be read (UnicodeDecodeError: {exc})") from None

    def parse(self, text: str) -> dict[str, Any]:
        """Parse TOML text; a syntax error names its line and column."""
        try:
            return tomllib.loads(text)
        except tomllib.TOMLDecodeError as exc:
            raise self.fail("", f"TOML syntax error: {exc}") from None

    def keys(
        self, table: dict[str, Any], field: str, required: Sequence[str], optional: Sequence[str]
    ) -> None:
        """Check that ``table`` has every required key and no unknown key."""
        prefix = f"{field}." if field else ""
        for key in required:
            if key not in table:
                raise self.fail(f"{prefix}{key}", "missing; this key is required")
        allowed = set(required) | set(optional)
        for key in table:
            if key not in allowed:
                raise self.fail(
                    f"{prefix}{key_name(key)}",
                    f"unknown key; expected one of {', '.join(sorted(allowed))}",
                )

    def units(self, data: dict[str, Any]) -> tuple[float, float]:
        """Factors to SI of the file's ``angle_unit`` (to rad) and ``length_unit`` (to m).

        They are kept, so that :meth:`length` and :meth:`angle` convert and state ranges
        in the file's own units.
        """
        angle = self.string(data["angle_unit"], "angle_unit", list(ANGLE_UNITS))
        length = self.string(data["length_unit"], "length_unit", list(LENGTH_UNITS))
        self.angle_unit, self.angle_factor = angle, ANGLE_UNITS[angle]
        self.length_unit, self.length_factor = length, LENGTH_UNITS[length]
        return self.angle_factor, self.length_factor

    def length(
        self,
        value: Any,
        field: str,
        *,
        bound: float = MAX_LENGTH,
        positive: bool = False,
        minimum: float = 0.0,
    ) -> float:
        """A length in the file's unit, within ``[-bound, bound]`` m (``(0, bound]`` if
        ``positive``, and at least ``minimum`` m); returned in metres."""
        x = self.ranged(value, field, bound, self.length_factor, self.length_unit, positive)
        if minimum > 0.0 and x < minimum:
            lo = minimum / self.length_factor
            raise self.fail(field, f"expected at least {lo:.6g} {self.length_unit}, got {value!r}")
        return x

    def angle(
        self, value: Any, field: str, *, bound: float = MAX_TWIST, positive: bool = False
    ) -> float:
        """An angle in the file's unit, within ``[-bound, bound]`` rad; returned in rad."""
        return self.ranged(value, field, bound, self.angle_factor, self.angle_unit, positive)

    def ranged(
        self, value: Any, field: str, bound: float, factor: float, unit: str, positive: bool
    ) -> float:
        """A number in a unit whose SI magnitude is at most ``bound``; returned in SI."""
        x = self.number(value, field, positive=positive)
        if abs(x) * factor > bound:
            lo = 0 if positive else -bound / factor
            raise self.fail(
                field,
                f"expected a number in [{lo:.6g}, {bound / factor:.6g}] {unit}, got {value!r}",
            )
        return x * factor

    def lengths(self, value: Any, field: str, n: int | None = None) -> list[float]:
        """An array of lengths (see :meth:`length`), optionally of ``n`` numbers; in m."""
        return [self.length(v, f"{field}[{i}]") for i, v in enumerate(self._array(value, field, n))]

    def angles(self, value: Any, field: str, n: int | None = None) -> list[float]:
        """An array of angles (see :meth:`angle`), optionally of ``n`` numbers; in rad."""
        return [self.angle(v, f"{field}[{i}]") for i, v in enumerate(self._array(value, field, n))]

    def name(self, value: Any, field: str) -> str:
        """A name: a string of the safe character set and length (:mod:`kinsim.model.bounds`)."""
        text = self.string(value, field)
        problem = name_problem(text)
        if problem:
            raise self.fail(field, problem)
        return text

    def _array(self, value: Any, field: str, n: int | None) -> list[Any]:
        if not isinstance(value, list):
            raise self.fail(field, f"expected an array of numbers, got {_kind(value)}")
        if n is not None and len(value) != n:
            raise self.fail(field, f"expected an array of {n} numbers, got {len(value)}")
        return value

    def table(self, value: Any, field: str) -> dict[str, Any]:
        """A TOML table."""
        if not isinstance(value, dict):
            raise self.fail(field, f"expected a table, got {_kind(value)}")
        return value

    def tables(self, value: Any, field: str, min_len: int = 1) -> list[dict[str, Any]]:
        """An array of tables (``[[field]]``) with at least ``min_len`` entries."""
        if not isinstance(value, list) or not all(isinstance(v, dict) for v in value):
            got = _kind(value)
            if isinstance(value, list):
                odd = next(v for v in value if not isinstance(v, dict))
                got = f"an array holding {_kind(odd)}"
            raise self.fail(field, f"expected an array of tables ([[{field}]]), got {got}")
        if len(value) < min_len:
            raise self.fail(
                field, f"expected at least {min_len} entr{'y' if min_len == 1 else 'ies'}"
            )
        return value

    def string(self, value: Any, field: str, choices: Sequence[str] | None = None) -> str:
        """A string, optionally one of ``choices``."""
        if not isinstance(value, str):
            raise self.fail(field, f"expected a string, got {_kind(value)}")
        if choices is not None and value not in choices:
            raise self.fail(
                field, f"expected one of {', '.join(repr(c) for c in choices)}, got {value!r}"
            )
        return value

    def text(self, value: Any, field: str, max_length: int = 2000) -> str:
        """Free text (a description): printable, one paragraph, at most ``max_length``."""
        text = self.string(value, field)
        if len(text) > max_length:
            raise self.fail(field, f"expected at most {max_length} characters, got {len(text)}")
        if not text.isprintable():
            raise self.fail(field, "expected printable text (no control characters)")
        return text

    def boolean(self, value: Any, field: str) -> bool:
        """A boolean."""
        if not isinstance(value, bool):
            raise self.fail(field, f"expected true or false, got {_kind(value)}")
        return value

    def number(
        self,
        value: Any,
        field: str,
        *,
        positive: bool = False,
        nonnegative: bool = False,
        integer: bool = False,
        within: tuple[float, float] | None = None,
    ) -> float:
        """A finite number (TOML integer or float; booleans are refused), optionally
        within the closed interval ``within``."""
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise self.fail(field, f"expected a number, got {_kind(value)}")
        if integer and not isinstance(value, int):
            raise self.fail(field, f"expected an integer, got {value!r}")
        try:
            x = float(value)
        except OverflowError:
            # TOML integers are unbounded in tomllib; float() of one past ~1.8e308 raises.
            raise self.fail(field, "expected a finite number, got an integer too large") from None
        if not math.isfinite(x):
            raise self.fail(field, f"expected a finite number, got {value!r}")
        if positive and x <= 0:
            raise self.fail(field, f"expected a number > 0, got {value!r}")
        if nonnegative and x < 0:
            raise self.fail(field, f"expected a number >= 0, got {value!r}")
        if within is not None and not within[0] <= x <= within[1]:
            raise self.fail(
                field, f"expected a number in [{within[0]:g}, {within[1]:g}], got {value!r}"
            )
        return x

    def integer(self, value: Any, field: str, *, minimum: int | None = None) -> int:
        """An integer, optionally ``>= minimum``."""
        x = int(self.number(value, field, integer=True))
        if minimum is not None and x < minimum:
            raise self.fail(field, f"expected an integer >= {minimum}, got {x}")
        return x

    def vector(self, value: Any, field: str, length: int | None = None) -> list[float]:
        """An array of finite numbers, optionally of a given length."""
        items = self._array(value, field, length)
        return [self.number(v, f"{field}[{i}]") for i, v in enumerate(items)]

    def matrix(self, value: Any, field: str, width: int | None = None) -> list[list[float]]:
        """A non-empty array of equal-length arrays of numbers."""
        if not isinstance(value, list) or not value:
            raise self.fail(field, f"expected a non-empty array of arrays, got {_kind(value)}")
        rows = [self.vector(v, f"{field}[{i}]", width) for i, v in enumerate(value)]
        if width is None and len({len(r) for r in rows}) != 1:
            raise self.fail(field, "expected rows of equal length")
        return rows

    def interval(self, value: Any, field: str) -> tuple[float, float]:
        """A ``[lower, upper]`` pair with lower <= upper."""
        lo, hi = self.vector(value, field, 2)
        if lo > hi:
            raise self.fail(field, f"expected lower <= upper, got [{value[0]}, {value[1]}]")
        return lo, hi


def _kind(value: Any) -> str:
    names = {
        bool: "a boolean",
        int: "an integer",
        float: "a float",
        str: "a string",
        list: "an array",
        dict: "a table",
    }
    return names.get(type(value), type(value).__name__)


def probe(path: Path, test: str = "exists") -> bool:
    """``path.exists()`` (or ``is_file``, ``is_dir``) that is False, not an error, for a
    name the file system cannot take (too long, an embedded NUL)."""
    try:
        return bool(getattr(path, test)())
    except (OSError, ValueError):
        return False


def _os_reason(exc: BaseException) -> str:
    """An OS error in words, without the file name (the message names it already)."""
    reason = getattr(exc, "strerror", None) or str(exc)
    return f"{exc.__class__.__name__}: {reason}"


def _file_kind(mode: int) -> str:
    kinds = (
        (stat.S_ISDIR, "a directory"),
        (stat.S_ISFIFO, "a FIFO"),
        (stat.S_ISCHR, "a character device"),
        (stat.S_ISBLK, "a block device"),
        (stat.S_ISSOCK, "a socket"),
    )
    return next((name for test, name in kinds if test(mode)), "a special file")


_PLAIN_KEY = re.compile(r"[A-Za-z0-9_-]{1,64}")


def key_name(key: str) -> str:
    """A TOML key as a field name: as written when plain, else quoted (one printable line)."""
    return key if _PLAIN_KEY.fullmatch(key) else ascii(key)
