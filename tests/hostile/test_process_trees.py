"""Time limits end process trees, and no worker outlives its parent (issue 25).

Real processes throughout: a user's solver that starts ``sleep`` (plainly, with
``setsid``, and double-forked out of its session), a fork bomb, and ``kinsim grade``,
``kinsim run -j 2`` and ``kinsim sweep`` killed with SIGKILL. Survivors are found by
scanning ``/proc`` (each test tags its processes through the environment).
"""

from __future__ import annotations

import contextlib
import os
import shutil
import signal
import subprocess
import sys
import time
import uuid
from collections.abc import Callable
from pathlib import Path

import pytest
from circle_scenario import puma_circle

from kinsim.ik.user_solvers.process_tree import descendants

pytestmark = [
    pytest.mark.slow,  # subprocesses that import kinsim: seconds each
    pytest.mark.skipif(not sys.platform.startswith("linux"), reason="/proc and prctl"),
]

REPO = Path(__file__).resolve().parents[2]
SOLVER = """
import os, subprocess, time

def _sleep(n):
    tag = os.environ["KINSIM_TEST_TAG"]
    return ["bash", "-c", f'exec -a "sleep{n}-{tag}" sleep {n}']

def ik(robot, target, q_ref):
    subprocess.Popen(_sleep(300))
    subprocess.Popen(["setsid", *_sleep(301)])
    if os.fork() == 0:  # out of the session, its parent gone: an orphan
        os.setsid()
        if os.fork() == 0:
            os.execvp("bash", _sleep(302))
        os._exit(0)
    time.sleep(300)

def bomb(robot, target, q_ref):
    os.environ["KINSIM_BOMB"] = "1"
    while True:
        try:
            os.fork()
        except OSError:
            time.sleep(0.01)
"""


def _cmdline(pid: int) -> str:
    try:
        with open(f"/proc/{pid}/cmdline", "rb") as fh:
            return fh.read().replace(b"\0", b" ").decode(errors="replace")
    except OSError:
        return ""


def _alive(pid: int) -> bool:
    """Running (a zombie, or a pid gone, is not)."""
    try:
        with open(f"/proc/{pid}/stat", "rb") as fh:
            stat = fh.read()
    except OSError:
        return False
    return stat[stat.rfind(b")") + 2 :][:1] != b"Z"


def tagged(tag: str) -> list[int]:
    """Live processes whose command line or environment holds ``tag``."""
    out = []
    for name in os.listdir("/proc"):
        if not name.isdigit() or int(name) == os.getpid():
            continue
        pid = int(name)
        try:
            with open(f"/proc/{pid}/environ", "rb") as fh:
                env = fh.read()
        except OSError:
            env = b""
        if (tag in _cmdline(pid) or tag.encode() in env) and _alive(pid):
            out.append(pid)
    return out


def wait_for(test: Callable[[], bool], seconds: float) -> bool:
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        if test():
            return True
        time.sleep(0.1)
    return test()


