"""The default workspace maps, kept on disk between processes.

A scenario run that misses targets says where its path leaves the workspace, and a
recording draws the workspace under its path: both against the mechanism's default map
(:func:`kinsim.workspace.build.default_map`), a million joint-space samples for a serial
arm, ~1.6 s of CPU for the PUMA 560, which every ``kinsim run`` paid again. The map is
a function of the model, its sample count and seed, and kinsim's code: it is kept in
``<cache>/maps/`` (:func:`kinsim.cache.cache_folder`) under a digest of all four (the
code as the bytes of every kinsim source file, so a changed kinsim never reads an older
map), and read back instead (~1 ms).

A cache, never a source of truth (:class:`kinsim.cache.Store`: a damaged file is built
again, an unwritable folder keeps the map in memory only, at most :data:`KEPT` maps stay),
and only mechanisms whose whole model is its text are kept
(:attr:`~kinsim.model.mechanism.Mechanism.model_text`: a serial robot's DH table, a
five-bar's or a quadruped's dimensions; not a user's IK function).
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

from kinsim.cache import Store
from kinsim.model.mechanism import Mechanism
from kinsim.workspace.map import WorkspaceMap

KEPT = 32
"""Maps kept in the cache folder (~1 MB each)."""
MAPS = Store("maps", WorkspaceMap, b"kinsim workspace map 1", KEPT)
"""Where they are kept."""


def map_file(mech: Mechanism, samples: int | None, seed: int) -> Path | None:
    """Where the map of ``mech`` with ``samples`` and ``seed`` is kept, or None where it
    is not (see the module)."""
    text = mech.model_text
    if text is None:
        return None
    return MAPS.file(mech.name, (text.encode(), repr((samples, seed)).encode()))


def stored_map(
    mech: Mechanism, samples: int | None, seed: int, build: Callable[[], WorkspaceMap]
) -> WorkspaceMap:
    """The map kept for ``mech``, ``samples`` and ``seed``, or ``build()`` kept for next
    time (see the module)."""
    return MAPS.get(map_file(mech, samples, seed), build)
