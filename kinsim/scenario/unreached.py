"""The unreached samples of a streamed run, kept for the workspace-crossing report
(:func:`kinsim.workspace.crossing.crossing_notes`) without keeping the whole path.

The report needs the two samples on either side of every change between reached and
unreached, and the unreached samples themselves (it measures the farthest of them): a
path cut to exactly those samples, in order, gives the report of the whole path. Beyond
:data:`MAX_KEPT` unreached samples only those at changes are added (the farthest is then
sought among the first ones).
"""

from __future__ import annotations

import numpy as np

from kinsim.model.mechanism import Mechanism
from kinsim.model.transforms import FloatArray

MAX_KEPT = 1_000_000
"""Unreached samples kept for the farthest-target search (24 MB of points)."""


class Unreached:
    """Gathers, piece by piece, the samples the crossing report looks at."""

    def __init__(self) -> None:
        self._parts: list[tuple[FloatArray, FloatArray, np.ndarray]] = []
        self._last: tuple[float, FloatArray, bool, bool] | None = None  # t, p, u, kept
        self._kept = 0
        self.any = False

    def add(self, time: FloatArray, points: FloatArray, unreached: np.ndarray) -> None:
        """The next samples: times ``(n,)`` [s], world targets ``(n, 3)`` [m], unreached."""
        n = len(time)
        if not n:
            return
        u = np.asarray(unreached, dtype=bool)
        self.any |= bool(u.any())
        keep = u.copy()
        if self._kept >= MAX_KEPT:
            keep[:] = False
        flips = np.flatnonzero(u[1:] != u[:-1]) + 1
        keep[flips] = True
        keep[flips - 1] = True
        if self._last is not None and self._last[2] != bool(u[0]):
            keep[0] = True
            t, p, lu, kept = self._last
            if not kept:
                self._parts.append((np.array([t]), p[None], np.array([lu])))
        if keep.any():
            self._parts.append((time[keep], points[keep], u[keep]))
            self._kept += int(u[keep].sum())
        self._last = (float(time[-1]), points[-1].copy(), bool(u[-1]), bool(keep[-1]))

    def notes(self, mechanism: Mechanism) -> tuple[str, ...]:
        """The crossing report against ``mechanism``'s workspace map; empty when every
        sample was reached."""
        if not self.any:
            return ()
        # Imported here: a map is built (or loaded) only for a run that missed targets.
        from kinsim.workspace.build import default_map
        from kinsim.workspace.crossing import crossing_notes

        time = np.concatenate([p[0] for p in self._parts])
        points = np.concatenate([p[1] for p in self._parts])
        unreached = np.concatenate([p[2] for p in self._parts])
        return crossing_notes(default_map(mechanism), time, points, unreached)
