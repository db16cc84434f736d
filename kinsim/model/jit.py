"""When kinsim's numba kernels compile (announced once, timed), or that they run interpreted.

numba compiles a kernel on its first call in a process whose cache (``NUMBA_CACHE_DIR``,
a user cache folder unless set: see :mod:`kinsim`) does not hold it yet: tens of seconds
of CPU on a fresh install for everything ``kinsim run`` uses, nothing once cached (a
kernel loaded from the cache is not a compile). :func:`watch` hooks numba's compile
events (once per process, from the kernel modules and the run jobs), so that

* the first compile of a process prints :data:`NOTICE` on stderr when stderr is a
  terminal (where the progress line shows too; a pipe or a test's capture stays clean),
  or calls the callbacks a command set with :func:`notify` instead;
* :func:`seconds` says how long this process has spent compiling, which the run jobs take
  out of a run's wall time (a compile is not the run's cost: the next run has none).

Compiles are serialised by numba's compiler lock; a compile's nested compiles (the kernels
it calls) count once, in the outermost.

Kernel modules decorate with this module's :func:`njit` (numba's, same arguments) and take
:data:`prange` from here. In a process that computes one pose and ends (``kinsim ik``:
:func:`interpret`), or with ``KINSIM_NO_NUMBA`` set, the kernels imported from then on are
their Python functions, run by the interpreter: one pose costs milliseconds there, while
importing numba and loading its cached machine code cost ~1.2 s, compiling them ~15 s of
CPU. The code is the same; only its execution differs.
"""

from __future__ import annotations

import os
import sys
import threading
import time
from collections.abc import Callable
from typing import Any, TypeVar, overload

_F = TypeVar("_F", bound=Callable[..., Any])

DISABLE_ENV = "KINSIM_NO_NUMBA"
"""Set (to anything but ``""`` or ``"0"``): numba never loads; kernels run interpreted
(the same variable as :data:`kinsim.model.fastfk.DISABLE_ENV`)."""

NOTICE = "kinsim: compiling kinsim's kernels (first run only) ..."
"""The line printed when a process starts compiling."""

_lock = threading.Lock()
_installed = False
_depth = 0
_started = 0.0
_total = 0.0
_announced = False
_on_start: Callable[[bool], None] | None = None
_on_end: Callable[[float], None] | None = None


def _default_notice() -> None:
    stream = sys.stderr
    if stream is not None and getattr(stream, "isatty", lambda: False)():
        print(NOTICE, file=stream, flush=True)


def _start() -> None:
    global _depth, _started, _announced
    with _lock:
        _depth += 1
        if _depth != 1:
            return
        _started = time.perf_counter()
        first, _announced = not _announced, True
        callback = _on_start
    if callback is not None:
        callback(first)
    elif first:
        _default_notice()


def _end() -> None:
    global _depth, _total
    with _lock:
        _depth = max(0, _depth - 1)
        if _depth != 0:
            return
        spent = time.perf_counter() - _started
        _total += spent
        callback = _on_end
    if callback is not None:
        callback(spent)


BLAS_MODULES = ("scipy.linalg.cython_blas", "scipy.linalg.cython_lapack")
"""The extension modules numba takes BLAS and LAPACK from (and
:mod:`kinsim.ik.general_6r.lapack` its LAPACK calls)."""


def load_blas() -> bool:
    """Load :data:`BLAS_MODULES` without the rest of ``scipy.linalg``; True where they are
    loaded (by this call or before it).

    numba's CPU target, as a process first compiles or loads a cached kernel, imports
    ``scipy.linalg.cython_blas`` to see that BLAS is there, and Python imports the
    package first: all of ``scipy.linalg`` (~0.13 s of a run's start-up, ~0.3 s in a
    fresh process), of which numba and kinsim use these two modules alone. They are plain
    extension modules in that package's folder: found here by the standard library's own
    finder and loaded under their full names (~6 ms), so that numba's import, and any
    later ``import scipy.linalg``, finds them loaded (the same modules, the same
    functions; ``import scipy.linalg.cython_blas`` or ``from scipy.linalg import
    cython_blas`` names them, though the package, imported after, has no such attribute
    until one of those runs). Where anything differs (no scipy, another layout, a failed
    load) nothing stays half done, and numba imports them its own way."""
    if all(name in sys.modules for name in BLAS_MODULES):
        return True
    if "scipy.linalg" in sys.modules:
        return False  # numba's import finds its modules the usual way, at no cost
    import importlib.machinery
    import importlib.util

    try:
        import scipy
    except ImportError:
        return False
    folder = os.path.join(os.path.dirname(scipy.__file__ or ""), "linalg")
    loader = importlib.machinery.ExtensionFileLoader
    finder = importlib.machinery.FileFinder(
        folder, (loader, importlib.machinery.EXTENSION_SUFFIXES)
    )
    for name in BLAS_MODULES:
        if name in sys.modules:
            continue
        spec = finder.find_spec(name)
        if spec is None or spec.loader is None:
            return False
        try:
            module = importlib.util.module_from_spec(spec)
            sys.modules[name] = module
            spec.loader.exec_module(module)
        except Exception:
            sys.modules.pop(name, None)
            return False
    return True


