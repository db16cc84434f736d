"""The hostile corpus of jobs and files (issue 25): imports that would write a wrong model
or hang, exports that would write the wrong file, sweeps whose folder is not theirs, Ray
addresses that do not answer, ``--ik`` where it would be ignored, workspace outputs that
name a folder.

Each case is ``(class, id, argv, exit code, fragments)`` as in :mod:`corpus`: ``{d}`` is
the folder :func:`write_files` fills. Every case must end in one stderr line holding the
fragments, with the exit status given, no traceback, no temporary left and no earlier
file changed.
"""

from __future__ import annotations

import csv
import io
import json
import os
from pathlib import Path

from kinsim.jobs.sweep import METRICS

Case = tuple[str, str, tuple[str, ...], int, tuple[str, ...]]

JOINT_SCENARIO = """robot = "puma560"
angle_unit = "deg"
length_unit = "m"
[path]
kind = "joint"
duration = 0.5
waypoints = [[0, 0, 0, 0, 0, 0], [10, 10, 10, 10, 10, 10]]
"""
SWEEP = """scenario = "j_joint.toml"
angle_unit = "deg"
length_unit = "m"
mode = "grid"
[[parameters]]
field = "path.duration"
values = [0.5, 0.6]
"""
SOLVER = "def ik(robot, target, q_ref):\n    return q_ref\n"


def urdf(
    lower: str = "-1", upper: str = "1", joints: int = 2, bad: int = 0, kind: str = "revolute"
) -> str:
    """A chain URDF; joint ``bad`` (0-based) gets ``lower``/``upper``, the others -1..1."""
    parts = ['<robot name="chain"><link name="l0"/>']
    for i in range(joints):
        lo, hi = (lower, upper) if i == bad else ("-1", "1")
        parts.append(
            f'<link name="l{i + 1}"/><joint name="j{i + 1}" type="{kind}">'
            f'<parent link="l{i}"/><child link="l{i + 1}"/><origin xyz="0 0 0.1"/>'
            f'<axis xyz="0 1 0"/><limit lower="{lo}" upper="{hi}" effort="1" velocity="1"/>'
            "</joint>"
        )
    return "".join(parts) + "</robot>"


def long_urdf(links: int) -> str:
    """A URDF of ``links`` links (fixed joints: cheap to write, costly to compile)."""
    parts = ['<robot name="long"><link name="l0"/>']
    for i in range(links - 1):
        parts.append(
            f'<link name="l{i + 1}"/><joint name="j{i + 1}" type="fixed">'
            f'<parent link="l{i}"/><child link="l{i + 1}"/></joint>'
        )
    return "".join(parts) + "</robot>"


def long_mjcf(bodies: int) -> str:
    """An MJCF of ``bodies`` nested bodies."""
    opened = "".join(
        f'<body name="b{i}" pos="0 0 0.01"><joint type="hinge"/>' for i in range(bodies)
    )
    return f"<mujoco><worldbody>{opened}{'</body>' * bodies}</worldbody></mujoco>"


LIMITS = {
    # id: (lower, upper, what the line says)
    "nan-lower": ("nan", "1", "lower='nan'"),
    "nan-upper": ("-1", "nan", "upper='nan'"),
    "NaN-lower": ("NaN", "1", "lower='NaN'"),
    "inf-upper": ("-1", "inf", "upper='inf'"),
    "minus-inf-lower": ("-inf", "1", "lower='-inf'"),
    "word-lower": ("low", "1", "'lower'"),
    "empty-upper": ("-1", "", "upper=''"),
    "inverted": ("1", "-1", "lower is above upper"),
    "inverted-small": ("0.5", "0.4", "lower is above upper"),
    "inverted-big": ("3", "-3", "lower is above upper"),
}


def _imports() -> list[Case]:
    out: list[Case] = []
    for tag, (_lo, _hi, words) in LIMITS.items():
        for kind in ("revolute", "prismatic"):
            for bad in (0, 1):
                name = f"u_{tag}_{kind}_{bad}.urdf"
                argv = ("import", "{d}/" + name, "--models", "{d}/models")
                # MuJoCo refuses a word itself, naming the attribute, not the joint.
                frags = (name, words) if tag == "word-lower" else (name, f"j{bad + 1}", words)
                out.append(("import", f"import-{tag}-{kind}-{bad}", argv, 2, frags))
    for links in (513, 600, 3000, 100_000):
        name = f"u_long_{links}.urdf"
        argv = ("import", "{d}/" + name, "--models", "{d}/models")
        out.append(("import", f"import-links-{links}", argv, 2, (name, "at most 512 links")))
    for bodies in (513, 1000, 3000):
        name = f"m_long_{bodies}.xml"
        argv = ("import", "{d}/" + name, "--models", "{d}/models")
        out.append(
            ("import", f"import-bodies-{bodies}", argv, 2, (name, "at most 512 links or bodies"))
        )
    return out


