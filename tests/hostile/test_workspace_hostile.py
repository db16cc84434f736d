"""`kinsim workspace` under hostile arguments: one stderr line naming the option, exit 2,
no traceback, nothing printed on stdout, and no file written or changed (models/, logs/,
and the folder the outputs would go to); and fuzzed numbers in --plane, --voxel and
--orientation (huge, tiny, NaN, infinite, empty), answered or refused in one line."""

from __future__ import annotations

import json
import os
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from test_corpus import REPO, snapshot

from kinsim.cli import main

BAD_MODEL = REPO / "tests" / "data" / "bad_models" / "d_nan.toml"
W = ("workspace", "puma560", "--samples", "1000")
F = ("workspace", "planar_3r", "--samples", "1000")

CASES: list[tuple[str, tuple[str, ...], tuple[str, ...]]] = [
    ("samples-zero", ("workspace", "puma560", "--samples", "0"), ("--samples",)),
    ("samples-negative", ("workspace", "puma560", "--samples", "-5"), ("--samples",)),
    ("samples-huge", ("workspace", "puma560", "--samples", "10000000000"), ("--samples",)),
    ("samples-float", ("workspace", "puma560", "--samples", "1.5"), ("--samples",)),
    ("samples-text", ("workspace", "puma560", "--samples", "many"), ("--samples",)),
    ("seed-negative", (*W, "--seed", "-1"), ("--seed",)),
    ("seed-huge", (*W, "--seed", str(2**40)), ("--seed",)),
    ("voxel-zero", (*W, "--voxel", "0"), ("--voxel", "voxel edge")),
    ("voxel-negative", (*W, "--voxel", "-0.1"), ("--voxel",)),
    ("voxel-nan", (*W, "--voxel", "nan"), ("--voxel", "finite")),
    ("voxel-inf", (*W, "--voxel", "inf"), ("--voxel", "finite")),
    ("voxel-text", (*W, "--voxel", "fine"), ("--voxel",)),
    ("voxel-empty", (*W, "--voxel", ""), ("--voxel",)),
    ("voxel-two", (*W, "--voxel", "0.1,0.2"), ("--voxel", "1")),
    ("voxel-tiny", (*W, "--voxel", "1e-9"), ("--voxel", "0.0001")),
    ("voxel-huge", (*W, "--voxel", "1e3"), ("--voxel", "100")),
    ("voxel-memory", (*W, "--voxel", "0.0002"), ("--voxel", "voxels", "use a voxel of at least")),
    ("plane-axis", (*W, "--plane", "w=0.3"), ("--plane",)),
    ("plane-empty-value", (*W, "--plane", "x="), ("--plane", "empty")),
    ("plane-nan", (*W, "--plane", "x=nan"), ("--plane", "finite")),
    ("plane-far", (*W, "--plane", "x=1e9"), ("--plane", "within")),
    ("plane-three", (*W, "--plane", "1,2,3"), ("--plane", "6")),
    ("plane-zero-normal", (*W, "--plane", "0,0,0,0,0,0"), ("--plane", "non-zero normal")),
    ("plane-nan-normal", (*W, "--plane", "0,0,0,nan,0,1"), ("--plane", "finite")),
    ("plane-misses", (*W, "--plane", "z=50"), ("--plane", "does not cut")),
    ("plane-off-planar", (*F, "--plane", "z=0.5"), ("--plane", "does not cut")),
    ("orientation-two", (*W, "--orientation", "0,0"), ("--orientation", "3")),
    ("orientation-nan", (*W, "--orientation", "nan,0,0"), ("--orientation", "finite")),
    ("orientation-huge", (*W, "--orientation", "1e9,0,0", "--deg"), ("--orientation",)),
    ("orientation-fivebar", ("workspace", "fivebar", "--orientation", "0"), ("--orientation",)),
    ("orientation-doggy-three", ("workspace", "doggy", "--orientation", "0,0,0"), ("1",)),
    ("orientations-zero", (*W, "--orientations", "0"), ("--orientations",)),
    ("orientations-huge", (*W, "--orientations", "5000"), ("--orientations",)),
    ("orientations-text", (*W, "--orientations", "all"), ("--orientations",)),
    (
        "orientation-both",
        (*W, "--orientation", "0,0,0", "--orientations", "3"),
        ("kinsim workspace", "not allowed"),
    ),
    (
        "orientations-numeric",
        ("workspace", "panda", "--samples", "1000", "--orientations", "3"),
        ("--orientation", "numeric"),
    ),
    (
        "orientations-too-many-solves",
        (*W, "--voxel", "0.01", "--orientations", "4000"),
        ("--orientations", "IK solves"),
    ),
    ("color-unknown", (*W, "--color", "red"), ("kinsim workspace", "--color")),
    (
        "color-branches-numeric",
        ("workspace", "panda", "--samples", "1000", "--color", "branches"),
        ("--color", "numeric"),
    ),
    ("color-orientations-none", (*W, "--color", "orientations"), ("--color",)),
    ("png-suffix", (*W, "--png", "{d}/map.jpg"), ("--png", ".png")),
    ("png-folder", (*W, "--png", "{d}/folder.png"), ("--png", "folder")),
    ("png-missing-folder", (*W, "--png", "{d}/nope/map.png"), ("--png", "no folder")),
    ("png-proc", (*W, "--png", "/proc/map.png"), ("--png", "cannot write")),
    ("rrd-suffix", (*W, "--rrd", "{d}/map.txt"), ("--rrd", ".rrd")),
    ("rrd-folder", (*W, "--rrd", "{d}/folder.rrd"), ("--rrd", "folder")),
    ("rrd-missing-folder", (*W, "--rrd", "{d}/nope/map.rrd"), ("--rrd", "no folder")),
    (
        "png-rrd-same-file",
        (*W, "--png", "{d}/target.png", "--rrd", "{d}/link.rrd"),
        ("--png and --rrd",),
    ),
    ("unknown-robot", ("workspace", "no_such_robot"), ("no_such_robot",)),
    ("bad-model", ("workspace", str(BAD_MODEL)), ("d_nan.toml",)),
    ("missing-robot", ("workspace",), ("kinsim workspace",)),
    (
        "linkage-samples-and-voxel",
        ("workspace", "fivebar", "--samples", "100", "--voxel", "0.01"),
        ("--samples", "not both"),
    ),
]


