"""The hostile corpus, case by case: one stderr line naming the file and the field, the
documented exit status, no traceback, and nothing changed under logs/ or models/.

The cases (:mod:`corpus`) run in this process through :func:`kinsim.cli.main`; signals and
a full disk, which need a process of their own, are in :mod:`test_faults`.
"""

from __future__ import annotations

import hashlib
from collections import Counter
from pathlib import Path

import pytest
from corpus import cases, write_files

from kinsim.cli import main

REPO = Path(__file__).resolve().parents[2]
CASES = cases()


def snapshot(*folders: Path) -> dict[str, str]:
    """Every file under ``folders`` and a hash of its bytes."""
    out = {}
    for folder in folders:
        for path in sorted(folder.rglob("*")):
            if path.is_file() and "__pycache__" not in path.parts:
                out[str(path)] = hashlib.sha256(path.read_bytes()).hexdigest()
    return out


@pytest.fixture(scope="module")
def files(tmp_path_factory: pytest.TempPathFactory) -> Path:
    folder = tmp_path_factory.mktemp("hostile")
    write_files(folder)
    return folder


@pytest.fixture(scope="module")
def logs(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A log folder that already holds a recording, which no bad input may touch."""
    folder = tmp_path_factory.mktemp("logs")
    (folder / "earlier.rrd").write_bytes(b"an earlier recording")
    return folder


def test_corpus_size_and_classes() -> None:
    counts = Counter(c[0] for c in CASES)
    assert len(CASES) >= 200, counts
    assert {"model file", "scenario file", "CLI argument", "special file", "build"} <= set(counts)
    assert {"import", "export", "grade", "run --ik"} <= set(counts)
    assert len({c[1] for c in CASES}) == len(CASES), "case ids are unique"


@pytest.mark.parametrize(
    ("cls", "case", "argv", "code", "fragments"), CASES, ids=[c[1] for c in CASES]
)
def test_hostile_input_gets_one_line(
    capsys: pytest.CaptureFixture[str],
    files: Path,
    logs: Path,
    cls: str,
    case: str,
    argv: tuple[str, ...],
    code: int,
    fragments: tuple[str, ...],
) -> None:
    args = [
        a.replace("{d}", str(files)).replace("{logs}", str(logs)).replace("{repo}", str(REPO))
        for a in argv
    ]
    before = snapshot(REPO / "models", REPO / "logs", logs)
    got = main(args)
    out, err = capsys.readouterr()
    assert got == code, f"{cls} {case}: exit {got}, stderr {err!r}, stdout {out[:300]!r}"
    assert "Traceback" not in err + out
    assert err.endswith("\n"), f"{case}: not one line: {err!r}"
    assert err.count("\n") == 1, f"{case}: not one line: {err!r}"
    assert out == "", f"{case}: printed {out[:200]!r}"
    for fragment in fragments:
        assert fragment in err, f"{case}: {fragment!r} not in {err!r}"
    assert err.isprintable() or err[:-1].isprintable(), f"{case}: unprintable {err!r}"
    assert snapshot(REPO / "models", REPO / "logs", logs) == before, f"{case} changed files"