@pytest.fixture(scope="module")
def solver(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("solver") / "spawner.py"
    path.write_text(SOLVER)
    return path


def _start(tag: str, *args: str, cwd: Path = REPO) -> subprocess.Popen[str]:
    env = dict(os.environ, KINSIM_TEST_TAG=tag, MUJOCO_GL="egl")
    return subprocess.Popen(
        [sys.executable, "-m", "kinsim", *args],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        cwd=cwd,
        env=env,
    )


def _sleeps(tag: str) -> list[int]:
    return [p for p in tagged(tag) if "sleep30" in _cmdline(p)]


def test_a_graded_solvers_children_end_with_its_time_limit(solver: Path) -> None:
    tag = f"kt{uuid.uuid4().hex[:10]}"
    proc = _start(tag, "grade", "ik", f"{solver}:ik", "--robot", "puma560", "--samples", "3")
    _out, err = proc.communicate(timeout=120)
    assert "Traceback" not in err, err
    time.sleep(0.3)
    assert _sleeps(tag) == [], "a sleep the solver started outlived its time limit"
    assert tagged(tag) == [], "a process of the grade outlived it"


def test_sigkill_of_grade_ends_its_sandbox_and_what_the_solver_started(solver: Path) -> None:
    tag = f"kt{uuid.uuid4().hex[:10]}"
    args = ("grade", "ik", f"{solver}:ik", "--robot", "puma560", "--timeout", "60")
    proc = _start(tag, *args)
    try:
        assert wait_for(lambda: len(_sleeps(tag)) == 3, 60), "the solver's sleeps never started"
        proc.kill()
        proc.wait()
        assert wait_for(lambda: tagged(tag) == [], 10), [_cmdline(p) for p in tagged(tag)]
    finally:
        proc.kill()
        proc.communicate()


def test_a_fork_bomb_is_bounded_and_ends_with_the_time_limit(solver: Path) -> None:
    tag = f"kt{uuid.uuid4().hex[:10]}"
    args = ("grade", "ik", f"{solver}:bomb", "--robot", "puma560", "--timeout", "0.5")
    proc = _start(tag, *args, "--samples", "2")
    out, err = proc.communicate(timeout=120)
    assert "Traceback" not in err, err
    assert proc.returncode == 1, (out, err)
    assert wait_for(lambda: tagged(tag) == [], 10), len(tagged(tag))


def _workers(pid: int) -> list[int]:
    """The worker processes under ``pid`` (multiprocessing's resource tracker is not one)."""
    return [
        p
        for p in descendants(pid)
        if "multiprocessing" in (line := _cmdline(p)) and "resource_tracker" not in line
    ]


def test_sigkill_of_run_j2_ends_its_workers_and_their_solvers(solver: Path, tmp_path: Path) -> None:
    tag = f"kt{uuid.uuid4().hex[:10]}"
    scenarios = [str(REPO / "scenarios" / f"{n}.toml") for n in ("puma_circle", "stanford_line")]
    proc = _start(
        tag, "run", "-j", "2", *scenarios, "--ik", f"{solver}:ik", "--logs", str(tmp_path)
    )
    try:
        assert wait_for(lambda: len(_sleeps(tag)) >= 3, 90), "the solver never ran"
        workers = _workers(proc.pid)
        assert workers
        proc.kill()
        proc.wait()
        assert wait_for(lambda: not any(_alive(w) for w in workers), 15), "a worker outlived run"
        assert wait_for(lambda: tagged(tag) == [], 10), [_cmdline(p) for p in tagged(tag)]
        assert not [p for p in tmp_path.iterdir() if p.suffix != ".rrd"], "a temporary was left"
    finally:
        proc.kill()
        proc.communicate()


def test_sigkill_of_a_sweep_ends_its_workers(long_sweep: Path, tmp_path: Path) -> None:
    tag = f"kt{uuid.uuid4().hex[:10]}"
    proc = _start(tag, "sweep", str(long_sweep), "-j", "2", "--out", str(tmp_path / "out"))
    try:
        assert wait_for(lambda: len(_workers(proc.pid)) >= 2, 60), "no workers started"
        workers = _workers(proc.pid)
        time.sleep(1.0)  # into their first variants
        proc.send_signal(signal.SIGKILL)
        proc.wait()
        assert wait_for(lambda: not any(_alive(w) for w in workers), 15), "a worker outlived sweep"
    finally:
        proc.kill()
        proc.communicate()


def _digests(folder: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir())}


LONG_RUNS = ("circle_here", "circle_there")
"""Scenarios of a run -j 2 that a signal interrupts: a 60 s circle each (60,001 steps,
seconds of recording), so that the signal lands while their recordings are being written;
the built-in short ones (~0.1 s each) could finish between the test's look and its signal,
and the finished recording was then rightly kept."""


@pytest.fixture(scope="module")
def long_runs(tmp_path_factory: pytest.TempPathFactory) -> list[str]:
    folder = tmp_path_factory.mktemp("long_runs")
    paths = []
    for name in LONG_RUNS:
        (folder / f"{name}.toml").write_text(puma_circle(60.0, 0.05))
        paths.append(str(folder / f"{name}.toml"))
    return paths


