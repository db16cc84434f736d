"""Sweep files: one base scenario, and the parameters that vary it.

```toml
scenario = "../scenarios/puma_circle.toml"  # the base scenario (relative to this file)
angle_unit = "deg"                          # units of the dh.* offsets below
length_unit = "mm"
mode = "grid"                               # "grid": every combination; "random": samples
# samples = 200                             # random: how many variants
# seed = 0                                  # random: the draws (0 to 4294967295)
# record = false                            # also write every variant's full recording

[[parameters]]
field = "path.radius"          # any number (or string, boolean) of the scenario file
values = [0.05, 0.1, 0.15]     # in the scenario file's own units
[[parameters]]
field = "dh.joints[1].a"       # the simulated robot's DH table: an offset from its value
range = [-1.0, 1.0]            # grid: with steps; random: uniform in the range
steps = 5
```

A ``dh.joints[i].<alpha|a|d|theta>`` parameter perturbs the robot MuJoCo simulates, not
the one IK plans for: the task error then says how far the tool drifts from its target
when the real arm differs from its table by that much. Every variant is a scenario that
passes every check of a scenario file; a value that does not is refused, naming the
sweep file and the parameter, before anything runs.
"""

from __future__ import annotations

import dataclasses
import hashlib
import itertools
import re
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from kinsim.errors import KinsimError, ScenarioError, SweepError
from kinsim.ik.robot import Robot
from kinsim.model.bounds import MAX_LENGTH, MAX_PARAMETERS, MAX_SEED, MAX_TWIST, MAX_VARIANTS
from kinsim.model.fields import ANGLE_UNITS, LENGTH_UNITS, Fields, probe
from kinsim.scenario.load import parse_scenario, scenario_files
from kinsim.scenario.spec import Scenario
from kinsim.version import __version__

Value = float | int | str | bool
MODES = ("grid", "random")
SCENARIO_TABLES = ("path", "sim", "tolerances", "ik", "record")
"""Tables of a scenario file whose fields a sweep may vary."""
DH_FIELDS = {"alpha": "angle", "a": "length", "d": "length", "theta": "angle"}
_PART = re.compile(r"([A-Za-z_][A-Za-z0-9_]*)((?:\[\d{1,4}\])*)")


@dataclass(frozen=True)
class Parameter:
    """One varied field: its explicit values, or a range (``steps`` points on a grid)."""

    field: str
    values: tuple[Value, ...] = ()
    range: tuple[float, float] | None = None
    steps: int = 0

    def grid(self) -> list[Value]:
        """The grid points: the values, or ``steps`` points spanning the range."""
        if self.range is None:
            return list(self.values)
        lo, hi = self.range
        return [float(v) for v in np.linspace(lo, hi, self.steps)]

    def extremes(self) -> list[Value]:
        """The values whose validity implies every other's: the values, or the range's ends."""
        return list(self.values) if self.range is None else [self.range[0], self.range[1]]