NOT_URDF = {
    "notes.txt": b"my notes\n",
    "model.toml": b'name = "x"\n',
    "data.json": b"{}\n",
    "empty.urdf": b"",
    "binary.bin": bytes(range(256)),
    "script.py": b"print('hi')\n",
    "image.png": b"\x89PNG\r\n\x1a\n",
    "scenario.xml": b"<mujoco/>\n",
}


def _exports() -> list[Case]:
    out: list[Case] = []
    for tag, target in (
        ("slash", "newdir/"),
        ("slash-nested", "a/b/"),
        ("slash-dot", "./fresh/"),
        ("slash-double", "twice//"),
    ):
        argv = ("export", "puma560", "--urdf", "-o", "{d}/" + target)
        out.append(("export", f"export-{tag}", argv, 2, ("--output", "is not a folder")))
    for name in NOT_URDF:
        argv = ("export", "puma560", "--urdf", "-o", "{d}/keep/" + name)
        out.append(("export", f"export-overwrite-{name}", argv, 2, (name, "--force")))
    for tag, target in (
        ("proc", "/proc/kinsim.urdf"),
        ("proc-self", "/proc/self/kinsim.urdf"),
        ("sys", "/sys/kinsim.urdf"),
        ("proc-folder", "/proc/"),
    ):
        argv = ("export", "puma560", "--urdf", "-o", target)
        out.append(("export", f"export-{tag}", argv, 2, ("--output",)))
    return out


FIGURE_COLUMNS = tuple(c for c in METRICS if c not in ("verdict", "reasons"))


def _sweeps() -> list[Case]:
    out: list[Case] = []
    sw = "{d}/w_tiny.toml"
    for tag, folder in (
        ("proc", "/proc/kinsim"),
        ("proc-self", "/proc/self"),
        ("proc-fd", "/proc/self/fd"),
        ("sys", "/sys/kinsim"),
        ("dev-null", "/dev/null"),
        ("a-file", "{d}/w_tiny.toml"),
        ("under-a-file", "{d}/w_tiny.toml/out"),
    ):
        out.append(
            ("sweep --out", f"sweep-out-{tag}", ("sweep", sw, "--out", folder), 2, ("--out",))
        )
    for tag, words in (
        ("journal-folder", "got a folder"),
        ("manifest-folder", "manifest.json"),
        ("parquet-folder", "variants.parquet"),
        ("summary-folder", "summary.json"),
        ("recording-folder", "sweep.rrd"),
        ("bad-variant", "line 2"),
        ("negative-variant", "line 2"),
        ("far-variant", "line 3"),
        ("short-row", "line 2"),
        ("long-row", "line 3"),
        ("non-utf8", "not UTF-8"),
        ("non-utf8-head", "not UTF-8"),
        ("nul-byte", "line"),
        ("other-columns", "columns differ"),
        ("locked", "another kinsim sweep"),
    ):
        argv = ("sweep", sw, "--out", "{d}/sweeps/" + tag)
        out.append(("sweep --out", f"sweep-{tag}", argv, 2, (words,)))
    for col in FIGURE_COLUMNS:
        argv = ("sweep", sw, "--out", "{d}/sweeps/figure-" + col)
        out.append(("sweep --out", f"sweep-figure-{col}", argv, 2, ("variants.csv", "line 2")))
    for tag, address, words in (
        ("refused", "127.0.0.1:1", "cannot connect to Ray"),
        ("refused-client", "ray://127.0.0.1:1", "cannot connect to Ray"),
        ("port-word", "127.0.0.1:port", "HOST:PORT"),
        ("port-huge", "127.0.0.1:99999999", "cannot connect to Ray"),
        ("no-host", "nonexistent.invalid:6379", "cannot connect to Ray"),
    ):
        ray_argv = ("sweep", sw, "--out", "{d}/sweeps/ray-" + tag, "--ray", address)
        out.append(("sweep --ray", f"sweep-ray-{tag}", ray_argv, 2, ("--ray", words)))
    return out


def _runs() -> list[Case]:
    out: list[Case] = []
    for tag, scenario in (("joint", "j_joint.toml"), ("joint-copy", "j_joint_b.toml")):
        argv = ("run", "{d}/" + scenario, "--no-record", "--ik", "{d}/j_solver.py:ik")
        out.append(("run --ik", f"run-ik-{tag}", argv, 2, (scenario, "--ik", "joint-space")))
    return out


