"""A user's own FK or IK function, called where it cannot take kinsim down with it.

A function is named ``module:function`` (an importable module, e.g. ``mypkg.arm:ik``) or
``path/to/file.py:function``. :class:`Sandbox` imports it in a child Python process
(:mod:`kinsim.ik.user_solvers.sandbox_worker`) and calls it there, one call at a time with a time
limit: a function that raises, hangs, crashes its interpreter or returns something that is
not numbers becomes an :class:`Outcome` with one clear line, never a traceback in kinsim.
What the function prints is discarded, and what it starts ends with it: a time limit,
:meth:`Sandbox.close` and the death of kinsim (SIGKILL included) end the child's whole
process tree (:mod:`kinsim.ik.user_solvers.sandbox_worker`). The signatures (SI units: rad, m):

* FK: ``fk(robot, q) -> (4, 4)`` ``world_T_tool`` for joint values ``q`` ``(dof,)``;
* IK: ``ik(robot, target, q_ref) -> (dof,) | None``: a configuration reaching ``target``
  (``world_T_tool``, 4x4), preferably the one nearest ``q_ref`` ``(dof,)``, or None when
  there is none.

``robot`` is a :class:`kinsim.Robot` (its table, ``fk``, ``limits``, ...).
:class:`InProcess` calls a Python callable directly (no time limit), for test suites that
hold the function itself (:mod:`kinsim.testing`).
"""

from __future__ import annotations

import contextlib
import os
import re
import signal
import subprocess
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from multiprocessing.connection import Connection
from pathlib import Path
from typing import Any, Protocol

import numpy as np

from kinsim.errors import ParameterError
from kinsim.ik.robot import Robot
from kinsim.ik.user_solvers.process_tree import kill_tree
from kinsim.ik.user_solvers.sandbox_worker import describe_exception, to_numbers
from kinsim.model.bounds import USER_CALL_TIMEOUT
from kinsim.model.dh import DHTable

CALL_TIMEOUT = 2.0
"""Default time limit of one call [s]."""
IMPORT_TIMEOUT = 60.0
"""Time limit of starting the child and importing the function [s]."""
WARM_UP_TIMEOUT = 180.0
"""Time limit of loading kinsim's own kernels in the child (compiling them on a fresh
install, on a loaded machine) [s]; kinsim's code, not the user's, runs in it."""
FIRST_CALL_GRACE = 10.0
"""The function's very first call may take this many times the per-call limit (at most
:data:`FIRST_CALL_TIMEOUT`): what it sets up on first use (its own imports, caches) is a
warm-up, not a hang; every later call has the per-call limit."""
FIRST_CALL_TIMEOUT = 30.0
"""The most the first call's limit grows to [s]."""
MAX_HANGS = 3
"""After this many calls past the time limit (or crashes), the remaining calls are not run."""
MEMORY_LIMIT = 4 << 30
"""Address-space limit of the child process [bytes]."""
_CHUNK = 64
_GONE = ("gone",)  # the child closed its pipe
_IDENT = r"[A-Za-z_][A-Za-z0-9_]*"


@dataclass(frozen=True)
class Outcome:
    """What one call of a user's function gave.

    Attributes:
        status: ``"ok"`` (numbers), ``"none"`` (returned None), ``"raised"``, ``"garbage"``
            (not numbers), ``"timeout"``, ``"crashed"`` or ``"skipped"`` (not run).
        value: The returned numbers (``"ok"`` only).
        seconds: Time the call took inside the child [s] (0.0 when unknown).
        detail: What went wrong, in words (empty for ``"ok"`` and ``"none"``).
    """

    status: str
    value: np.ndarray | None = None
    seconds: float = 0.0
    detail: str = ""