@dataclass(frozen=True)
class Sweep:
    """A validated sweep file (see the module docstring)."""

    name: str
    path: Path
    source: str
    scenario_path: Path
    scenario_source: str
    mode: str
    samples: int
    seed: int
    record: bool
    parameters: tuple[Parameter, ...]
    angle_unit: str = "rad"
    """The sweep file's ``angle_unit``: its ``dh.*`` angle offsets, and how angles print."""
    length_unit: str = "m"
    """The sweep file's ``length_unit``: its ``dh.*`` length offsets, and how lengths print."""
    scenario_units: tuple[str, str] = ("rad", "m")
    """The base scenario file's ``angle_unit`` and ``length_unit``: what a scenario field's
    values are in (they are put into that file as written)."""

    def unit_of(self, field: str, kind: str | None = None) -> tuple[str, float]:
        """The unit a value of ``field`` (a parameter, or with ``kind`` "angle" or
        "length" an SI figure) is shown in, and its factor to SI; ``("", 1.0)`` for a
        scenario field (its value is shown as the scenario file has it)."""
        if kind is None and field.startswith("dh."):
            kind = DH_FIELDS[field.rsplit(".", 1)[1]]
        if kind == "angle":
            return self.angle_unit, ANGLE_UNITS[self.angle_unit]
        if kind == "length":
            return self.length_unit, LENGTH_UNITS[self.length_unit]
        return "", 1.0

    def shown(self, field: str, value: Value) -> str:
        """A parameter's value as the sweep file says it: a ``dh.*`` offset (kept in SI)
        in the sweep file's unit with its label, a scenario field as written."""
        unit, factor = self.unit_of(field)
        if unit and isinstance(value, float | int) and not isinstance(value, bool):
            return f"{round(value / factor, 9) + 0.0:g} {unit}"
        return repr(value)

    def variants(self) -> list[dict[str, Value]]:
        """Every variant's values by field, in a fixed order (seeded for random sweeps)."""
        if self.mode == "grid":
            grids = [p.grid() for p in self.parameters]
            return [
                dict(zip((p.field for p in self.parameters), combo, strict=True))
                for combo in itertools.product(*grids)
            ]
        rng = np.random.default_rng(self.seed)
        columns: list[list[Value]] = []
        for p in self.parameters:
            if p.range is None:
                picks = rng.integers(0, len(p.values), self.samples)
                columns.append([p.values[int(i)] for i in picks])
            else:
                columns.append([float(v) for v in rng.uniform(*p.range, self.samples)])
        return [
            {p.field: columns[j][i] for j, p in enumerate(self.parameters)}
            for i in range(self.samples)
        ]

    def digest(self) -> str:
        """What a sweep's results depend on: its file, its scenario, kinsim's version."""
        h = hashlib.sha256()
        for part in (self.source, self.scenario_source, __version__):
            h.update(part.encode("utf-8") + b"\0")
        return h.hexdigest()


def load_sweep(path: str | Path) -> Sweep:
    """Read and check a sweep file, and every parameter's values against its scenario.

    Raises:
        SweepError: naming the sweep file, the field and what was expected.
    """
    f = Fields(path, SweepError)
    text = f.read_text()
    data = f.parse(text)
    f.keys(
        data,
        "",
        ("scenario", "angle_unit", "length_unit", "parameters"),
        ("name", "mode", "samples", "seed", "record"),
    )
    f.units(data)
    here = Path(path)
    name = f.name(data.get("name", here.stem), "name")
    scenario_path = _scenario_file(f, f.string(data["scenario"], "scenario"), here)
    base_text = Fields(scenario_path, ScenarioError).read_text()
    mode = f.string(data.get("mode", "grid"), "mode", MODES)
    samples = 0
    if mode == "random":
        if "samples" not in data:
            raise f.fail("samples", "missing; mode = 'random' needs the number of variants")
        samples = _count(f, data["samples"], "samples")
    elif "samples" in data or "seed" in data:
        key = "samples" if "samples" in data else "seed"
        raise f.fail(key, "only used with mode = 'random'; remove it")
    seed = int(f.number(data.get("seed", 0), "seed", integer=True, within=(0, MAX_SEED)))
    record = f.boolean(data.get("record", False), "record")
    tables = f.tables(data["parameters"], "parameters")
    if len(tables) > MAX_PARAMETERS:
        raise f.fail("parameters", f"expected at most {MAX_PARAMETERS} entries, got {len(tables)}")
    params = tuple(_parameter(f, t, f"parameters[{i}]", mode) for i, t in enumerate(tables))
    fields = [p.field for p in params]
    for i, p in enumerate(params):
        if fields.index(p.field) != i:
            raise f.fail(f"parameters[{i}].field", f"{p.field!r} is already varied above")
    if mode == "grid":
        count = int(np.prod([len(p.grid()) for p in params], dtype=float))
        if count > MAX_VARIANTS:
            raise f.fail(
                "parameters", f"the grid has {count:,} variants, at most {MAX_VARIANTS:,} allowed"
            )
    sweep = Sweep(
        name,
        here,
        text,
        scenario_path,
        base_text,
        mode,
        samples,
        seed,
        record,
        params,
        angle_unit=f.angle_unit,
        length_unit=f.length_unit,
    )
    base = _base(sweep)
    angle, length = base.get("angle_unit"), base.get("length_unit")
    if angle in ANGLE_UNITS and length in LENGTH_UNITS:  # else refused just below
        sweep = dataclasses.replace(sweep, scenario_units=(str(angle), str(length)))
    try:
        parse_scenario(_copy(base), scenario_path, base_text)
    except KinsimError as exc:
        raise f.fail("scenario", f"the base scenario is not valid: {exc}") from None
    for i, p in enumerate(params):
        for value in p.extremes():
            try:
                variant(sweep, {p.field: value}, base)
            except KinsimError as exc:
                where = f"parameters[{i}].{'values' if p.range is None else 'range'}"
                raise f.fail(where, f"{p.field} = {value!r}: {_reason(exc)}") from None
    return sweep


