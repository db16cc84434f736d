"""The child process of :class:`kinsim.ik.user_solvers.sandbox.Sandbox`: imports a user's
function and
calls it, answering over a pipe. Run as ``python -m kinsim.ik.user_solvers.sandbox_worker IN OUT MEM
LIFE`` (pipe descriptors, an address-space limit in bytes, the read end of a pipe nothing
is ever written to); its own stdout and stderr are ``/dev/null``, so nothing the function
prints reaches the user's terminal.

What the function starts ends with the worker: the worker adopts orphans below it (a
subreaper), so that the parent's time limit finds and kills the whole tree, ``setsid``
escapes included (:func:`kinsim.ik.user_solvers.process_tree.kill_tree`); when the parent dies,
even of
SIGKILL, the lifeline pipe reads end-of-file and a watcher thread kills every descendant
and exits. The number of processes the user may start is capped (``RLIMIT_NPROC``; root
is exempt from it, and the stop-then-kill of the tree bounds a fork bomb there).

Messages in: ``("load", module, path, attribute, search, table)``, then
``("call", [args, ...])``. Messages out: ``("loaded",)`` or ``("error", reason)``, then
``("ready",)`` once kinsim's own compiled kernels are loaded (:func:`warm_up`: a user's
first call of ``robot.ik`` must not pay for them inside its time limit), then one
``(status, value, seconds, detail)`` per call (see :class:`kinsim.ik.user_solvers.sandbox.Outcome`).
"""

from __future__ import annotations

import contextlib
import functools
import importlib
import importlib.util
import os
import resource
import sys
import threading
import time
import traceback
from collections.abc import Callable
from multiprocessing.connection import Connection
from pathlib import Path
from typing import Any

import numpy as np

from kinsim.ik.user_solvers.process_tree import become_subreaper, kill_tree

MAX_NUMBERS = 4096
"""A function returning more numbers than this returned garbage."""
MAX_PROCESSES = 512
"""Processes and threads the function may add to those its user runs already."""
_KINSIM = str(Path(__file__).resolve().parents[1]) + "/"


def _user_tasks() -> int:
    """Threads of every process this user owns (what ``RLIMIT_NPROC`` counts), or 0."""
    uid, count = os.getuid(), 0
    try:
        names = os.listdir("/proc")
    except OSError:
        return 0
    for name in names:
        if name.isdigit():
            try:
                if os.stat(f"/proc/{name}").st_uid == uid:
                    count += len(os.listdir(f"/proc/{name}/task"))
            except OSError:
                continue
    return count


def _limit_processes() -> None:
    used = _user_tasks()
    soft, hard = resource.getrlimit(resource.RLIMIT_NPROC)
    cap = used + MAX_PROCESSES
    if used and (soft == resource.RLIM_INFINITY or soft > cap):
        cap = cap if hard == resource.RLIM_INFINITY else min(cap, hard)
        resource.setrlimit(resource.RLIMIT_NPROC, (cap, hard))


def _watch(lifeline: int) -> None:
    """Block until the parent is gone (end-of-file), then end everything below and exit."""
    while True:
        try:
            if not os.read(lifeline, 1):
                break
        except InterruptedError:
            continue
        except OSError:
            break
    kill_tree(os.getpid(), include_root=False)
    os._exit(0)


def describe_exception(exc: BaseException) -> str:
    """``Type: message (file line N)``, one line, at the deepest frame outside kinsim."""
    message = " ".join(str(exc).split())[:300]
    text = f"{type(exc).__name__}: {message}" if message else type(exc).__name__
    tb = traceback.extract_tb(exc.__traceback__)
    frames = [f for f in tb if not f.filename.startswith(_KINSIM)]
    if frames:
        last = frames[-1]
        text += f" ({Path(last.filename).name} line {last.lineno})"
    return text


