"""The hostile corpus of jobs and files (:mod:`corpus_jobs`), case by case, in this
process: one stderr line with the fragments, the documented exit status, no traceback, no
temporary left, no earlier file changed. Then what needs a fault of its own: a full disk
during ``import`` and during a sweep, and a sweep file fuzzed by hypothesis."""

from __future__ import annotations

import csv
import errno
import fcntl
import hashlib
import io
import json
import os
import socket
from collections import Counter
from collections.abc import Iterator
from pathlib import Path

import pytest
from corpus_jobs import JOINT_SCENARIO, SWEEP, cases, urdf, write_files
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from kinsim.cli import main
from kinsim.jobs.sweep import columns
from kinsim.jobs.sweep_file import load_sweep
from kinsim.model import bounds

REPO = Path(__file__).resolve().parents[2]
CASES = cases()


def snapshot(folder: Path) -> dict[str, str]:
    """Every file under ``folder`` and a hash of its bytes."""
    return {
        str(p): hashlib.sha256(p.read_bytes()).hexdigest()
        for p in sorted(folder.rglob("*"))
        if p.is_file()
    }


@pytest.fixture(scope="module")
def files(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Path]:
    folder = tmp_path_factory.mktemp("hostile_jobs")
    write_files(folder)
    # Another sweep holds this folder (a lock on the folder itself, as a sweep takes it).
    fd = os.open(folder / "sweeps" / "locked", os.O_RDONLY)
    fcntl.flock(fd, fcntl.LOCK_EX)
    yield folder
    os.close(fd)


def test_corpus_size_and_classes() -> None:
    counts = Counter(c[0] for c in CASES)
    assert len(CASES) >= 100, counts
    assert {"import", "export", "sweep --out", "sweep --ray", "run --ik"} <= set(counts)
    assert len({c[1] for c in CASES}) == len(CASES), "case ids are unique"


@pytest.mark.parametrize(
    ("cls", "case", "argv", "code", "fragments"), CASES, ids=[c[1] for c in CASES]
)
def test_hostile_job_gets_one_line(
    capsys: pytest.CaptureFixture[str],
    files: Path,
    cls: str,
    case: str,
    argv: tuple[str, ...],
    code: int,
    fragments: tuple[str, ...],
) -> None:
    args = [a.replace("{d}", str(files)) for a in argv]
    before = snapshot(files)
    got = main(args)
    out, err = capsys.readouterr()
    assert got == code, f"{cls} {case}: exit {got}, stderr {err!r}, stdout {out[:300]!r}"
    assert "Traceback" not in err + out
    assert err.endswith("\n"), f"{case}: not one line: {err!r}"
    assert err.count("\n") == 1, f"{case}: not one line: {err!r}"
    assert out == "", f"{case}: printed {out[:200]!r}"
    for fragment in fragments:
        assert fragment in err, f"{case}: {fragment!r} not in {err!r}"
    after = snapshot(files)
    changed = [p for p, h in before.items() if after.get(p) != h]
    assert not changed, f"{case} changed or removed {changed}"
    temps = [p for p in after if p.endswith(".tmp")]
    assert not temps, f"{case} left {temps}"
    assert not (files / "models").exists() or not any((files / "models").iterdir())
    assert not any(files.glob("newdir*"))
    assert not (files / "a").exists()


def test_the_docs_state_the_bound_on_links() -> None:
    readme = (REPO / "docs" / "file-formats.md").read_text()  # the bounds table
    row = next(line for line in readme.splitlines() if "`MAX_DESCRIPTION_LINKS`" in line)
    assert f"at most {bounds.MAX_DESCRIPTION_LINKS} links" in row