@pytest.fixture(scope="module")
def folder(tmp_path_factory: pytest.TempPathFactory) -> Path:
    d = tmp_path_factory.mktemp("workspace_hostile")
    (d / "folder.png").mkdir()
    (d / "folder.rrd").mkdir()
    (d / "target.png").write_bytes(b"an earlier picture")
    os.symlink(d / "target.png", d / "link.rrd")
    return d


@pytest.mark.parametrize(("case", "argv", "fragments"), CASES, ids=[c[0] for c in CASES])
def test_hostile_workspace_argument(
    capsys: pytest.CaptureFixture[str],
    folder: Path,
    case: str,
    argv: tuple[str, ...],
    fragments: tuple[str, ...],
) -> None:
    args = [a.replace("{d}", str(folder)) for a in argv]
    before = snapshot(REPO / "models", REPO / "logs", folder)
    got = main(args)
    out, err = capsys.readouterr()
    assert got == 2, f"{case}: exit {got}, stderr {err!r}, stdout {out[:300]!r}"
    assert "Traceback" not in err + out
    assert err.count("\n") == 1, f"{case}: not one line: {err!r}"
    assert err.endswith("\n")
    assert out == "", f"{case}: printed {out[:200]!r}"
    for fragment in fragments:
        assert fragment in err, f"{case}: {fragment!r} not in {err!r}"
    assert snapshot(REPO / "models", REPO / "logs", folder) == before, f"{case} changed files"


NUMBERS = ["0", "-0.0", "1e308", "-1e308", "nan", "inf", "1e-320", "0.3", "-1", "1e9", ""]


@settings(
    max_examples=80, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(
    option=st.sampled_from(["--plane", "--voxel", "--orientation"]),
    parts=st.lists(st.sampled_from(NUMBERS), min_size=1, max_size=7),
    prefix=st.sampled_from(["", "x=", "z=", "q="]),
)
def test_fuzzed_numbers_answer_or_refuse_in_one_line(
    capsys: pytest.CaptureFixture[str], option: str, parts: list[str], prefix: str
) -> None:
    text = prefix + ",".join(parts)
    got = main(["workspace", "planar_3r", "--samples", "2000", option, text, "--json"])
    out, err = capsys.readouterr()
    assert got in (0, 2), (option, text, got, err)
    assert "Traceback" not in err
    if got == 2:
        assert err.count("\n") == 1
        assert err.startswith("kinsim")
        assert out == ""
    else:
        assert err == ""
        assert json.loads(out)["robot"] == "planar_3r"