def _reason(exc: KinsimError) -> str:
    """The mistake in a variant, without the file (the message names the sweep file)."""
    field, reason = getattr(exc, "field", ""), getattr(exc, "reason", "")
    if not reason:
        return str(exc)
    return f"{field}: {reason}" if field else reason


def _count(f: Fields, value: Any, at: str) -> int:
    n = int(f.number(value, at, integer=True))
    if not 1 <= n <= MAX_VARIANTS:
        raise f.fail(at, f"expected an integer in [1, {MAX_VARIANTS}], got {value!r}")
    return n


def _scenario_file(f: Fields, text: str, here: Path) -> Path:
    """The base scenario: a path relative to the sweep file, or a built-in scenario name."""
    candidate = Path(text) if Path(text).is_absolute() else here.parent / text
    if probe(candidate, "is_file"):
        return candidate
    builtin = {p.stem: p for p in scenario_files()}
    if text in builtin:
        return builtin[text]
    raise f.fail(
        "scenario",
        f"expected a scenario file (relative to this file) or a built-in "
        f"scenario name, got {text!r}"
        if text.isprintable()
        else f"expected a scenario file or a built-in scenario name, got {text!a}",
    )


def _parameter(f: Fields, t: dict[str, Any], at: str, mode: str) -> Parameter:
    f.keys(t, at, ("field",), ("values", "range", "steps"))
    field = f.string(t["field"], f"{at}.field")
    _check_field(f, field, f"{at}.field")
    has_values, has_range = "values" in t, "range" in t
    if has_values == has_range:
        raise f.fail(at, "expected exactly one of values = [...] or range = [lo, hi]")
    if has_values:
        if "steps" in t:
            raise f.fail(f"{at}.steps", "only used with range; remove it")
        raw = t["values"]
        if not isinstance(raw, list) or not raw:
            raise f.fail(f"{at}.values", "expected a non-empty array of values")
        if len(raw) > MAX_VARIANTS:
            raise f.fail(f"{at}.values", f"expected at most {MAX_VARIANTS} values")
        values = tuple(_value(f, v, f"{at}.values[{j}]", field) for j, v in enumerate(raw))
        return Parameter(field, values=values)
    ends = f.interval(t["range"], f"{at}.range")
    lo, hi = (float(_value(f, v, f"{at}.range", field)) for v in ends)
    steps = 0
    if mode == "grid":
        if "steps" not in t:
            raise f.fail(f"{at}.steps", "missing; a range on a grid needs its number of points")
        steps = _count(f, t["steps"], f"{at}.steps")
    elif "steps" in t:
        raise f.fail(f"{at}.steps", "only used on a grid (random sweeps draw from the range)")
    return Parameter(field, range=(lo, hi), steps=steps)


def _value(f: Fields, value: Any, at: str, field: str) -> Value:
    """One value: a DH offset in the sweep's units (returned in SI), or a plain TOML
    value for a scenario field (checked when the variant is)."""
    if field.startswith("dh."):
        kind = DH_FIELDS[field.rsplit(".", 1)[1]]
        if kind == "angle":
            return f.angle(value, at, bound=MAX_TWIST)
        return f.length(value, at, bound=MAX_LENGTH)
    if isinstance(value, bool | str):
        return f.text(value, at, 200) if isinstance(value, str) else value
    return f.number(value, at) if isinstance(value, float) else int(f.number(value, at))


def _parts(field: str) -> list[str | int] | None:
    """``path.center[0]`` as ``["path", "center", 0]``; None when malformed."""
    out: list[str | int] = []
    for part in field.split("."):
        m = _PART.fullmatch(part)
        if m is None:
            return None
        out.append(m.group(1))
        out += [int(i) for i in re.findall(r"\[(\d+)\]", m.group(2))]
    return out