def to_numbers(value: Any) -> tuple[str, np.ndarray | None, str]:
    """``(status, numbers, detail)`` of what a function returned: ``"none"`` for None,
    ``"garbage"`` for anything that is not real numbers, else ``"ok"`` and an array."""
    if value is None:
        return "none", None, ""
    kind = type(value).__name__
    try:
        raw = np.asarray(value)
        if np.iscomplexobj(raw):
            return "garbage", None, f"returned complex numbers ({kind})"
        arr = np.array(raw, dtype=float)
    except Exception:
        return "garbage", None, f"returned {kind}, not numbers"
    if arr.size > MAX_NUMBERS:
        return "garbage", None, f"returned {arr.size:,} numbers ({kind})"
    return "ok", arr, ""


def _load(module: str, path: str, attribute: str, search: list[str]) -> Any:
    for folder in reversed(search):
        if folder not in sys.path:
            sys.path.insert(0, folder)
    if path:
        name = f"kinsim_user_{Path(path).stem}"
        spec = importlib.util.spec_from_file_location(name, path)
        if spec is None or spec.loader is None:
            raise ImportError(f"cannot import {path}")
        mod = importlib.util.module_from_spec(spec)
        sys.modules[name] = mod
        spec.loader.exec_module(mod)
    else:
        mod = importlib.import_module(module)
    try:
        fn = functools.reduce(getattr, attribute.split("."), mod)
    except AttributeError:
        where = Path(path).name if path else module
        raise AttributeError(f"{where} has no {attribute!r}") from None
    if not callable(fn):
        raise TypeError(f"{attribute!r} is a {type(fn).__name__}, not a function")
    return fn


def warm_up(robot: Any) -> None:
    """Load the compiled kernels a user's function may reach through ``robot``: FK, the
    Jacobian and IK at the home configuration, one pose and a small batch. What fails here
    is the robot's business (an arm IK does not cover), not the user's: ignored."""
    home = robot.home_config()
    batch = np.tile(home, (2, 1))
    steps: list[Callable[[], object]] = [
        lambda: robot.fk(home),
        lambda: robot.fk(batch),
        lambda: robot.fk_all(home),
        lambda: robot.jacobian(home),
        lambda: robot.ik(robot.fk(home), q_ref=home),
        lambda: robot.ik_batch(robot.fk(batch), q_ref=home),
    ]
    for step in steps:
        with contextlib.suppress(Exception):
            step()


def main(argv: list[str]) -> int:
    """Serve calls until the parent closes the pipe."""
    inp = Connection(int(argv[1]), writable=False)
    out = Connection(int(argv[2]), readable=False)
    limit = int(argv[3])
    threading.Thread(target=_watch, args=(int(argv[4]),), daemon=True).start()
    become_subreaper()
    soft, hard = resource.getrlimit(resource.RLIMIT_AS)
    if soft == resource.RLIM_INFINITY or soft > limit:
        resource.setrlimit(resource.RLIMIT_AS, (limit, hard))
    _limit_processes()
    _, module, path, attribute, search, table = inp.recv()
    try:
        from kinsim.ik.robot import Robot  # the parent's kinsim, in this process

        robot = Robot(table)
        fn = _load(module, path, attribute, list(search))
    except BaseException as exc:  # the user's module may raise anything, even SystemExit
        out.send(("error", describe_exception(exc)))
        return 0
    out.send(("loaded",))
    warm_up(robot)
    out.send(("ready",))
    while True:
        try:
            message = inp.recv()
        except (EOFError, OSError):
            return 0
        for args in message[1]:
            start = time.perf_counter()
            try:
                value = fn(robot, *args)
            except BaseException as exc:  # a user's function may raise anything
                out.send(("raised", None, time.perf_counter() - start, describe_exception(exc)))
                continue
            seconds = time.perf_counter() - start
            status, numbers, detail = to_numbers(value)
            out.send((status, numbers, seconds, detail))


if __name__ == "__main__":
    sys.exit(main(sys.argv))
