"""kinsim's processes end without the interpreter's teardown, after every exit handler.

The marker of a teardown: an object held by a module, whose ``__del__`` writes a file
when the interpreter frees that module's names at its exit (``kinsim.jobs.quick_exit``
ends the process before). Each case is checked against the same process without the
quick exit, which does write it: the check can fail.
"""

from __future__ import annotations

import atexit
import json
import multiprocessing as mp
import subprocess
import sys
from pathlib import Path

import pytest

from kinsim.jobs.pool import WorkerPool

SCRIPT = """
import atexit, sys
from pathlib import Path
from kinsim.jobs.quick_exit import exit_status, leave_quickly
folder = Path(sys.argv[1])
if sys.argv[2] == "quick":
    leave_quickly()

class Marker:
    def __del__(self):
        (folder / "teardown").write_text("freed")

marker = Marker()
atexit.register(lambda: (folder / "handler").write_text("ran"))
sys.stdout.write("the last words, no newline")  # left in the buffer
if sys.argv[3] == "raise":
    raise RuntimeError("uncaught")
exit_status(3)
sys.exit(3)
"""


def _run(tmp_path: Path, mode: str, end: str) -> subprocess.CompletedProcess[str]:
    folder = tmp_path / f"{mode}-{end}"
    folder.mkdir()
    return subprocess.run(
        [sys.executable, "-c", SCRIPT, str(folder), mode, end],
        capture_output=True,
        text=True,
        timeout=60,
    )


def test_a_process_ends_after_its_exit_handlers_without_the_teardown(tmp_path: Path) -> None:
    quick = _run(tmp_path, "quick", "status")
    assert quick.returncode == 3
    assert quick.stdout == "the last words, no newline"  # flushed
    assert quick.stderr == ""
    assert (tmp_path / "quick-status" / "handler").read_text() == "ran"
    assert not (tmp_path / "quick-status" / "teardown").exists()
    # The same process the interpreter's way: the teardown frees the marker.
    slow = _run(tmp_path, "slow", "status")
    assert slow.returncode == 3
    assert slow.stdout == "the last words, no newline"
    assert (tmp_path / "slow-status" / "handler").read_text() == "ran"
    assert (tmp_path / "slow-status" / "teardown").read_text() == "freed"


def test_an_uncaught_exception_ends_the_interpreters_way(tmp_path: Path) -> None:
    """No status was given: the traceback, exit 1 and the whole teardown, as ever."""
    proc = _run(tmp_path, "quick", "raise")
    assert proc.returncode == 1
    assert proc.stderr.strip().endswith("RuntimeError: uncaught")
    assert proc.stdout == "the last words, no newline"
    assert (tmp_path / "quick-raise" / "handler").read_text() == "ran"
    assert (tmp_path / "quick-raise" / "teardown").read_text() == "freed"


class _Marker:
    def __init__(self, path: Path) -> None:
        self.path = path

    def __del__(self) -> None:
        self.path.write_text("freed")


_HELD: list[_Marker] = []


def _leave_marks(folder: str) -> int:
    """In a worker: a marker its teardown would free, an exit handler registered late."""
    where = Path(folder)
    _HELD.append(_Marker(where / "teardown"))
    atexit.register(lambda: (where / "handler").write_text("ran"))
    return mp.current_process().pid or 0


def test_a_pool_worker_ends_after_its_exit_handlers_without_the_teardown(
    tmp_path: Path,
) -> None:
    """A worker of kinsim's pool (``kinsim run -j``, sweeps) ends with status 0 once its
    pool shuts it down, its exit handlers run, its teardown skipped: the parent's shutdown
    no longer waits ~0.2 s for each worker."""
    pool = WorkerPool(1)
    try:
        pid = pool.executor.submit(_leave_marks, str(tmp_path)).result(timeout=120)
        (worker,) = [p for p in mp.active_children() if p.pid == pid]
    finally:
        pool.executor.shutdown()
    worker.join(10)
    assert worker.exitcode == 0
    assert (tmp_path / "handler").read_text() == "ran"
    assert not (tmp_path / "teardown").exists()


@pytest.mark.parametrize("argv", [["--version"], ["fk", "puma560", "--q", "0,0,0,0,0,0"]])
def test_the_program_prints_everything_and_exits_0(argv: list[str]) -> None:
    proc = subprocess.run(
        [sys.executable, "-m", "kinsim", *argv], capture_output=True, text=True, timeout=120
    )
    assert proc.returncode == 0, proc.stderr
    assert proc.stderr == ""
    assert proc.stdout.endswith("\n")
    assert len(proc.stdout) > 5


PROGRAM = """
import sys
from kinsim.cli import main, program

class Marker:  # holds what its __del__ needs: the teardown may have freed the rest
    def __init__(self, path, write):
        self.path, self.write = path, write

    def __del__(self):
        with self.write(self.path, "w") as f:
            f.write("freed")

marker = Marker(sys.argv[1], open)
entry = program if sys.argv[2] == "program" else main
sys.argv = ["kinsim", "fk", "puma560", "--q", "0,0,0,0,0,0"]
raise SystemExit(entry())
"""


def test_the_kinsim_program_skips_the_teardown_that_main_alone_leaves(tmp_path: Path) -> None:
    """``kinsim`` (the console script) and ``python -m kinsim`` are :func:`program`; the
    in-process :func:`main` (tests, embedding) leaves the interpreter's exit alone."""
    for entry, freed in (("program", False), ("main", True)):
        marker = tmp_path / entry
        proc = subprocess.run(
            [sys.executable, "-c", PROGRAM, str(marker), entry],
            capture_output=True,
            text=True,
            timeout=120,
        )
        assert proc.returncode == 0, proc.stderr
        assert proc.stdout.startswith("puma560: q = ")
        assert marker.exists() == freed, entry


@pytest.mark.slow
def test_recordings_written_before_a_quick_exit_are_whole(tmp_path: Path) -> None:
    """``kinsim run -j 2`` as a user runs it: the parent's recording and its worker's are
    finished and readable (a quick exit after a file half-flushed would cut it short), and
    say what the table said."""
    from kinsim.recording.read import read_recording

    root = Path(__file__).resolve().parents[2] / "scenarios"
    names = ("puma_circle_too_fast", "stanford_line")
    proc = subprocess.run(
        [sys.executable, "-m", "kinsim", "run", "-j", "2", "--json", "--logs", str(tmp_path)]
        + [str(root / f"{n}.toml") for n in names],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert proc.returncode == 0, proc.stderr[-2000:]
    table = {r["scenario"]: r for r in json.loads(proc.stdout)["results"]}
    for name in names:
        rec = read_recording(tmp_path / f"{name}.rrd")
        assert table[name]["ok"]  # as the scenario expects
        assert rec.summary["verdict"] == table[name]["verdict"]
        assert len(rec.series) > 5
