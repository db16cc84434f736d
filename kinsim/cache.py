"""Where kinsim keeps what it computes once for many processes: a user cache folder.

``$XDG_CACHE_HOME/kinsim`` (default ``~/.cache/kinsim``): numba's compiled kernels
(``numba/``, set in :mod:`kinsim`), the scenarios' default workspace maps (``maps/``,
:mod:`kinsim.workspace.stored`) and the generated MuJoCo models' text (``models/``,
:mod:`kinsim.physics.stored`). Everything there can be deleted at any time; it is built
again when needed.

:class:`Store` is the one rule for what is kept there: a value is a function of what it
is made from and of kinsim's code, so it is kept under a digest of both (the code as the
bytes of every kinsim source file: a changed kinsim never reads an older value). A cache,
never a source of truth: a file that cannot be read, unpickled or is of another type is
built again and replaced, a folder that cannot be written leaves the value in memory only,
and at most ``kept`` files stay, the least recently used going first. The files are
pickles, read from the user's own cache folder only, as numba's kernels beside them.
"""

from __future__ import annotations

import hashlib
import os
import pickle
import tempfile
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Generic, TypeVar

_T = TypeVar("_T")
_code: list[bytes] = []


def cache_folder(*parts: str) -> Path:
    """``$XDG_CACHE_HOME/kinsim/<parts>`` (``~/.cache`` where the variable is unset),
    read when called; not created."""
    home = os.environ.get("XDG_CACHE_HOME") or os.path.expanduser("~/.cache")
    return Path(home, "kinsim", *parts)


def code_digest() -> bytes:
    """A digest of every kinsim source file, its version among them (once a process,
    ~10 ms)."""
    if not _code:
        h = hashlib.sha256()
        root = Path(__file__).resolve().parent
        for path in sorted(root.rglob("*.py")):
            h.update(str(path.relative_to(root)).encode())
            h.update(path.read_bytes())
        _code.append(h.digest())
    return _code[0]


class Store(Generic[_T]):
    """Values of one type kept in ``<cache>/<folder>/`` (see the module).

    Args:
        folder: The cache's sub-folder.
        kind: The type of the values; a file holding anything else is built again.
        fmt: Names the values' format in every digest (change it when their meaning
            changes without a change to kinsim's code).
        kept: Files kept in the folder at most.
    """

    def __init__(self, folder: str, kind: type[_T], fmt: bytes, kept: int) -> None:
        self.folder, self.kind, self.fmt, self.kept = folder, kind, fmt, kept

    def file(self, name: str, parts: Iterable[bytes]) -> Path:
        """The file of the value made from ``parts`` (``name``: the start of its file
        name, for whoever looks in the folder)."""
        h = hashlib.sha256(self.fmt)
        for part in (code_digest(), *parts):
            h.update(len(part).to_bytes(8, "little"))
            h.update(part)
        return cache_folder(self.folder) / f"{name[:40]}-{h.hexdigest()[:32]}.pkl"

    def get(self, path: Path | None, build: Callable[[], _T]) -> _T:
        """The value kept in ``path``, else ``build()``, kept there for next time
        (``path`` None: built, not kept)."""
        if path is None:
            return build()
        try:
            with path.open("rb") as f:
                found = pickle.load(f)
            if isinstance(found, self.kind):
                os.utime(path)  # recently used
                return found
        except Exception:
            pass
        value = build()
        self._keep(path, value)
        return value

    def _keep(self, path: Path, value: object) -> None:
        """Write ``value`` to ``path`` whole or not at all, then drop the oldest files."""
        try:
            path.parent.mkdir(parents=True, exist_ok=True)
            fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=".tmp-", suffix=".pkl")
            try:
                with os.fdopen(fd, "wb") as f:
                    pickle.dump(value, f, protocol=pickle.HIGHEST_PROTOCOL)
                os.replace(tmp, path)
            except BaseException:
                Path(tmp).unlink(missing_ok=True)
                raise
            kept = sorted(path.parent.glob("*.pkl"), key=_mtime, reverse=True)
            for old in kept[self.kept :]:
                old.unlink(missing_ok=True)
        except OSError:
            return  # a full disk, a read-only home: the value stays in memory only


def _mtime(path: Path) -> float:
    try:
        return path.stat().st_mtime
    except OSError:  # removed meanwhile by another process
        return 0.0