def test_a_full_disk_during_import_keeps_the_old_model_and_leaves_no_temporary(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    src = tmp_path / "rt.urdf"
    src.write_text(urdf())
    models = tmp_path / "models"
    assert main(["import", str(src), "--models", str(models), "--name", "rt"]) == 0
    before = snapshot(models)
    calls = []
    real = os.fsync

    def full(fd: int) -> None:
        calls.append(fd)
        if len(calls) == 2:  # the second of the three files
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        real(fd)

    monkeypatch.setattr(os, "fsync", full)
    capsys.readouterr()
    code = main(["import", str(src), "--models", str(models), "--name", "rt", "--force"])
    _out, err = capsys.readouterr()
    assert code == 2, err
    assert err.count("\n") == 1, err
    assert "No space left" in err
    assert snapshot(models) == before, "rt.toml or its MJCF changed"
    assert not [p for p in models.rglob("*") if p.name.endswith(".tmp")]


def test_a_full_disk_during_a_new_import_leaves_no_folder(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    src = tmp_path / "rt.urdf"
    src.write_text(urdf())

    def full(_fd: int) -> None:
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr(os, "fsync", full)
    code = main(["import", str(src), "--models", str(tmp_path / "models"), "--name", "rt"])
    _out, err = capsys.readouterr()
    assert code == 2, err
    assert err.count("\n") == 1, err
    assert "--models" in err
    assert not (tmp_path / "models" / "rt").exists()


def test_a_full_disk_during_a_sweep_is_one_line(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    write_files(tmp_path)
    real = os.write

    def full(fd: int, data: bytes) -> int:
        if b"variant," in data[:10]:  # the table's head: the disk is full from here on
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        return real(fd, data)

    monkeypatch.setattr(os, "write", full)
    code = main(["sweep", str(tmp_path / "w_tiny.toml"), "--out", str(tmp_path / "full")])
    _out, err = capsys.readouterr()
    assert code == 2, err
    assert err.count("\n") == 1, err
    assert "No space left" in err
    assert not [p for p in (tmp_path / "full").iterdir() if p.name.endswith(".tmp")]


FIELDS = ("variant", "verdict", "ok", "steps", "max_tracking", "reasons", "path.duration")
CELLS = st.sampled_from(["0", "1", "x", "", "nan", "True", "1e999", '"', "-1", "\x00", "é"])


@settings(
    max_examples=25,
    deadline=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture],
)
@given(
    head=st.sampled_from(["real", "garbage"]),
    body=st.binary(max_size=300),
    rows=st.lists(st.lists(CELLS, max_size=16), max_size=4),
)
def test_a_fuzzed_sweep_table_is_refused_in_one_line(
    tmp_path_factory: pytest.TempPathFactory,
    capsys: pytest.CaptureFixture[str],
    head: str,
    body: bytes,
    rows: list[list[str]],
) -> None:
    """A table with garbage anywhere in it (fuzzed rows and bytes, then a row no sweep
    writes) is refused in one line naming it: never a traceback, never resumed from."""
    folder = tmp_path_factory.mktemp("fuzz")
    (folder / "j_joint.toml").write_text(JOINT_SCENARIO)
    (folder / "w_tiny.toml").write_text(SWEEP)
    sweep = load_sweep(folder / "w_tiny.toml")
    cols = columns(sweep)
    out = folder / "out"
    out.mkdir()
    buf = io.StringIO()
    csv.writer(buf, lineterminator="\n").writerows([cols if head == "real" else FIELDS, *rows])
    table = buf.getvalue().encode() + body + b"\nx\n"
    (out / "variants.csv").write_bytes(table)
    manifest = {"sweep": sweep.name, "digest": sweep.digest(), "variants": 2}
    (out / "manifest.json").write_text(json.dumps(manifest, indent=2) + "\n")
    code = main(["sweep", str(folder / "w_tiny.toml"), "--out", str(out)])
    _o, err = capsys.readouterr()
    assert code == 2, err
    assert "Traceback" not in err
    assert err.count("\n") == 1, err
    assert "variants.csv" in err or "another sweep" in err, err


def _recording(path: Path, entity: str, text: str) -> None:
    import rerun as rr

    rec = rr.RecordingStream("kinsim", recording_id="hostile")
    rec.save(path)
    rec.log(entity, rr.TextDocument(text, media_type="text/plain"), static=True)
    rec.flush()
    rec.disconnect()


@pytest.mark.parametrize(
    ("entity", "text", "code", "words"),
    [
        ("meta/run", "not json", 2, "meta/run: not the JSON kinsim writes"),
        ("meta/run", "[1, 2]", 2, "meta/run: expected the fields"),
        ("meta/run", '{"scenario": "x"}', 2, "meta/run: expected the fields"),
        ("meta/run", "", 2, "meta/run"),
        ("meta/workspace", "{not json", 2, "meta/workspace: not the JSON"),
        ("meta/other", "{}", 2, "not a kinsim recording"),
        ("meta/sweep", '{"sweep": "s", "variants": 2}', 0, ""),
        ("meta/workspace", '{"robot": "puma560"}', 0, ""),
    ],
)
def test_view_of_a_recording_by_its_meta_document(
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
    entity: str,
    text: str,
    code: int,
    words: str,
) -> None:
    """A run recording whose meta/run is not kinsim's JSON is one line; the workspace and
    sweep recordings kinsim writes open (their summary here)."""
    path = tmp_path / "r.rrd"
    _recording(path, entity, text)
    got = main(["view", str(path), "--summary"])
    out, err = capsys.readouterr()
    assert got == code, err
    assert "Traceback" not in err
    if code:
        assert err.count("\n") == 1, err
        assert words in err
    else:
        assert out.startswith(f"kinsim {entity.split('/')[1]} recording: {path}")


def test_a_full_disk_during_a_workspace_recording_is_one_line(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    # Rerun's own file sink hung on a disk too full for its first bytes; kinsim now
    # writes the encoded recording itself: the disk is full from its first byte on.
    real = os.write

    def full(fd: int, data: bytes) -> int:
        if bytes(data[:4]) == b"RRF2":  # an .rrd file's magic
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        return real(fd, data)

    old = tmp_path / "w.rrd"
    old.write_bytes(b"the previous map")
    monkeypatch.setattr(os, "write", full)
    argv = ["workspace", "planar_3r", "--samples", "2000", "--rrd", str(old)]
    code = main(argv)
    _out, err = capsys.readouterr()
    assert code == 2, err
    assert err.count("\n") == 1, err
    assert str(old) in err
    assert "No space left" in err
    assert old.read_bytes() == b"the previous map"
    assert [p.name for p in tmp_path.iterdir()] == ["w.rrd"], "a temporary was left"


@pytest.fixture
def not_a_viewer() -> Iterator[int]:
    """A port a program that is not a Rerun viewer listens on (it accepts, never answers)."""
    with socket.socket() as server:
        server.bind(("127.0.0.1", 0))
        server.listen(8)
        yield server.getsockname()[1]


@pytest.mark.slow
def test_run_spawn_to_a_port_another_program_holds_is_one_line(
    tmp_path: Path, not_a_viewer: int, capsys: pytest.CaptureFixture[str]
) -> None:
    logs = tmp_path / "logs"
    scenario = str(REPO / "scenarios" / "planar3r_elbow_up.toml")
    args = ["run", scenario, "--spawn", "--viewer-port", str(not_a_viewer), "--logs", str(logs)]
    code = main(args)
    out, err = capsys.readouterr()
    assert code == 2, (out, err)
    assert err.count("\n") == 1, err
    assert f"--viewer-port {not_a_viewer}" in err
    assert "not a Rerun viewer" in err
    assert out == ""
    assert not logs.exists() or not any(logs.iterdir())