@pytest.fixture(scope="module")
def long_sweep(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A sweep of eight 120 s circles (~10 s on 2 workers): its workers are still running
    variants when a test signals them (the built-in sweep's ten 4 s circles, ~2.5 s in
    all, could finish first)."""
    folder = tmp_path_factory.mktemp("long_sweep")
    (folder / "base.toml").write_text(puma_circle(120.0, 0.05))
    (folder / "radii.toml").write_text(
        'scenario = "base.toml"\nangle_unit = "deg"\nlength_unit = "m"\nmode = "grid"\n'
        '[[parameters]]\nfield = "path.radius"\n'
        "values = [0.03, 0.04, 0.05, 0.06, 0.07, 0.08, 0.09, 0.1]\n"
    )
    return folder / "radii.toml"


@pytest.fixture(scope="module")
def old_logs(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """Recordings of an earlier run, which an interrupted one must leave as they were."""
    folder = tmp_path_factory.mktemp("old_logs")
    for name in LONG_RUNS:
        (folder / f"{name}.rrd").write_bytes(f"an earlier recording of {name}".encode())
    return folder


def _run_j2(logs: Path, scenarios: list[str]) -> subprocess.Popen[str]:
    return subprocess.Popen(
        [sys.executable, "-m", "kinsim", "run", "-j", "2", *scenarios, "--logs", str(logs)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        cwd=REPO,
        env=dict(os.environ, MUJOCO_GL="egl"),
        # Ctrl-C must reach it even where this test runs as a background job (SIG_IGN).
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )


def _assert_stopped(proc: subprocess.Popen[str], sig: int, logs: Path, old: Path) -> None:
    _out, err = proc.communicate(timeout=60)
    code, line = (143, "kinsim: terminated") if sig == signal.SIGTERM else (130, "interrupted")
    assert proc.returncode == code, err
    assert err.count("\n") == 1, err
    assert line in err, err
    assert _digests(logs) == _digests(old), "a recording changed, or a temporary was left"


# Start-up: importing numpy and the parser (held, then raised), importing MuJoCo in the
# preflight (an exception inside a C extension's initialisation was an ImportError), the
# pool's start.
@pytest.mark.parametrize(
    ("sig", "delay"),
    [(signal.SIGTERM, 0.3), (signal.SIGINT, 0.9), (signal.SIGTERM, 1.6)],
    ids=["term-0.3s", "int-0.9s", "term-1.6s"],
)
def test_a_signal_to_a_starting_run_j2_is_one_line_and_changes_no_recording(
    old_logs: Path, long_runs: list[str], tmp_path: Path, sig: int, delay: float
) -> None:
    logs = tmp_path / "logs"
    shutil.copytree(old_logs, logs)
    proc = _run_j2(logs, long_runs)
    time.sleep(delay)
    assert proc.poll() is None
    proc.send_signal(sig)
    _assert_stopped(proc, sig, logs, old_logs)


def test_sigterm_while_workers_write_leaves_no_temporary(
    old_logs: Path, long_runs: list[str], tmp_path: Path
) -> None:
    """The workers unwind and exit (back in the pool's loop, one waited forever on a queue
    lock that another, ended there, held: the parent hung in the pool's shutdown)."""
    logs = tmp_path / "logs"
    shutil.copytree(old_logs, logs)
    proc = _run_j2(logs, long_runs)
    try:
        assert wait_for(lambda: any(logs.glob(".*.kinsim-tmp")), 60), "no run began"
        workers = _workers(proc.pid)
        proc.send_signal(signal.SIGTERM)
        _assert_stopped(proc, signal.SIGTERM, logs, old_logs)
        assert wait_for(lambda: not any(_alive(w) for w in workers), 10), "a worker outlived run"
    finally:
        proc.kill()
        proc.communicate()


def _group(*args: str) -> subprocess.Popen[str]:
    """``kinsim ARGS`` leading its own process group, as a terminal's foreground job."""
    return subprocess.Popen(
        [sys.executable, "-m", "kinsim", *args],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        cwd=REPO,
        env=dict(os.environ, MUJOCO_GL="egl"),
        start_new_session=True,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )


# A terminal's Ctrl-C goes to the whole foreground group, workers included: while they
# start (importing kinsim: each printed a traceback), and while they run.
@pytest.mark.parametrize("moment", ["starting", "running"])
@pytest.mark.parametrize("command", ["run", "sweep"])
def test_ctrl_c_to_the_group_of_a_j2_job_is_one_line(
    old_logs: Path,
    long_runs: list[str],
    long_sweep: Path,
    tmp_path: Path,
    command: str,
    moment: str,
) -> None:
    logs = tmp_path / "logs"
    shutil.copytree(old_logs, logs)
    if command == "run":
        proc = _group("run", "-j", "2", *long_runs, "--logs", str(logs))
    else:
        proc = _group("sweep", str(long_sweep), "-j", "2", "--out", str(tmp_path / "out"))
    # run -j 2 is this process and one worker; a sweep's two workers run its variants
    expected = 1 if command == "run" else 2
    try:
        assert wait_for(lambda: len(_workers(proc.pid)) >= expected, 60), "no workers started"
        if moment == "running" and command == "run":
            # Into a run: its recording begun, not yet kept (a fixed sleep let a short run
            # finish first on a quiet machine, and its recording was kept: LONG_RUNS).
            assert wait_for(lambda: any(logs.glob(".*.kinsim-tmp")), 60), "no run began"
        elif moment == "running":
            time.sleep(2.5)  # past their imports, into their first variants
        assert proc.poll() is None, "it ended before the signal"
        os.killpg(proc.pid, signal.SIGINT)
        _out, err = proc.communicate(timeout=60)
        assert proc.returncode == 130, err
        assert err == "kinsim: interrupted\n", err
        assert _digests(logs) == _digests(old_logs), "a recording changed, or a temporary left"
    finally:
        with contextlib.suppress(OSError):
            os.killpg(proc.pid, signal.SIGKILL)
        proc.communicate()
