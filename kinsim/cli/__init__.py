"""The ``kinsim`` command line: list | fk | ik | build | check | run | view.

Argument parsing and printing only; no domain rules. Every user mistake ends as one line
on stderr and exit status 2, a run or check that fails its verdict exits 1; no traceback.
SIGTERM is handled like Ctrl-C (one line, exit 143; no half-written file), also when it
lands inside a C callback (numba's compiler) that swallows exceptions. Log lines of
the libraries underneath (absl from dm_control and MuJoCo, Rerun's Rust logger) and
numpy's floating-point warnings never reach the terminal: kinsim reports what they mean
(a diverged simulation, a recording that cannot be written, a non-finite figure) itself.

Run as the program (the ``kinsim`` script, ``python -m kinsim``), a signal is held from
this module's import on, before numpy and the parser load, and acted on once :func:`main`
handles signals: one that came during start-up is one line and 130 / 143 too, never a
traceback or a death by the signal.

Modules:

- ``parser``: the ``kinsim`` argument parser: shared argument types, every sub-command's arguments
- ``args``: command-line values: numbers, joint vectors, printed poses
- ``one_pose``: robots for the commands that compute one pose and end (``fk``, ``ik``)
- ``kinematics``: ``kinsim list``, ``fk`` and ``ik``
- ``models``: ``kinsim build`` and ``check``
- ``runs``: ``kinsim run`` and ``view``
- ``progress``: the progress line of ``kinsim run`` on a terminal
- ``sweeps``: ``kinsim sweep``
- ``workspace``: ``kinsim workspace``
- ``calibrate``: ``kinsim calibrate``
- ``describe``: ``kinsim import`` and ``export``, each proven by MuJoCo
- ``grade``: ``kinsim grade fk|ik``
"""

from __future__ import annotations

import logging
import os
import signal
import sys
import threading
import warnings
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from importlib import import_module
from pathlib import Path
from types import FrameType
from typing import Any

from kinsim.errors import KinsimError
from kinsim.jobs.quick_exit import exit_status, leave_quickly


class Terminated(BaseException):
    """SIGTERM arrived: unwind like Ctrl-C, cleaning up what was being written."""


REDELIVER_S = 0.02
"""Delay before a signal that could not be raised where it landed is sent again [s]."""

_DEFERRED_IN = f"{os.sep}llvmlite{os.sep}"
"""Code a signal's exception must not be raised in: llvmlite calls Python back from C."""

_STARTING_WORKER = ("_Popen", f"{os.sep}kinsim{os.sep}jobs{os.sep}pool.py")
"""A worker process being started (:class:`kinsim.jobs.pool._WorkerProcess`): an exception
raised between the spawn and the write of the worker's start-up data left the worker
reading a closed pipe, and its traceback (EOFError) on the user's terminal."""

_MAKING_RECORDING = ("__init__", f"{os.sep}rerun{os.sep}recording_stream.py")
"""A Rerun recording stream being made: an exception raised in its ``__init__`` left a
half-made stream whose ``__del__`` printed a traceback (no attribute ``inner``) on the
user's terminal when it was collected."""

_IMPORTING = "<frozen importlib"
"""Frames of an import in progress: an exception raised while a C extension initialises
(``import mujoco``, PyOpenGL's EGL set-up) becomes ``ImportError: initialization failed``
or a ctypes ``ArgumentError``, a traceback instead of the signal."""

_HELD: list[int] = []
"""Signals that came before :func:`main` handled them (kinsim run as the program)."""
_BEFORE_HOLD: dict[int, Any] = {}
"""The dispositions the start-up hold replaced, restored when main takes over."""


def _hold(sig: int, _frame: FrameType | None) -> None:
    _HELD.append(sig)


def _hold_start_up_signals() -> None:
    """Hold SIGTERM and Ctrl-C until :func:`main` handles them, where kinsim is the
    program (never where a library or a test imports this module: their signals stay
    theirs). A SIGINT that the parent ignores (a background job) stays ignored."""
    program = sys.modules.get("__main__")
    spec = getattr(program, "__spec__", None)
    if not (
        (spec is not None and spec.name == "kinsim.__main__")
        or Path(getattr(program, "__file__", None) or "").name == "kinsim"
    ):
        return
    _BEFORE_HOLD[signal.SIGTERM] = signal.signal(signal.SIGTERM, _hold)
    if signal.getsignal(signal.SIGINT) is signal.default_int_handler:
        _BEFORE_HOLD[signal.SIGINT] = signal.signal(signal.SIGINT, _hold)


def _release_start_up_signals() -> list[int]:
    """End the start-up hold; the signals it held, in order."""
    for sig, previous in _BEFORE_HOLD.items():
        signal.signal(sig, previous)
    _BEFORE_HOLD.clear()
    held = list(_HELD)
    _HELD.clear()
    return held


def _send_again(sig: int, timers: list[threading.Timer]) -> None:
    timer = threading.Timer(REDELIVER_S, os.kill, (os.getpid(), sig))
    timer.daemon = True
    timer.start()
    timers.append(timer)


