"""Model files: the built-in ones load, bad ones fail with a message naming file and field.

The corpus in tests/data/bad_models/ holds one mistake per file; each file's exact expected
message is kept here. Hypothesis then fuzzes the loader with random bad values and random
edits of the TOML text: every outcome is a table or a ModelFileError, never a crash.
"""

from __future__ import annotations

import copy
import math
import subprocess
import sys
import tomllib
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import kinsim
from kinsim.errors import KinsimError, ModelFileError
from kinsim.model.bounds import name_problem
from kinsim.model.catalog import builtin_robot_names, models_root
from kinsim.model.dh import Convention, DHTable, JointType
from kinsim.model.fields import Fields
from kinsim.model.modelfile import parse_model

BAD = Path(__file__).parents[1] / "data" / "bad_models"

# file stem -> (field, reason): the message is "<path>: <field>: <reason>".
EXPECTED: dict[str, tuple[str, str]] = {
    "toml_syntax_error": ("", "TOML syntax error: Invalid value (at line 18, column 5)"),
    "unterminated_string": (
        "",
        "TOML syntax error: Illegal character '\\n' (at line 2, column 10)",
    ),
    "not_utf8": (
        "",
        "cannot be read (UnicodeDecodeError: 'utf-8' codec can't decode byte 0xe9 in "
        "position 11: invalid continuation byte)",
    ),
    "empty_file": ("name", "missing; this key is required"),
    "missing_name": ("name", "missing; this key is required"),
    "empty_name": ("name", "expected a non-empty name"),
    "name_not_string": ("name", "expected a string, got an integer"),
    "unknown_top_key": (
        "colour",
        "unknown key; expected one of angle_unit, base, convention, description, joints, "
        "kind, length_unit, name, ready, sources, tool",
    ),
    "unknown_convention": ("convention", "expected one of 'modified', 'standard', got 'craig'"),
    "unknown_angle_unit": ("angle_unit", "expected one of 'deg', 'rad', got 'degrees'"),
    "unknown_length_unit": ("length_unit", "expected one of 'm', 'mm', got 'cm'"),
    "missing_joints": ("joints", "missing; this key is required"),
    "no_joints": ("joints", "expected at least 1 entry"),
    "joints_not_tables": (
        "joints",
        "expected an array of tables ([[joints]]), got an array holding an integer",
    ),
    "joints_single_table": ("joints", "expected an array of tables ([[joints]]), got a table"),
    "unknown_joint_key": (
        "joints[1].offset",
        "unknown key; expected one of a, acceleration, alpha, armature, d, damping, friction, "
        "jerk, limits, link, name, theta, torque, type, velocity",
    ),
    "missing_joint_key": ("joints[2].theta", "missing; this key is required"),
    "unknown_joint_type": ("joints[2].type", "expected one of 'R', 'P', got 'S'"),
    "alpha_string": ("joints[0].alpha", "expected a number, got a string"),
    "a_boolean": ("joints[2].a", "expected a number, got a boolean"),
    # tomllib reads TOML integers unbounded; float() of this one would overflow.
    "a_huge_integer": ("joints[2].a", "expected a finite number, got an integer too large"),
    "d_nan": ("joints[3].d", "expected a finite number, got nan"),
    "theta_inf": ("joints[0].theta", "expected a finite number, got -inf"),
    "limits_inverted": ("joints[3].limits", "expected lower <= upper, got [90.0, -90.0]"),
    "limits_three_values": ("joints[0].limits", "expected an array of 2 numbers, got 3"),
    "limits_not_array": ("joints[2].limits", "expected an array of numbers, got a float"),
    "limits_nan": ("joints[1].limits[1]", "expected a finite number, got nan"),
    "limits_string_item": ("joints[3].limits[1]", "expected a number, got a string"),
    "prismatic_without_limits": (
        "joints[1].limits",
        "missing; a prismatic joint needs its stroke [lower, upper]",
    ),
    "duplicate_joint_name": (
        "joints[2].name",
        "expected a unique name; 'elbow' is already the name of joints[0]",
    ),
    "tool_xyz_two_values": ("tool.xyz", "expected an array of 3 numbers, got 2"),
    "tool_unknown_key": ("tool.quat", "unknown key; expected one of rpy, xyz"),
    "tool_rpy_inf": ("tool.rpy[1]", "expected a finite number, got inf"),
    "base_not_table": ("base", "expected a table, got a float"),
    "sources_not_strings": ("sources[1]", "expected a string, got an integer"),
    "ready_too_short": ("ready", "expected an array of 4 numbers, one per joint"),
    "link_mass_negative": (
        "joints[1].link.mass",
        "expected a positive finite number of kg, at most 10000, got -1.0",
    ),
    "inertia_not_positive_definite": (
        "joints[1].link.inertia",
        "expected a positive definite inertia matrix, got one whose smallest principal moment "
        "is -0.01 kg m^2 (ixx, iyy, izz, ixy, ixz, iyz in kg m^2)",
    ),
    "torque_zero": ("joints[1].torque", "expected a number of N m in (0, 1e+06], got 0.0"),
    "ready_outside_limits": (
        "ready[1]",
        "expected a value within the joint's limits [0.2, 0.8] m, got 0.9",
    ),
}