@dataclass(frozen=True)
class UserFunction:
    """A user's function by name: ``module:function`` or ``file.py:function``.

    Attributes:
        spec: As written.
        module: The module name, or ``""`` for a file.
        path: The file (absolute), or None for a module.
        attribute: The function's name in the module (dotted for an attribute of one).
        search: Folders put first on the child's ``sys.path``.
    """

    spec: str
    module: str
    path: Path | None
    attribute: str
    search: tuple[str, ...]

    @classmethod
    def parse(cls, spec: str, base: Path | None = None, what: str = "--ik") -> UserFunction:
        """Read ``spec``; a file is resolved against ``base`` (default: the current folder).

        Raises:
            ParameterError: not ``module:function``, a bad name, or a missing file.
        """
        text = spec.strip()
        head, sep, attr = text.rpartition(":")
        if not sep or not head or not re.fullmatch(rf"{_IDENT}(\.{_IDENT})*", attr):
            raise ParameterError(
                what, f"expected module:function or path/to/file.py:function, got {spec!a}"
            )
        folder = (base or Path.cwd()).resolve()
        if head.endswith(".py") or "/" in head or os.sep in head:
            path = Path(head) if Path(head).is_absolute() else folder / head
            try:
                regular = path.is_file()
            except (OSError, ValueError):
                regular = False
            if not regular:
                raise ParameterError(what, f"{head!a}: no such Python file (from {spec!a})")
            return cls(text, "", path.resolve(), attr, (str(path.resolve().parent), str(folder)))
        if not re.fullmatch(rf"{_IDENT}(\.{_IDENT})*", head):
            raise ParameterError(what, f"{head!a} is not a module name (from {spec!a})")
        return cls(text, head, None, attr, (str(folder), str(Path.cwd().resolve())))


class Calls(Protocol):
    """What a grader or a path solver asks of a user's function."""

    @property
    def name(self) -> str:
        """The function, as the user named it."""

    def call(self, args: Sequence[tuple[Any, ...]]) -> list[Outcome]:
        """One :class:`Outcome` per argument tuple, in order (the robot comes first)."""


