"""The generated MuJoCo models' text, kept on disk between processes.

Writing a mechanism's MJCF through ``dm_control.mjcf`` takes ~50-80 ms (a PUMA 560 with
its servos, dress and obstacles: ~55 ms to build the elements, ~20 to print them), where
MuJoCo compiles the text in ~2 ms: most of a short run's start, paid again by every
``kinsim run``, every worker of ``-j`` and of a sweep. The text is a function of the
mechanism's model, the settings, the obstacles, kinsim's code and the versions of MuJoCo
(a servo's gains come from a compiled inertia), dm_control (which prints it) and numpy:
it is kept in ``<cache>/models/`` under a digest of them all
(:class:`kinsim.cache.Store`: a damaged file is written again, an unwritable folder
keeps nothing) with what the builder says of it (its servos' joints and the inertias
they were tuned for), and read back instead (~0.3 ms). Only mechanisms whose whole model
is their text are kept (:attr:`~kinsim.model.mechanism.Mechanism.model_text`); the kind
(its class) is part of the key, since each kind's rig builds its own model.
"""

from __future__ import annotations

import importlib.metadata
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from kinsim.cache import Store
from kinsim.model.mechanism import Mechanism, kind_name
from kinsim.physics.engine import mujoco
from kinsim.physics.settings import Obstacle, SimSettings


@dataclass(frozen=True)
class ModelText:
    """A generated model: its MJCF text, and its servos' joints and the inertia each
    servo was tuned for (:class:`kinsim.physics.xml.Servos`)."""

    xml: str
    joints: tuple[str, ...]
    inertia: tuple[float, ...]


KEPT = 64
"""Model texts kept in the cache folder (5-10 kB each)."""
MODELS = Store("models", ModelText, b"kinsim model text 1", KEPT)
"""Where they are kept."""
_dm_control: list[str] = []


def _libraries() -> str:
    """The versions of what writes and tunes the text (dm_control's read once a
    process: ~1 ms)."""
    if not _dm_control:
        _dm_control.append(importlib.metadata.version("dm_control"))
    return f"{mujoco.__version__} {_dm_control[0]} {np.__version__}"


def model_file(
    mech: Mechanism, settings: SimSettings, obstacles: Sequence[Obstacle]
) -> Path | None:
    """Where the text of ``mech`` under ``settings`` with ``obstacles`` is kept, or None
    where it is not (see the module)."""
    text = mech.model_text
    if text is None:
        return None
    parts = (_libraries(), kind_name(mech), text, repr(settings), repr(tuple(obstacles)))
    return MODELS.file(mech.name, [p.encode() for p in parts])


def stored_text(
    mech: Mechanism,
    settings: SimSettings,
    obstacles: Sequence[Obstacle],
    build: Callable[[], ModelText],
) -> ModelText:
    """The text kept for ``mech``, ``settings`` and ``obstacles``, or ``build()`` kept for
    next time (see the module)."""
    return MODELS.get(model_file(mech, settings, obstacles), build)