def test_corpus_is_complete() -> None:
    on_disk = sorted(p.stem for p in BAD.glob("*.toml"))
    assert on_disk == sorted(EXPECTED)
    assert len(on_disk) >= 20


@pytest.mark.parametrize("stem", sorted(EXPECTED))
def test_bad_file_message(stem: str) -> None:
    path = BAD / f"{stem}.toml"
    field, reason = EXPECTED[stem]
    with pytest.raises(ModelFileError) as info:
        kinsim.load_model_file(path)
    err = info.value
    where = f"{path}: {field}" if field else str(path)
    assert str(err) == f"{where}: {reason}"
    assert (err.path, err.field, err.reason) == (str(path), field, reason)
    assert "\n" not in str(err)
    # The same through load_robot, the way users reach it.
    with pytest.raises(ModelFileError, match="^" + str(path).replace("\\", "\\\\")):
        kinsim.load_robot(path)


def test_bad_file_via_cli_is_one_line_and_exit_2() -> None:
    path = BAD / "limits_inverted.toml"
    proc = subprocess.run(
        [sys.executable, "-m", "kinsim", "fk", str(path), "--q", "0,0.5,0,0"],
        capture_output=True,
        text=True,
        timeout=60,
        check=False,
    )
    assert proc.returncode == 2
    assert proc.stdout == ""
    assert proc.stderr == (
        f"kinsim: error: {path}: joints[3].limits: expected lower <= upper, got [90.0, -90.0]\n"
    )


# ---------------------------------------------------------------------------------------
# Good files


@pytest.mark.parametrize("name", builtin_robot_names())
def test_builtin_model_files_load(name: str) -> None:
    path = models_root() / name / f"{name}.toml"
    table = kinsim.load_model_file(path)
    assert isinstance(table, DHTable)
    assert table.name == name
    data = tomllib.loads(path.read_text())
    assert table.convention is Convention(data["convention"])
    assert table.dof == len(data["joints"])
    ang = math.pi / 180 if data["angle_unit"] == "deg" else 1.0
    for row, joint in zip(table.rows, data["joints"], strict=True):
        assert row.joint_type is JointType(joint["type"])
        assert row.alpha == pytest.approx(joint["alpha"] * ang, abs=1e-15)
        assert row.theta == pytest.approx(joint["theta"] * ang, abs=1e-15)
        assert (row.a, row.d) == (joint["a"], joint["d"])
        scale = 1.0 if joint["type"] == "P" else ang
        assert (row.lower, row.upper) == pytest.approx([v * scale for v in joint["limits"]])


