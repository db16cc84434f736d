"""The default workspace maps, kept on disk between processes.

A scenario run that misses targets says where its path leaves the workspace, and a
recording draws the workspace under its path: both against the mechanism's default map
(:func:`kinsim.workspace.build.default_map`), a million joint-space samples for a serial
arm, ~1.6 s of CPU for the PUMA 560, which every ``kinsim run`` paid again. The map is
a function of the model, its sample count and seed, and kinsim's code: it is kept in
``<cache>/maps/`` (:func:`kinsim.cache.cache_folder`) under a digest of all four (the
code as the bytes of every kinsim source file, so a changed kinsim never reads an older
map), and read back instead (~1 ms).

A cache, never a source of truth: a file that cannot be read or unpickled is built again
and replaced, a folder that cannot be written leaves the map in memory only, and only
mechanisms whose whole model is its text are kept
(:attr:`~kinsim.model.mechanism.Mechanism.model_text`: a serial robot's DH table, a
five-bar's or a quadruped's dimensions; not a user's IK function). At most
:data:`KEPT` maps stay; the least recently used go first. The files are pickles, read
from the user's own cache folder only, as numba's compiled kernels beside them.
"""

from __future__ import annotations

import hashlib
import os
import pickle
import tempfile
from collections.abc import Callable
from pathlib import Path

from kinsim.cache import cache_folder
from kinsim.model.mechanism import Mechanism
from kinsim.version import __version__
from kinsim.workspace.map import WorkspaceMap

KEPT = 32
"""Maps kept in the cache folder (~1 MB each)."""
_FORMAT = b"kinsim workspace map 1"
_code: list[bytes] = []


def _code_digest() -> bytes:
    """A digest of every kinsim source file (once a process, ~10 ms)."""
    if not _code:
        h = hashlib.sha256()
        root = Path(__file__).resolve().parents[1]
        for path in sorted(root.rglob("*.py")):
            h.update(str(path.relative_to(root)).encode())
            h.update(path.read_bytes())
        _code.append(h.digest())
    return _code[0]


def map_file(mech: Mechanism, samples: int | None, seed: int) -> Path | None:
    """Where the map of ``mech`` with ``samples`` and ``seed`` is kept, or None where it
    is not (see the module)."""
    text = mech.model_text
    if text is None:
        return None
    h = hashlib.sha256(_FORMAT)
    for part in (
        __version__.encode(),
        _code_digest(),
        text.encode(),
        repr((samples, seed)).encode(),
    ):
        h.update(len(part).to_bytes(8, "little"))
        h.update(part)
    return cache_folder("maps") / f"{mech.name[:40]}-{h.hexdigest()[:32]}.pkl"


def stored_map(
    mech: Mechanism, samples: int | None, seed: int, build: Callable[[], WorkspaceMap]
) -> WorkspaceMap:
    """The map kept for ``mech``, ``samples`` and ``seed``, or ``build()`` kept for next
    time (see the module)."""
    path = map_file(mech, samples, seed)
    if path is None:
        return build()
    try:
        with path.open("rb") as f:
            found = pickle.load(f)
        if isinstance(found, WorkspaceMap):
            os.utime(path)  # recently used
            return found
    except Exception:
        pass
    wmap = build()
    _keep(path, wmap)
    return wmap


def _keep(path: Path, wmap: WorkspaceMap) -> None:
    """Write ``wmap`` to ``path`` whole or not at all, then drop the oldest maps."""
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=".tmp-", suffix=".pkl")
        try:
            with os.fdopen(fd, "wb") as f:
                pickle.dump(wmap, f, protocol=pickle.HIGHEST_PROTOCOL)
            os.replace(tmp, path)
        except BaseException:
            Path(tmp).unlink(missing_ok=True)
            raise
        kept = sorted(path.parent.glob("*.pkl"), key=lambda p: p.stat().st_mtime, reverse=True)
        for old in kept[KEPT:]:
            old.unlink(missing_ok=True)
    except OSError:
        return  # a full disk, a read-only home: the map stays in memory only