def watch() -> None:
    """Hook numba's compile events (imports numba; idempotent, thread-safe), and load
    numba's BLAS modules the short way first (:func:`load_blas`)."""
    global _installed
    if _installed:
        return
    with _lock:
        if _installed:
            return
        load_blas()
        try:
            from numba.core import event
        except ImportError:  # no numba: nothing ever compiles
            _installed = True
            return

        class _Listener(event.Listener):
            def on_start(self, event: event.Event) -> None:
                _start()

            def on_end(self, event: event.Event) -> None:
                _end()

        event.register("numba:compile", _Listener())  # type: ignore[no-untyped-call]
        _installed = True


def notify(
    start: Callable[[bool], None] | None = None, end: Callable[[float], None] | None = None
) -> None:
    """Call ``start(first)`` as each outermost compile begins (``first``: the process's
    first) and ``end(seconds)`` as it ends, instead of printing :data:`NOTICE` (both None:
    the default again)."""
    global _on_start, _on_end
    with _lock:
        _on_start, _on_end = start, end


def seconds() -> float:
    """Seconds this process has spent compiling kernels so far (a compile in progress
    counts up to now)."""
    with _lock:
        return _total + (time.perf_counter() - _started if _depth else 0.0)


def compiled() -> bool:
    """Whether this process has compiled anything (or is compiling)."""
    with _lock:
        return _announced


_interpret = False


def interpret() -> None:
    """Run the kernels of modules imported from now on interpreted (a process that
    computes one pose and ends: compiling or loading machine code costs more)."""
    global _interpret
    _interpret = True


def interpreted() -> bool:
    """Whether kernels decorated now run interpreted."""
    return _interpret or os.environ.get(DISABLE_ENV, "") not in ("", "0")


class _Entry:
    def __init__(self, func: Callable[..., Any]) -> None:
        self.entry_point = func


class _Overloads:
    """Every signature's "compiled" entry point is the Python function."""

    def __init__(self, func: Callable[..., Any]) -> None:
        self._entry = _Entry(func)

    def __getitem__(self, _signature: object) -> _Entry:
        return self._entry


class Interpreted:
    """A kernel run by the interpreter, with the parts of numba's dispatcher that
    callers use (``py_func``, ``overloads[...].entry_point``).

    A compiled kernel that calls it (one decorated by numba itself) still compiles: numba
    types it by ``_numba_type_``, the dispatcher of the same function with the same
    options, made when first asked for (and cached on disk as usual)."""

    def __init__(self, func: Callable[..., Any], options: dict[str, Any]) -> None:
        self.py_func = func
        self.overloads = _Overloads(func)
        self.__name__ = func.__name__
        self.__qualname__ = func.__qualname__
        self.__doc__ = func.__doc__
        self.__module__ = func.__module__
        self.__wrapped__ = func
        self._options = options
        self._dispatcher: Any = None

    def __call__(self, *args: Any, **kwargs: Any) -> Any:
        return self.py_func(*args, **kwargs)

    @property
    def _numba_type_(self) -> Any:
        import numba
        from numba.core import types

        if self._dispatcher is None:
            watch()
            self._dispatcher = numba.njit(**self._options)(self.py_func)
        return types.Dispatcher(self._dispatcher)  # (it refers to the dispatcher weakly)


@overload
def njit(func: _F, /) -> _F: ...
@overload
def njit(**options: Any) -> Callable[[_F], _F]: ...
def njit(*args: Any, **kwargs: Any) -> Any:
    """numba's ``njit`` (the same arguments), or :class:`Interpreted` where
    :func:`interpreted`; a compiled kernel's compiles are watched (:func:`watch`)."""
    if interpreted():
        if args and callable(args[0]):
            return Interpreted(args[0], {})
        return lambda func: Interpreted(func, kwargs)
    import numba

    watch()
    return numba.njit(*args, **kwargs)


def deferred(**options: Any) -> Callable[[_F], _F]:
    """A small scalar kernel whose compile waits for its first compiled caller: importing
    its module loads no numba (an :class:`Interpreted` kernel: a call from Python runs
    the function itself; a compiled kernel that calls it compiles it with ``options``,
    cached on disk as usual). For rules that numpy code and kernels share
    (:mod:`kinsim.ik.rules`)."""

    def decorate(func: _F) -> _F:
        return Interpreted(func, options)  # type: ignore[return-value]

    return decorate


def once_loaded(func: Callable[..., Any], **options: Any) -> Callable[[], Any]:
    """A getter of ``func`` compiled (numba's ``njit`` with ``options``) once numba is
    loaded, by whatever loaded it (a run's kernels); it gives None before, and where
    kernels run interpreted (:func:`interpreted`): a caller then runs its numpy twin, and
    a module that only needs ``func`` now and then never loads numba itself."""
    made: list[Any] = []
    lock = threading.Lock()

    def get() -> Any:
        if made:
            return made[0]
        if "numba" not in sys.modules or interpreted():
            return None
        with lock:
            if not made:
                made.append(njit(**options)(func))
        return made[0]

    return get


def __getattr__(name: str) -> Any:
    if name == "prange":  # numba's parallel range, or range where interpreted
        if interpreted():
            return range
        import numba

        return numba.prange
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