def test_units_are_converted_once_at_loading(tmp_path: Path) -> None:
    text = """
name = "mm_deg"
convention = "standard"
angle_unit = "deg"
length_unit = "mm"

[[joints]]
type = "R"
alpha = 90
a = 250
d = 100
theta = 45
limits = [-90, 90]

[[joints]]
type = "P"
alpha = -90
a = 0
d = 50
theta = 180
limits = [0, 400]

[base]
xyz = [1000, 0, 0]
rpy = [0, 0, 90]

[tool]
xyz = [0, 0, 10]
"""
    path = tmp_path / "mm_deg.toml"
    path.write_text(text)
    table = kinsim.load_model_file(path)
    r1, r2 = table.rows
    assert (r1.alpha, r1.a, r1.d, r1.theta) == pytest.approx((math.pi / 2, 0.25, 0.1, math.pi / 4))
    assert (r1.lower, r1.upper) == pytest.approx((-math.pi / 2, math.pi / 2))
    assert (r2.alpha, r2.a, r2.d, r2.theta) == pytest.approx((-math.pi / 2, 0.0, 0.05, math.pi))
    assert (r2.lower, r2.upper) == pytest.approx((0.0, 0.4))
    np.testing.assert_allclose(
        table.base.matrix,
        np.array([[0, -1, 0, 1.0], [1, 0, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]),
        atol=1e-15,
    )
    np.testing.assert_allclose(table.tool.matrix[:3, 3], [0, 0, 0.01])
    # Revolute limits default to +-pi when omitted; joint names default to joint<i>.
    path.write_text(text.replace("limits = [-90, 90]\n", "", 1))
    table = kinsim.load_model_file(path)
    assert (table.rows[0].lower, table.rows[0].upper) == (-math.pi, math.pi)
    assert table.joint_names == ("joint1", "joint2")


def test_missing_file_and_unknown_robot(tmp_path: Path) -> None:
    missing = tmp_path / "nope.toml"
    with pytest.raises(ModelFileError) as info:
        kinsim.load_model_file(missing)
    assert str(info.value) == f"{missing}: file not found"
    with pytest.raises(KinsimError, match=r"^nope: no such robot; expected a built-in name"):
        kinsim.load_robot("nope")


# ---------------------------------------------------------------------------------------
# Fuzzing


def _valid() -> dict[str, Any]:
    return tomllib.loads((models_root() / "stanford" / "stanford.toml").read_text())


VALID = _valid()


def _parse_or_error(source: dict[str, Any] | str) -> DHTable | ModelFileError:
    """Parse TOML text or a parsed dict as ``fuzz.toml``; any other exception propagates."""
    f = Fields("fuzz.toml", ModelFileError)
    try:
        return parse_model(f.parse(source) if isinstance(source, str) else source, "fuzz.toml")
    except ModelFileError as exc:
        return exc


NUMERIC_JOINT_KEYS = ("alpha", "a", "d", "theta")

not_a_number = st.one_of(
    st.text(max_size=5),
    st.booleans(),
    st.lists(st.floats(allow_nan=False), max_size=3),
    st.dictionaries(st.text(max_size=3), st.integers(), max_size=2),
    st.none(),
)
non_finite = st.one_of(
    st.sampled_from([math.nan, math.inf, -math.inf]),
    st.integers(min_value=2**1024, max_value=2**1100),
    st.integers(min_value=-(2**1100), max_value=-(2**1024)),
)
bad_number = st.one_of(not_a_number, non_finite)


@settings(max_examples=300, deadline=None)
@given(
    joint=st.integers(0, len(VALID["joints"]) - 1),
    key=st.sampled_from(NUMERIC_JOINT_KEYS),
    value=bad_number,
)
def test_fuzz_bad_joint_number_names_its_field(joint: int, key: str, value: Any) -> None:
    data = copy.deepcopy(VALID)
    data["joints"][joint][key] = value
    with pytest.raises(ModelFileError) as info:
        parse_model(data, "fuzz.toml")
    assert info.value.field == f"joints[{joint}].{key}"
    assert str(info.value).startswith(f"fuzz.toml: joints[{joint}].{key}: expected a")


@settings(max_examples=300, deadline=None)
@given(
    joint=st.integers(0, len(VALID["joints"]) - 1),
    limits=st.one_of(
        st.tuples(st.floats(allow_nan=False), st.floats(allow_nan=False)).filter(
            lambda p: math.isfinite(p[0]) and math.isfinite(p[1]) and p[0] > p[1]
        ),
        st.lists(st.floats(-10, 10), min_size=0, max_size=5).filter(lambda v: len(v) != 2),
        st.tuples(bad_number, st.floats(-1, 1)),
        st.tuples(st.floats(-1, 1), bad_number),
        not_a_number.filter(lambda v: not isinstance(v, list)),
    ),
)
def test_fuzz_bad_limits_name_their_field(joint: int, limits: Any) -> None:
    data = copy.deepcopy(VALID)
    data["joints"][joint]["limits"] = list(limits) if isinstance(limits, tuple) else limits
    with pytest.raises(ModelFileError) as info:
        parse_model(data, "fuzz.toml")
    assert info.value.field.startswith(f"joints[{joint}].limits")


@settings(max_examples=200, deadline=None)
@given(
    key=st.sampled_from(["name", "convention", "angle_unit", "length_unit", "joints", "tool"]),
    value=st.one_of(st.text(max_size=8), st.integers(), st.booleans(), st.floats(), st.none()),
)
def test_fuzz_bad_top_level_value(key: str, value: Any) -> None:
    data = copy.deepcopy(VALID)
    data[key] = value
    valid = {
        "name": isinstance(value, str) and name_problem(value) == "",
        "convention": value in ("modified", "standard"),
        "angle_unit": value in ("deg", "rad"),
        "length_unit": value in ("m", "mm"),
    }.get(key, False)
    outcome = _parse_or_error(data)
    if valid:
        assert isinstance(outcome, DHTable)
    else:
        assert isinstance(outcome, ModelFileError)
        assert outcome.field == key


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data())
def test_fuzz_edited_toml_text_never_crashes(data: st.DataObject) -> None:
    """Random deletions, insertions and replacements in a real model file's text."""
    text = (models_root() / "planar_rpr" / "planar_rpr.toml").read_text()
    for _ in range(data.draw(st.integers(1, 4))):
        i = data.draw(st.integers(0, len(text)))
        j = data.draw(st.integers(i, min(len(text), i + 8)))
        insert = data.draw(
            st.sampled_from(["", "=", "[", "]", '"', "nan", "-", "1e999", "x", "\n"])
        )
        text = text[:i] + insert + text[j:]
    outcome = _parse_or_error(text)
    if isinstance(outcome, ModelFileError):
        assert str(outcome).startswith("fuzz.toml: ")
        assert "\n" not in str(outcome)
    else:
        table = outcome
        assert table.dof >= 1
        assert all(math.isfinite(v) for r in table.rows for v in (r.alpha, r.a, r.d, r.theta))
        assert all(r.lower <= r.upper for r in table.rows)