def _check_field(f: Fields, field: str, at: str) -> None:
    parts = _parts(field) if len(field) <= 200 else None
    if parts is None or len(parts) < 2:
        raise f.fail(at, f"expected a dotted field such as 'path.radius', got {field!a}")
    if parts[0] == "dh":
        if not (
            len(parts) == 4
            and parts[1] == "joints"
            and isinstance(parts[2], int)
            and parts[3] in DH_FIELDS
        ):
            raise f.fail(at, f"expected dh.joints[<i>].<{'|'.join(DH_FIELDS)}>, got {field!a}")
    elif parts[0] not in SCENARIO_TABLES:
        raise f.fail(
            at,
            f"expected a field of [{'], ['.join(SCENARIO_TABLES)}] or dh.joints[i], got {field!a}",
        )


def _base(sweep: Sweep) -> dict[str, Any]:
    f = Fields(sweep.path, SweepError)
    try:
        return Fields(sweep.scenario_path, ScenarioError).parse(sweep.scenario_source)
    except ScenarioError as exc:
        raise f.fail("scenario", f"the base scenario is not valid: {exc}") from None


def variant(sweep: Sweep, values: dict[str, Value], base: dict[str, Any] | None = None) -> Scenario:
    """The scenario of one variant: the base scenario with ``values`` put in.

    Raises:
        KinsimError: the variant is not a valid scenario.
    """
    data = tomllib.loads(sweep.scenario_source) if base is None else _copy(base)
    offsets: list[tuple[str, list[str | int], float]] = []
    for field, value in values.items():
        parts = _parts(field)
        assert parts is not None
        if parts[0] == "dh":
            offsets.append((field, parts, float(value)))
            continue
        _put(sweep, data, parts, value, field)
    sc = parse_scenario(data, sweep.scenario_path, sweep.scenario_source)
    if offsets:
        sc = dataclasses.replace(sc, plant=_perturbed(sweep, sc, offsets))
    return sc


def _copy(data: Any) -> Any:
    if isinstance(data, dict):
        return {k: _copy(v) for k, v in data.items()}
    if isinstance(data, list):
        return [_copy(v) for v in data]
    return data


def _put(
    sweep: Sweep, data: dict[str, Any], parts: list[str | int], value: Value, field: str
) -> None:
    node: Any = data
    for i, key in enumerate(parts[:-1]):
        nxt = parts[i + 1]
        if isinstance(key, int):
            if not isinstance(node, list) or key >= len(node):
                raise SweepError(sweep.path, field, "no such array item in the scenario file")
            node = node[key]
            continue
        if not isinstance(node, dict):
            raise SweepError(sweep.path, field, "not a table in the scenario file")
        if key not in node:
            if isinstance(nxt, int):
                raise SweepError(sweep.path, field, f"the scenario file has no {key!r} array")
            node[key] = {}
        node = node[key]
    last = parts[-1]
    if isinstance(last, int):
        if not isinstance(node, list) or last >= len(node):
            raise SweepError(sweep.path, field, "no such array item in the scenario file")
        node[last] = value
    elif isinstance(node, dict):
        node[last] = value
    else:
        raise SweepError(sweep.path, field, "not a table in the scenario file")


def _perturbed(
    sweep: Sweep, sc: Scenario, offsets: list[tuple[str, list[str | int], float]]
) -> Robot:
    mech = sc.mechanism.chain
    if mech is None:
        raise SweepError(sweep.path, "", "dh.* perturbations need a serial robot (a DH table)")
    rows = list(mech.table.rows)
    for field, parts, delta in offsets:
        i, key = int(parts[2]), str(parts[3])
        if i >= len(rows):
            raise SweepError(
                sweep.path,
                field,
                f"the robot has {len(rows)} joints (joints[0] to joints[{len(rows) - 1}])",
            )
        rows[i] = dataclasses.replace(rows[i], **{key: getattr(rows[i], key) + delta})
    table = dataclasses.replace(mech.table, rows=tuple(rows))
    return Robot(table, source=mech.source)
