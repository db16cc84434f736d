"""Faults a run must survive: signals, a full disk, a killed process's leftovers, a
simulation that diverges. Each ends in one line on stderr and loses no earlier recording."""

from __future__ import annotations

import os
import resource
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from circle_scenario import puma_circle

from kinsim.cli import main
from kinsim.errors import SimulationError
from kinsim.physics.rollout import Stepper
from kinsim.recording.entities import TEMP_SUFFIX
from kinsim.recording.files import sweep_stale
from kinsim.recording.read import read_recording

REPO = Path(__file__).resolve().parents[2]
LONG = puma_circle(3000.0, 0.1, name="long_circle", turns=300)
"""Long enough to be mid-run seconds after its start (~25 s of stepping on 2 cores: a
200 s circle now ended within the 4 s the test used to wait)."""


def _kinsim(*args: str, **kwargs: object) -> subprocess.Popen[str]:
    return subprocess.Popen(
        [sys.executable, "-m", "kinsim", *args],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        cwd=REPO,
        **kwargs,  # type: ignore[call-overload]
    )


def _earlier(logs: Path, name: str) -> bytes:
    """An earlier complete recording of ``name`` in ``logs``: its bytes."""
    assert main(["run", str(REPO / "scenarios" / "puma_circle.toml"), "--logs", str(logs)]) == 0
    (logs / "puma_circle.rrd").rename(logs / f"{name}.rrd")
    return (logs / f"{name}.rrd").read_bytes()


@pytest.mark.slow
@pytest.mark.parametrize(
    ("sig", "code", "line"),
    [(signal.SIGTERM, 143, "kinsim: terminated\n"), (signal.SIGINT, 130, "kinsim: interrupted\n")],
)
def test_a_signal_mid_run_is_one_line_and_loses_nothing(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], sig: int, code: int, line: str
) -> None:
    logs = tmp_path / "logs"
    before = _earlier(logs, "long_circle")
    capsys.readouterr()
    scenario = tmp_path / "long_circle.toml"
    scenario.write_text(LONG)
    proc = _kinsim("run", str(scenario), "--logs", str(logs))
    # Past the imports and the preflight: its recording begun, physics running.
    deadline = time.monotonic() + 60.0
    while not any(logs.glob(f".*{TEMP_SUFFIX}")) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert any(logs.glob(f".*{TEMP_SUFFIX}")), "no run began"
    time.sleep(1.0)
    assert proc.poll() is None, "the run ended before the signal"
    proc.send_signal(sig)
    out, err = proc.communicate(timeout=60)
    assert proc.returncode == code, err
    assert err == line
    assert "Traceback" not in out
    assert sorted(p.name for p in logs.iterdir()) == ["long_circle.rrd"]
    assert (logs / "long_circle.rrd").read_bytes() == before


SWALLOWED = """
import ctypes, os, signal, sys, time
from kinsim.cli import Terminated, signals_handled

# Python code run as a C callback, like llvmlite's cache notifier (whose file is in
# llvmlite: kinsim defers a signal there) or some other library's (the callback swallows
# the signal's exception). Deferred, the callback runs to its end: it stores its object.
SOURCE = '''
def callback() -> None:
    os.kill(os.getpid(), signal.{sig})
    for _ in range(100_000):  # the handler runs in here
        pass
    print("stored")
'''
scope = dict(os=os, signal=signal)
exec(compile(SOURCE, {file!r}, "exec"), scope)
callback = ctypes.CFUNCTYPE(None)(scope["callback"])

try:
    with signals_handled():
        callback()
        deadline = time.monotonic() + 10.0
        while time.monotonic() < deadline:  # ordinary code after the callback
            time.sleep(0.001)
        print("ran to the end")
except Terminated:
    print("terminated")
except KeyboardInterrupt:
    print("interrupted")
"""