def test_published_rate_limits_in_si_and_round_trip() -> None:
    # Franka's q-dot, q-ddot, q-dddot max (rad/s, rad/s^2, rad/s^3), as the model file states.
    panda = kinsim.load_robot("panda")
    want = np.array(
        [
            [2.175, 15.0, 7500.0],
            [2.175, 7.5, 3750.0],
            [2.175, 10.0, 5000.0],
            [2.175, 12.5, 6250.0],
            [2.61, 15.0, 7500.0],
            [2.61, 20.0, 10000.0],
            [2.61, 20.0, 10000.0],
        ]
    )
    np.testing.assert_array_equal(panda.rate_limits, want)
    # The UR5e's speed is stated in deg/s: 180 deg/s is pi rad/s; no acceleration limit.
    ur5e = kinsim.load_robot("ur5e")
    np.testing.assert_allclose(ur5e.rate_limits[:, 0], math.pi, rtol=1e-15)
    assert np.isinf(ur5e.rate_limits[:, 1:]).all()
    # A model written back keeps them (mm for a prismatic joint: mm/s in the file).
    from kinsim.model.model_text import model_text

    text = model_text(panda.table)
    again = parse_model(tomllib.loads(text), "panda_again.toml")
    np.testing.assert_allclose(
        [[r.velocity, r.acceleration, r.jerk] for r in again.rows], want, rtol=1e-12
    )
    data = tomllib.loads((models_root() / "stanford" / "stanford.toml").read_text())
    data["length_unit"] = "mm"
    for joint in data["joints"]:
        for key in ("a", "d"):
            joint[key] *= 1000.0
        if joint["type"] == "P":
            joint["limits"] = [x * 1000.0 for x in joint["limits"]]
            joint["velocity"] = 500.0
    data["ready"][2] *= 1000.0  # the boom's stroke
    table = parse_model(data, "stanford_mm.toml")
    assert table.rows[2].velocity == pytest.approx(0.5)
    assert math.isinf(table.rows[0].velocity)
