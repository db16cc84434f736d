"""The README's table of accepted ranges states the values kinsim.model.bounds enforces."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from kinsim.model import bounds
from kinsim.model.bounds import name_problem
from kinsim.scenario.spec import MAX_SAMPLES

README = (
    Path(__file__).resolve().parents[2] / "docs" / "file-formats.md"
).read_text()  # its bounds table

STATED = {
    "MAX_LENGTH": ("within ±100 m", bounds.MAX_LENGTH == 100.0),
    "MAX_TWIST": ("within ±360 deg", math.isclose(math.degrees(bounds.MAX_TWIST), 360.0)),
    "MAX_JOINT_ANGLE": (
        "within ±720 deg",
        math.isclose(math.degrees(bounds.MAX_JOINT_ANGLE), 720.0),
    ),
    "MAX_JOINT_VALUE": ("within ±1e4 rad (m for prismatic joints)", bounds.MAX_JOINT_VALUE == 1e4),
    "MAX_POSITION": ("within ±1e5 m", bounds.MAX_POSITION == 1e5),
    "MAX_JOINTS": ("at most 64", bounds.MAX_JOINTS == 64),
    "MAX_JOINT_RATES": (
        "up to 1000 rad/s, 1e6 rad/s², 1e9 rad/s³",
        bounds.MAX_JOINT_RATES == (1e3, 1e6, 1e9),
    ),
    "MAX_MASS": ("up to 10000 kg", bounds.MAX_MASS == 1e4),
    "MAX_JOINT_EFFORT": ("up to 1e6 N m", bounds.MAX_JOINT_EFFORT == 1e6),
    "MIN_LINK": ("at least 1 mm", bounds.MIN_LINK == 1e-3),
    "MAX_NAME": ("1–64 of", bounds.MAX_NAME == 64),
    "MAX_DURATION": (
        "up to 1e6 s and 20,000,000 steps",
        bounds.MAX_DURATION == 1e6 and MAX_SAMPLES == 20_000_000,
    ),
    "MIN_JUDGED_SAMPLES": ("at least 10 steps", bounds.MIN_JUDGED_SAMPLES == 10),
    "TIMESTEP": ("1e-05 to 0.05 s", bounds.TIMESTEP == (1e-5, 0.05)),
    "BANDWIDTH": ("0.1 to 10000 rad/s", bounds.BANDWIDTH == (0.1, 1e4)),
    "DAMPRATIO": ("0.05 to 10", bounds.DAMPRATIO == (0.05, 10.0)),
    "MAX_POSITION_TOLERANCE": ("up to 1 m", bounds.MAX_POSITION_TOLERANCE == 1.0),
    "MAX_TURNS": ("up to 1000 turns", bounds.MAX_TURNS == 1000.0),
    "MAX_FREQUENCY": ("up to 100 Hz", bounds.MAX_FREQUENCY == 100.0),
    "MAX_WAYPOINTS": ("at most 10000", bounds.MAX_WAYPOINTS == 10_000),
    "MAX_OBSTACLES": ("at most 256", bounds.MAX_OBSTACLES == 256),
    "MAX_REDUNDANCY_VALUES": ("2 to 361 values", bounds.MAX_REDUNDANCY_VALUES == 361),
    "MAX_CHECK_SAMPLES": ("1 to 10,000,000", bounds.MAX_CHECK_SAMPLES == 10_000_000),
    "MAX_SEED": ("seed 0 to 4294967295", bounds.MAX_SEED == 4294967295),
    "RECORD_RATE": ("0.01 to 100000 Hz", bounds.RECORD_RATE == (0.01, 1e5)),
    "MAX_JOBS": ("1 to 256 processes", bounds.MAX_JOBS == 256),
    "MAX_VARIANTS": ("at most 100,000 variants", bounds.MAX_VARIANTS == 100_000),
    "MAX_PARAMETERS": ("at most 16 parameters", bounds.MAX_PARAMETERS == 16),
    "MIN_CERTIFICATE_SAMPLES": (
        "10,000 to 10,000,000",
        bounds.MIN_CERTIFICATE_SAMPLES == 10_000 and bounds.MAX_CHECK_SAMPLES == 10_000_000,
    ),
    "MAX_DESCRIPTION_BYTES": ("at most 64 MiB", bounds.MAX_DESCRIPTION_BYTES == 64 << 20),
    "MAX_GRADE_SAMPLES": ("1 to 1,000,000", bounds.MAX_GRADE_SAMPLES == 1_000_000),
    "USER_CALL_TIMEOUT": ("0.001 to 3600 s", bounds.USER_CALL_TIMEOUT == (0.001, 3600.0)),
    "MAX_WORKSPACE_SAMPLES": (
        "1 to 1,000,000,000",
        bounds.MAX_WORKSPACE_SAMPLES == 1_000_000_000,
    ),
    "MIN_VOXEL": ("0.0001 to 100 m", bounds.MIN_VOXEL == 1e-4),
    "MAX_VOXELS": ("at most 16,777,216 voxels", bounds.MAX_VOXELS == 16_777_216),
    "MAX_ORIENTATIONS": ("1 to 4096", bounds.MAX_ORIENTATIONS == 4096),
    "MAX_IK_SOLVES": ("at most 20,000,000 IK solves", bounds.MAX_IK_SOLVES == 20_000_000),
}


@pytest.mark.parametrize("name", sorted(STATED))
def test_readme_states_each_bound(name: str) -> None:
    words, holds = STATED[name]
    row = next((line for line in README.splitlines() if f"`{name}`" in line), "")
    assert row, f"{name} is not in the README's table"
    assert words in row
    assert holds, f"{name} differs from what the README says ({words})"


@pytest.mark.parametrize(
    ("name", "ok"),
    [
        ("puma560", True),
        ("a" * 64, True),
        ("a" * 65, False),
        ("ur5e.v2-left_arm", True),
        ("", False),
        (".hidden", False),
        ("-flag", False),
        ("a/b", False),
        ("a b", False),
        ("a\x00b", False),
        ("é", False),
        ("..", False),
    ],
)
def test_names(name: str, ok: bool) -> None:
    assert (name_problem(name) == "") is ok