@contextmanager
def signals_handled() -> Iterator[None]:
    """SIGTERM raises :class:`Terminated`, Ctrl-C KeyboardInterrupt, neither of them
    inside numba's compiler, and neither is lost where Python runs as a C callback.

    A signal's handler runs at the main thread's next bytecode, which may be inside a
    ctypes callback: llvmlite's cache notifier while numba compiles a kernel (a first run
    on a cold cache spends seconds there). ctypes cannot propagate an exception out of a
    callback; it handed it to ``sys.unraisablehook``, which printed a traceback, and the
    run went on to the end and exited 0, or numba, its object code never stored, failed
    with a RuntimeError. A signal that lands while llvmlite is on the stack is therefore
    sent again a moment later, from a timer thread (again and again until it lands
    elsewhere); one that another callback swallowed reaches the hook and is sent again too.
    The same holds while a module is being imported (a C extension's initialisation turns
    the exception into an ImportError), and while a worker process is being started (it
    would read half its start-up data and print a traceback). A SIGINT that the parent
    ignores (a background job) stays ignored; one held since start-up is raised on entry.
    """
    timers: list[threading.Timer] = []

    def handler(exc: type[BaseException]) -> Callable[[int, FrameType | None], None]:
        def on_signal(sig: int, frame: FrameType | None) -> None:
            while frame is not None:
                code = frame.f_code
                name = code.co_filename
                starting = (code.co_name, name[-len(_STARTING_WORKER[1]) :]) == _STARTING_WORKER
                making = (code.co_name, name[-len(_MAKING_RECORDING[1]) :]) == _MAKING_RECORDING
                if _DEFERRED_IN in name or name.startswith(_IMPORTING) or starting or making:
                    _send_again(sig, timers)
                    return
                frame = frame.f_back
            raise exc

        return on_signal

    def on_unraisable(unraisable: sys.UnraisableHookArgs) -> None:
        if isinstance(unraisable.exc_value, Terminated):
            _send_again(signal.SIGTERM, timers)
        elif isinstance(unraisable.exc_value, KeyboardInterrupt):
            _send_again(signal.SIGINT, timers)
        else:
            previous_hook(unraisable)

    held = _release_start_up_signals()
    previous_term = signal.signal(signal.SIGTERM, handler(Terminated))
    previous_int = signal.getsignal(signal.SIGINT)
    if previous_int is signal.default_int_handler:
        signal.signal(signal.SIGINT, handler(KeyboardInterrupt))
    previous_hook = sys.unraisablehook
    sys.unraisablehook = on_unraisable
    try:
        if signal.SIGTERM in held:
            raise Terminated
        if signal.SIGINT in held:
            raise KeyboardInterrupt
        yield
    finally:
        for timer in timers:  # a signal delivered twice is reported once
            timer.cancel()
        sys.unraisablehook = previous_hook
        signal.signal(signal.SIGINT, previous_int)
        signal.signal(signal.SIGTERM, previous_term)


def _quiet_libraries() -> None:
    # Rerun's Rust logger reads RUST_LOG when rerun is first imported; kinsim reports
    # write failures itself. MuJoCo's warnings come through absl's Python logger.
    os.environ.setdefault("RUST_LOG", "off")
    logging.getLogger("absl").setLevel(logging.CRITICAL)
    # (OpenMP's passive waiting is set by ``import kinsim`` itself: see kinsim/__init__.py.)


def program() -> int:
    """The ``kinsim`` program (and ``python -m kinsim``): :func:`main`, the process then
    ending without the interpreter's teardown (~0.2 s: :mod:`kinsim.jobs.quick_exit`)."""
    leave_quickly()
    status = main()
    exit_status(status)
    return status


def main(argv: Sequence[str] | None = None) -> int:
    """Run the CLI; returns the exit status (0 ok, 1 check failed/unreachable, 2 bad input,
    130 interrupted, 143 terminated)."""
    import numpy as np  # here, not at import: the start-up hold is set before numpy loads

    from kinsim.cli.parser import attach_negative_values, build_parser

    parser = build_parser()
    tokens = sys.argv[1:] if argv is None else argv
    try:
        args = parser.parse_args(attach_negative_values(parser, tokens))
    except SystemExit as exc:  # a usage error (one line, printed) or --help / --version
        return exc.code if isinstance(exc.code, int) else 2
    _quiet_libraries()
    try:
        with signals_handled(), warnings.catch_warnings(), np.errstate(all="ignore"):
            warnings.simplefilter("ignore")
            # Only the command's own module is imported: `kinsim fk` stays free of MuJoCo.
            handler = getattr(import_module(f"kinsim.cli.{args.module}"), args.handler)
            return int(handler(args))
    except KinsimError as exc:
        print(f"kinsim: error: {' '.join(str(exc).split())}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("kinsim: interrupted", file=sys.stderr)
        return 130
    except Terminated:
        print("kinsim: terminated", file=sys.stderr)
        return 143
    except BrokenPipeError:
        # The reader went away (`kinsim fk ... | head`): stop quietly, as Unix tools do, and
        # keep the interpreter's final flush from raising again.
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 141


_hold_start_up_signals()