def _workspace_outputs() -> list[Case]:
    """``kinsim workspace --png/--rrd`` naming a folder: refused before any work (a name
    ending in a separator became a file of that name)."""
    out: list[Case] = []
    for option, suffix in (("--png", ".png"), ("--rrd", ".rrd")):
        for tag, target, words in (
            ("new-slash", "{d}/newdir" + suffix + "/", "names a folder"),
            ("new-slashes", "{d}/newdir" + suffix + "//", "names a folder"),
            ("folder-suffix", "{d}/keep" + suffix, "got a folder"),
            ("folder-suffix-slash", "{d}/keep" + suffix + "/", "names a folder"),
            ("folder", "{d}/keep", "expected a " + suffix),
            ("folder-slash", "{d}/keep/", "names a folder"),
            ("dot", "{d}/.", "expected a " + suffix),
        ):
            argv = ("workspace", "planar_3r", "--samples", "2000", option, target)
            case = f"workspace{option[1:]}-{tag}"
            out.append((f"workspace {option}", case, argv, 2, (option, words)))
    return out


def cases() -> list[Case]:
    """Every case of this corpus."""
    return _imports() + _exports() + _sweeps() + _runs() + _workspace_outputs()


def _row(cols: list[str], index: int, **changes: str) -> list[str]:
    row = dict.fromkeys(cols, "0")
    row.update(variant=str(index), verdict="pass", ok="True", reasons="")
    row["path.duration"] = str([0.5, 0.6][index % 2])
    row.update(changes)
    return [row[c] for c in cols]


def _csv(rows: list[list[str]]) -> bytes:
    buf = io.StringIO()
    csv.writer(buf, lineterminator="\n").writerows(rows)
    return buf.getvalue().encode()


def write_files(folder: Path) -> None:
    """The files the cases name, under ``folder``."""
    from kinsim.jobs.sweep import columns
    from kinsim.jobs.sweep_file import load_sweep

    for tag, (lo, hi, _words) in LIMITS.items():
        for kind in ("revolute", "prismatic"):
            for bad in (0, 1):
                text = urdf(lo, hi, bad=bad, kind=kind)
                (folder / f"u_{tag}_{kind}_{bad}.urdf").write_text(text)
    for links in (513, 600, 3000, 100_000):
        (folder / f"u_long_{links}.urdf").write_text(long_urdf(links))
    for bodies in (513, 1000, 3000):
        (folder / f"m_long_{bodies}.xml").write_text(long_mjcf(bodies))
    (folder / "keep").mkdir()
    for suffix in (".png", ".rrd"):
        (folder / f"keep{suffix}").mkdir()
        (folder / f"keep{suffix}" / "inside").write_text("a file the map must not lose\n")
    for name, data in NOT_URDF.items():
        (folder / "keep" / name).write_bytes(data)
    (folder / "j_joint.toml").write_text(JOINT_SCENARIO)
    (folder / "j_joint_b.toml").write_text(JOINT_SCENARIO)
    (folder / "j_solver.py").write_text(SOLVER)
    (folder / "w_tiny.toml").write_text(SWEEP)
    sweep = load_sweep(folder / "w_tiny.toml")
    cols = columns(sweep)
    manifest = json.dumps({"sweep": sweep.name, "digest": sweep.digest(), "variants": 2}, indent=2)
    good = [_row(cols, 0), _row(cols, 1)]
    journals: dict[str, bytes] = {
        "parquet-folder": _csv([cols, *good]),
        "summary-folder": _csv([cols, *good]),
        "recording-folder": _csv([cols, *good]),
        "bad-variant": _csv([cols, _row(cols, 0, variant="x")]),
        "negative-variant": _csv([cols, _row(cols, 0, variant="-1")]),
        "far-variant": _csv([cols, good[0], _row(cols, 0, variant="99")]),
        "short-row": _csv([cols, good[0][:-2]]),
        "long-row": _csv([cols, good[0], [*good[1], "extra"]]),
        "non-utf8": _csv([cols, good[0]]) + b"\xff\xfe,1\n",
        "non-utf8-head": b"\xff" + _csv([cols]),
        "nul-byte": _csv([cols]) + b"0\x00,1\n",
        "other-columns": _csv([[*cols[:-1], "other"], good[0]]),
    }
    for col in FIGURE_COLUMNS:
        journals[f"figure-{col}"] = _csv([cols, _row(cols, 0, **{col: "bogus"})])
    sweeps = folder / "sweeps"
    for tag, data in journals.items():
        (sweeps / tag).mkdir(parents=True)
        (sweeps / tag / "variants.csv").write_bytes(data)
        (sweeps / tag / "manifest.json").write_text(manifest + "\n")
    for tag, name in (
        ("parquet-folder", "variants.parquet"),
        ("summary-folder", "summary.json"),
        ("recording-folder", "sweep.rrd"),
    ):
        (sweeps / tag / name).mkdir()
        (sweeps / tag / name / "inside").write_text("a file the sweep must not lose\n")
    (sweeps / "journal-folder" / "variants.csv").mkdir(parents=True)
    (sweeps / "journal-folder" / "manifest.json").write_text(manifest + "\n")
    (sweeps / "manifest-folder" / "manifest.json").mkdir(parents=True)
    (sweeps / "locked").mkdir()
    os.sync()