class Sandbox:
    """A user's function in a child process (see the module). Use it as a context manager.

    Args:
        function: The function.
        table: The robot the function is given (as a :class:`kinsim.Robot`).
        timeout: Time limit of one call [s].
        import_timeout: Time limit of starting the child and importing the function [s].
    """

    def __init__(
        self,
        function: UserFunction,
        table: DHTable,
        timeout: float = CALL_TIMEOUT,
        import_timeout: float = IMPORT_TIMEOUT,
    ) -> None:
        lo, hi = USER_CALL_TIMEOUT
        if not lo <= timeout <= hi:
            raise ParameterError("--timeout", f"expected {lo:g} to {hi:g} s, got {timeout:g}")
        self.function = function
        self.table = table
        self.timeout = timeout
        self.import_timeout = import_timeout
        self.hangs = 0
        self.problems: list[str] = []
        self._first = True  # the function's very first call is still to come
        self._proc: subprocess.Popen[bytes] | None = None
        self._send: Connection | None = None
        self._recv: Connection | None = None
        self._lifeline: int | None = None

    @property
    def name(self) -> str:
        """The function, as the user named it."""
        return self.function.spec

    def __enter__(self) -> Sandbox:
        if self._proc is None:
            self.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def start(self) -> None:
        """Start the child and import the function.

        Raises:
            ParameterError: the function cannot be imported, or is not callable (its words).
        """
        to_child_r, to_child_w = os.pipe()
        from_child_r, from_child_w = os.pipe()
        # Never written to: its end-of-file tells the child that this process is gone.
        life_r, self._lifeline = os.pipe()
        cmd = [sys.executable, "-m", "kinsim.ik.user_solvers.sandbox_worker", str(to_child_r)]
        cmd += [str(from_child_w), str(MEMORY_LIMIT), str(life_r)]
        env = dict(os.environ, PYTHONDONTWRITEBYTECODE="1")
        self._proc = subprocess.Popen(
            cmd,
            pass_fds=(to_child_r, from_child_w, life_r),
            stdin=subprocess.DEVNULL,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
            start_new_session=True,
            env=env,
        )
        os.close(to_child_r)
        os.close(from_child_w)
        os.close(life_r)
        self._send = Connection(to_child_w, readable=False)
        self._recv = Connection(from_child_r, writable=False)
        f = self.function
        self._send.send(("load", f.module, str(f.path or ""), f.attribute, f.search, self.table))
        reply = self._wait(self.import_timeout)
        if reply is not None and reply is not _GONE and reply[0] == "loaded":
            reply = self._wait(WARM_UP_TIMEOUT)
            late = f"loading kinsim's kernels took over {WARM_UP_TIMEOUT:g} s"
        else:
            late = f"importing it took over {self.import_timeout:g} s"
        if reply is None or reply is _GONE or reply[0] != "ready":
            if reply is None or reply is _GONE:
                why = late if reply is None else self._death()
            else:
                why = reply[1]
            self.close()
            raise ParameterError(self.name, f"cannot load the function: {why}")

    def _wait(self, timeout: float) -> Any:
        """The child's next message; None past ``timeout`` [s]; ``_GONE`` when it died."""
        assert self._recv is not None
        try:
            if not self._recv.poll(timeout):
                return None
            return self._recv.recv()
        except (EOFError, OSError):
            return _GONE

    def _death(self) -> str:
        """How the child ended (it closed its pipe: it is ending, or has ended)."""
        proc = self._proc
        try:
            code = proc.wait(timeout=5.0) if proc is not None else None
        except subprocess.TimeoutExpired:
            code = None
        if code is None:
            return "its process stopped answering"
        if code < 0:
            return f"its process died of {signal.Signals(-code).name}"
        return f"its process exited with status {code}"

    def close(self) -> None:
        """End the child and every process it started (its group, and what left it)."""
        for conn in (self._send, self._recv):
            if conn is not None:
                conn.close()
        self._send = self._recv = None
        proc, self._proc = self._proc, None
        if proc is not None:
            if proc.poll() is None:  # not reaped: its pid cannot have been reused
                kill_tree(proc.pid, group=proc.pid)
            else:  # the group outlives its leader while a member lives
                with contextlib.suppress(OSError):
                    os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
        if self._lifeline is not None:
            os.close(self._lifeline)
            self._lifeline = None

    def call(self, args: Sequence[tuple[Any, ...]]) -> list[Outcome]:
        """Call the function on each argument tuple, ``_CHUNK`` at a time, each under the
        time limit; a hang or crash restarts the child (up to :data:`MAX_HANGS` times)."""
        out: list[Outcome] = []
        while len(out) < len(args):
            if self.hangs >= MAX_HANGS:
                why = f"the function hung or crashed {self.hangs} times"
                out += [Outcome("skipped", detail=why)] * (len(args) - len(out))
                break
            if self._send is None:
                self.start()
            chunk = list(args[len(out) : len(out) + _CHUNK])
            assert self._send is not None
            # A child that died already shows as a missing reply below.
            with contextlib.suppress(OSError):
                self._send.send(("call", chunk))
            for _ in chunk:
                limit = self.timeout
                if self._first:
                    limit = max(limit, min(FIRST_CALL_GRACE * limit, FIRST_CALL_TIMEOUT))
                self._first = False
                reply = self._wait(limit)
                if reply is None or reply is _GONE:
                    if reply is None:
                        # (the first call waited longer: it did not return within the limit either)
                        lost = Outcome(
                            "timeout", detail=f"did not return within {self.timeout:g} s"
                        )
                    else:
                        lost = Outcome("crashed", detail=self._death())
                    out.append(lost)
                    self.hangs += 1
                    self.close()
                    break
                status, value, seconds, detail = reply
                out.append(Outcome(status, value, seconds, detail))
        return out


class InProcess:
    """A Python callable called directly (no time limit, no child process)."""

    def __init__(self, function: Callable[..., Any], table: DHTable, name: str = "") -> None:
        self.function = function
        self.robot = Robot(table)
        self._name = name or getattr(function, "__qualname__", repr(function))
        self.problems: list[str] = []

    @property
    def name(self) -> str:
        """The callable's name."""
        return self._name

    def call(self, args: Sequence[tuple[Any, ...]]) -> list[Outcome]:
        """Call the function on each argument tuple, catching what it raises."""
        out = []
        for a in args:
            start = time.perf_counter()
            try:
                value = self.function(self.robot, *a)
            except Exception as exc:  # a user's function may raise anything
                seconds = time.perf_counter() - start
                out.append(Outcome("raised", None, seconds, describe_exception(exc)))
                continue
            seconds = time.perf_counter() - start
            status, numbers, detail = to_numbers(value)
            out.append(Outcome(status, numbers, seconds, detail))
        return out