@pytest.mark.slow
@pytest.mark.parametrize(("sig", "word"), [("SIGTERM", "terminated"), ("SIGINT", "interrupted")])
@pytest.mark.parametrize(
    ("file", "stored"),
    [("/site-packages/llvmlite/binding/cache.py", "stored\n"), ("/elsewhere/callback.py", "")],
)
def test_a_signal_inside_a_c_callback_still_stops_the_command_quietly(
    tmp_path: Path, sig: str, word: str, file: str, stored: str
) -> None:
    # A first run on a cold numba cache spends seconds inside llvmlite's ctypes callbacks:
    # a SIGTERM landing there was printed as a traceback and lost (the run went on, exit
    # 0), or numba failed on the object code the callback never stored (exit 1).
    script = tmp_path / "swallowed.py"
    script.write_text(SWALLOWED.format(sig=sig, file=file))
    done = subprocess.run(
        [sys.executable, str(script)], capture_output=True, text=True, cwd=REPO, timeout=60
    )
    assert done.stdout == f"{stored}{word}\n", done.stderr
    assert done.stderr == ""


@pytest.mark.slow
def test_a_full_disk_is_one_line_and_keeps_the_old_recording(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    logs = tmp_path / "logs"
    before = _earlier(logs, "puma_circle")
    capsys.readouterr()

    def small_files() -> None:  # a file-size limit: what a full disk looks like to a writer
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
        resource.setrlimit(resource.RLIMIT_FSIZE, (100_000, 100_000))

    proc = _kinsim(
        "run",
        str(REPO / "scenarios" / "puma_circle.toml"),
        "--logs",
        str(logs),
        preexec_fn=small_files,
    )
    out, err = proc.communicate(timeout=120)
    assert proc.returncode == 2, err
    assert err.count("\n") == 1
    assert "puma_circle.rrd: cannot write the recording" in err
    assert "Traceback" not in err + out
    assert sorted(p.name for p in logs.iterdir()) == ["puma_circle.rrd"]
    assert (logs / "puma_circle.rrd").read_bytes() == before


def test_a_killed_runs_temporary_file_is_swept_by_the_next_run(tmp_path: Path) -> None:
    logs = tmp_path / "logs"
    logs.mkdir()
    # A process id that is certainly gone: a child that has exited and been reaped.
    dead = subprocess.run(
        [sys.executable, "-c", "import os; print(os.getpid())"],
        capture_output=True,
        text=True,
        check=True,
    )
    stale = logs / f".puma_circle.rrd.{int(dead.stdout)}.0123abcd{TEMP_SUFFIX}"
    stale.write_bytes(b"x" * 1000)
    live = logs / f".other.rrd.{os.getpid()}.4567ef{TEMP_SUFFIX}"
    live.write_bytes(b"y")
    stranger = logs / ".notes.tmp"
    stranger.write_bytes(b"z")
    assert main(["run", str(REPO / "scenarios" / "puma_circle.toml"), "--logs", str(logs)]) == 0
    names = sorted(p.name for p in logs.iterdir())
    assert stale.name not in names
    assert live.name in names  # a running process's file is left alone
    assert stranger.name in names  # so is anything that is not kinsim's
    assert sweep_stale(logs) == []
    assert read_recording(logs / "puma_circle.rrd").scenario == "puma_circle"


def test_a_diverging_simulation_fails_the_run_in_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    logs = tmp_path / "logs"
    before = _earlier(logs, "puma_circle")
    capsys.readouterr()

    def diverge(self: Stepper, *args: object, **kwargs: object) -> None:
        raise SimulationError("diverged", 1.234, "joint2", "mjWARN_BADQACC")

    monkeypatch.setattr(Stepper, "advance", diverge)
    scenario = REPO / "scenarios" / "puma_circle.toml"
    assert main(["run", str(scenario), "--logs", str(logs)]) == 1
    out, err = capsys.readouterr()
    assert err == ""
    reason = [line for line in out.splitlines() if "diverged" in line]
    assert len(reason) == 1
    assert str(scenario) in reason[0]
    assert "t = 1.234 s" in reason[0]
    assert "joint2" in reason[0]
    assert "sim.timestep" in reason[0]
    assert (logs / "puma_circle.rrd").read_bytes() == before
