"""kill_tree ends a tree even when it is cut short, and an exit waits for it (issue 25).

Real processes: a ``sleep`` started in its own session stands for a sandboxed solver.
"""

from __future__ import annotations

import subprocess
import sys
import threading
import time

import pytest

from kinsim.ik.user_solvers import process_tree
from kinsim.ik.user_solvers.process_tree import kill_tree, wait_for_kills

pytestmark = pytest.mark.skipif(not sys.platform.startswith("linux"), reason="/proc")


def _state(pid: int) -> str:
    """The process's state letter (``""`` when it is gone)."""
    try:
        with open(f"/proc/{pid}/stat", "rb") as fh:
            stat = fh.read()
    except OSError:
        return ""
    return stat[stat.rfind(b")") + 2 :][:1].decode()


def _becomes(pid: int, states: tuple[str, ...], seconds: float = 5.0) -> bool:
    """The process reaches one of ``states`` within ``seconds`` (signals are asynchronous;
    ``""``: gone)."""
    deadline = time.monotonic() + seconds
    while _state(pid) not in states and time.monotonic() < deadline:
        time.sleep(0.005)
    return _state(pid) in states


def _sleeper() -> subprocess.Popen[bytes]:
    return subprocess.Popen(["sleep", "60"], start_new_session=True)


def test_a_tree_is_killed_when_a_signal_cuts_the_stop_rounds_short(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    # Ctrl-C (or a worker's SIGTERM exception) arriving after the group was stopped, in the
    # middle of the scan: the stopped group must still be killed, not left stopped.
    proc = _sleeper()
    try:

        def interrupted(pid: int) -> list[int]:
            assert _becomes(proc.pid, ("T",))  # stopped already
            raise KeyboardInterrupt

        monkeypatch.setattr(process_tree, "descendants", interrupted)
        with pytest.raises(KeyboardInterrupt):
            kill_tree(proc.pid, group=proc.pid)
        assert proc.wait(timeout=5) == -9
    finally:
        proc.kill()
        proc.wait()


def test_an_exit_waits_for_a_kill_in_another_thread(monkeypatch: pytest.MonkeyPatch) -> None:
    proc = _sleeper()
    scanning = threading.Event()
    real = process_tree.descendants

    def slow(pid: int) -> list[int]:
        scanning.set()
        time.sleep(0.5)  # a long scan on a loaded machine
        return real(pid)

    monkeypatch.setattr(process_tree, "descendants", slow)
    try:
        killer = threading.Thread(target=kill_tree, args=(proc.pid,), kwargs={"group": proc.pid})
        killer.start()
        assert scanning.wait(5)
        assert _becomes(proc.pid, ("T",))
        wait_for_kills(timeout=10)
        # What os._exit would now end is a tree already killed, not one left stopped.
        assert _becomes(proc.pid, ("Z", ""), seconds=0.5)
        killer.join()
        assert proc.wait(timeout=5) == -9
    finally:
        proc.kill()
        proc.wait()
