"""kinsim's processes end without the interpreter's teardown.

As a Python process ends, its interpreter frees every module and object one by one: ~0.2 s
once MuJoCo, numba and kinsim's compiled kernels are loaded, ~0.02 s without them
(measured on this machine, 2026-12-24: a process that imported ``kinsim.jobs.run`` and
loaded one kernel, against one that imported nothing). Every ``kinsim`` command paid it
after its last line was printed, and every worker of a ``kinsim run -j`` or a sweep as
its pool shut down (the parent waits for its workers to end). None of it is kinsim's:
its files are written and closed, its child processes stopped, before a command returns.

:func:`leave_quickly` is called first thing in such a process (the ``kinsim`` program,
a pool worker) and :func:`exit_status` once the status is known. The exit handlers
registered later, which are everything a command loads (Rerun's flush, numba's,
multiprocessing's, the weak-reference finalizers), still run first; then logging is shut
down, the standard streams flushed, and the process ends with ``os._exit``. A process
that ends on an uncaught exception (no status) ends the interpreter's way.
"""

from __future__ import annotations

import atexit
import contextlib
import logging
import os
import sys

_STATUS: list[int] = []  # the exit status, once known


def leave_quickly() -> None:
    """End this process at its exit, once every exit handler registered after this call
    has run, without the interpreter's teardown (see the module). Call it before
    anything with an exit handler of its own is imported (handlers run last in, first
    out); logging's, registered on its import, is run here too."""
    atexit.register(_leave)


def exit_status(status: int) -> None:
    """The status the process exits with (:func:`leave_quickly`)."""
    _STATUS[:] = [int(status)]


def _leave() -> None:
    if not _STATUS:  # an uncaught exception: the interpreter's own exit
        return
    logging.shutdown()
    for stream in (sys.stdout, sys.stderr):
        # A reader gone, a stream closed: nothing left to keep.
        with contextlib.suppress(OSError, ValueError):
            stream.flush()
    os._exit(_STATUS[0])
