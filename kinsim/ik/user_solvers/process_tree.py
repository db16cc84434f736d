"""Process trees that end with their time limit and with their parent.

A child that kinsim starts (a sandbox worker, a pool worker) may start children of its
own, and those may leave its process group (``setsid``) or fork without end. Three tools,
Linux-first and harmless elsewhere (no ``/proc``, no ``prctl``: the process group alone):

* :func:`die_with_parent`: the kernel sends this process a signal when its parent dies,
  SIGKILL included (``PR_SET_PDEATHSIG``);
* :func:`become_subreaper`: orphans below this process are re-parented to it, not to
  init (``PR_SET_CHILD_SUBREAPER``), so that :func:`descendants` still finds them;
* :func:`kill_tree`: stop the whole tree (its group, then each descendant, until no new
  one appears: a fork bomb cannot outrun it), then kill every member.
"""

from __future__ import annotations

import contextlib
import ctypes
import ctypes.util
import os
import signal
import sys
import threading
from functools import cache

_PR_SET_PDEATHSIG = 1
_PR_SET_CHILD_SUBREAPER = 36
_ROUNDS = 200  # stop-and-scan rounds before giving up on a tree that keeps growing
_KILLING = threading.RLock()  # held while a tree is stopped but not yet killed


@cache
def _prctl() -> object | None:
    if not sys.platform.startswith("linux"):
        return None
    try:
        libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6", use_errno=True)
    except OSError:
        return None
    return getattr(libc, "prctl", None)


def die_with_parent(sig: int = signal.SIGKILL, parent: int | None = None) -> bool:
    """Have the kernel send ``sig`` to this process when its parent dies.

    Args:
        sig: The signal.
        parent: The parent's pid when it was started: a parent that died before this call
            (this process was re-parented already) gets ``sig`` sent at once.

    Returns:
        Whether the kernel took the request (False off Linux).
    """
    prctl = _prctl()
    if prctl is None:
        return False
    ok = prctl(_PR_SET_PDEATHSIG, int(sig), 0, 0, 0) == 0  # type: ignore[operator]
    if ok and parent is not None and os.getppid() != parent:
        os.kill(os.getpid(), sig)
    return bool(ok)


def become_subreaper() -> bool:
    """Adopt the orphans below this process (see the module); False off Linux."""
    prctl = _prctl()
    if prctl is None:
        return False
    return bool(prctl(_PR_SET_CHILD_SUBREAPER, 1, 0, 0, 0) == 0)  # type: ignore[operator]


def _parents() -> dict[int, int]:
    """Every visible process's parent, by pid (empty without ``/proc``)."""
    out: dict[int, int] = {}
    try:
        names = os.listdir("/proc")
    except OSError:
        return out
    for name in names:
        if not name.isdigit():
            continue
        try:
            with open(f"/proc/{name}/stat", "rb") as fh:
                stat = fh.read()
        except OSError:
            continue
        # "pid (comm) state ppid ...": comm may hold spaces and parentheses.
        fields = stat[stat.rfind(b")") + 2 :].split()
        if len(fields) > 1:
            out[int(name)] = int(fields[1])
    return out


def descendants(pid: int) -> list[int]:
    """Every process below ``pid`` (children, their children, ...), found in ``/proc``."""
    children: dict[int, list[int]] = {}
    for child, parent in _parents().items():
        children.setdefault(parent, []).append(child)
    out: list[int] = []
    todo = list(children.get(pid, ()))
    while todo:
        p = todo.pop()
        if p not in out and p != pid:
            out.append(p)
            todo.extend(children.get(p, ()))
    return out


def _signal(pid: int, sig: int, group: bool = False) -> None:
    with contextlib.suppress(OSError):
        (os.killpg if group else os.kill)(pid, sig)


def kill_tree(pid: int, group: int | None = None, include_root: bool = True) -> None:
    """Kill ``pid``, its process group ``group`` and every descendant of ``pid``.

    The tree is frozen first (SIGSTOP), round after round until a scan finds no process
    it had not seen, so that none forks a new one between the scan and the kill; then every
    member gets SIGKILL. ``pid`` should be a subreaper (:func:`become_subreaper`) for
    descendants whose parents exited already to be found.

    Args:
        pid: The root of the tree.
        group: Its process group (``pid`` for a child started with ``start_new_session``).
        include_root: Kill ``pid`` itself too (False: only what is below it; this process
            may be ``pid``).
    """
    with _KILLING:
        seen: set[int] = set()
        try:
            for _ in range(_ROUNDS):
                if group is not None:
                    _signal(group, signal.SIGSTOP, group=True)
                found = set(descendants(pid)) - {os.getpid()}
                new = found - seen
                for p in new:
                    _signal(p, signal.SIGSTOP)
                seen |= found
                if not new:
                    break
        finally:
            # Also when a signal's exception cuts the rounds short: a tree left stopped would
            # never end (its lifeline watcher is stopped with it).
            if group is not None:
                _signal(group, signal.SIGKILL, group=True)
            for p in seen:
                _signal(p, signal.SIGKILL)
            if include_root:
                _signal(pid, signal.SIGKILL)


def wait_for_kills(timeout: float = 5.0) -> None:
    """Let a :func:`kill_tree` running in another thread finish (at most ``timeout`` s).

    Call it before ending this process with ``os._exit``: an exit between the stop and
    the kill leaves the tree stopped for good (its lifeline watcher is stopped with it).
    """
    if _KILLING.acquire(timeout=timeout):
        _KILLING.release()
