"""Where kinsim keeps what it computes once for many processes: a user cache folder.

``$XDG_CACHE_HOME/kinsim`` (default ``~/.cache/kinsim``): numba's compiled kernels
(``numba/``, set in :mod:`kinsim`) and the scenarios' default workspace maps (``maps/``,
:mod:`kinsim.workspace.stored`). Everything there can be deleted at any time; it is built
again when needed.
"""

from __future__ import annotations

import os
from pathlib import Path


def cache_folder(*parts: str) -> Path:
    """``$XDG_CACHE_HOME/kinsim/<parts>`` (``~/.cache`` where the variable is unset),
    read when called; not created."""
    home = os.environ.get("XDG_CACHE_HOME") or os.path.expanduser("~/.cache")
    return Path(home, "kinsim", *parts)
