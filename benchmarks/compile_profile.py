"""Where a cold first command spends its compile time: each numba kernel's compile.

Runs one ``kinsim`` command in this process with an empty temporary
``NUMBA_CACHE_DIR`` (a fresh install) and prints, for the 30 kernels that took longest,
the seconds of their compiles including the kernels they call ("incl") and of those that
were outermost (what the command waited for, "outer"), and how many compiles each had.
Set ``NUMBA_OPT`` to see what LLVM's optimisation level changes (on 2026-12-23: 17.0 s
at 3, 16.5 s at 1 for ``run puma_circle``: numba's typing and lowering, not LLVM, is the
cost).

    python benchmarks/compile_profile.py run puma_circle --no-record
    python benchmarks/compile_profile.py ik panda --pose 0.5,0.1,0.4,3.14159,0,0
"""

from __future__ import annotations

import os
import sys
import tempfile
import time
from typing import Any

os.environ["NUMBA_CACHE_DIR"] = tempfile.mkdtemp(prefix="kinsim-cold-")
os.environ.setdefault("MUJOCO_GL", "egl")

from numba.core import event  # after the cache directory is set

_stack: list[tuple[float, Any]] = []
_times: dict[str, list[float]] = {}


class _Listener(event.Listener):
    def on_start(self, ev: event.Event) -> None:
        _stack.append((time.perf_counter(), ev.data["dispatcher"]))

    def on_end(self, ev: event.Event) -> None:
        start, dispatcher = _stack.pop()
        seconds = time.perf_counter() - start
        func = dispatcher.py_func
        row = _times.setdefault(f"{func.__module__}.{func.__qualname__}", [0.0, 0.0, 0.0])
        row[0] += seconds
        row[1] += 0.0 if _stack else seconds
        row[2] += 1


def main() -> int:
    event.register("numba:compile", _Listener())  # type: ignore[no-untyped-call]
    from kinsim.cli import main as kinsim_main

    start = time.perf_counter()
    code = kinsim_main(sys.argv[1:])
    total = time.perf_counter() - start
    outer = sum(row[1] for row in _times.values())
    print(f"\nkinsim {' '.join(sys.argv[1:])}: exit {code}, {total:.2f} s, compiling {outer:.2f} s")
    print(f"{'incl s':>7} {'outer s':>7} {'n':>3}  kernel")
    for name, (incl, out, n) in sorted(_times.items(), key=lambda kv: -kv[1][0])[:30]:
        print(f"{incl:7.2f} {out:7.2f} {int(n):3d}  {name}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
