"""Progress of ``kinsim run`` inside its runs: on a terminal, one line on stderr with the
steps simulated so far (all runs together), their rate and the time left, and each run
in flight with its simulated time; nothing when stderr is not a terminal.

It is updated once per piece of a run (thousands of steps): its cost is far below 1% of
the run (``benchmarks/long_run.py`` measures it). While kinsim's kernels compile (a first
run on an empty numba cache) it says so once, and the compile's time is left out of the
rate and the time left (:meth:`RunProgress.compile_ended`).
"""

from __future__ import annotations

import sys
from collections.abc import Sequence
from typing import Any

from tqdm import tqdm

from kinsim.jobs.preflight import Prepared
from kinsim.model.jit import NOTICE
from kinsim.scenario.result import ScenarioResult


class RunProgress:
    """The progress line of a batch of runs (a context manager)."""

    def __init__(self, prepared: Sequence[Prepared], stream: Any = None) -> None:
        self._dt = {p.scenario.name: p.scenario.sim.timestep for p in prepared}
        self._runs = len(prepared)
        self._finished = 0
        self._done: dict[str, int] = {}
        self._active: dict[str, tuple[int, int]] = {}
        self.bar = tqdm(
            total=sum(p.steps for p in prepared),
            desc=self._desc(),
            unit="step",
            unit_scale=True,
            disable=None,  # off when the stream is not a terminal
            file=stream if stream is not None else sys.stderr,
            dynamic_ncols=True,
            leave=False,
        )

    def _desc(self) -> str:
        return f"kinsim run {self._finished}/{self._runs}"

    def report(self, name: str, done: int, total: int) -> None:
        """A run reached ``done`` of its ``total`` samples."""
        self.bar.update(done - self._done.get(name, 0))
        self._done[name] = done
        self._active[name] = (done, total)
        dt = self._dt.get(name, 0.0)
        self.bar.set_postfix_str(
            "  ".join(f"{n} {d * dt:.1f}/{t * dt:.1f} s" for n, (d, t) in self._active.items()),
            refresh=False,
        )

    def finished(self, result: ScenarioResult) -> None:
        """A run ended (its remaining samples count as done: a diverged run stops early)."""
        self.bar.update(result.steps - self._done.get(result.name, 0))
        self._done[result.name] = result.steps
        self._active.pop(result.name, None)
        self._finished += 1
        self.bar.set_description(self._desc(), refresh=False)

    def compile_started(self, first: bool) -> None:
        """Kernels started compiling (``first``: the first time in this process)."""
        if first and not self.bar.disable:
            self.bar.write(NOTICE, file=self.bar.fp)

    def compile_ended(self, seconds: float) -> None:
        """A compile of ``seconds`` ended: the rate and the time left exclude it (tqdm's
        clock restarts from its last update)."""
        if not self.bar.disable:
            self.bar.unpause()

    def __enter__(self) -> RunProgress:
        return self

    def __exit__(self, *exc: object) -> None:
        self.bar.close()
