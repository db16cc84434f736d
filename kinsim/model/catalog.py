"""The one catalog of built-in models: ``models/<name>/<name>.toml``, each with a ``kind``.

Serial robots and closed chains live side by side; the ``kind`` of each file says which
it is (:data:`kinsim.model.modelfile.MODEL_KINDS`). Anywhere a model is asked for, a
built-in name, the path of a model ``.toml`` file, or a folder holding ``<folder>.toml``
will do.
"""

from __future__ import annotations

import os
import tomllib
from pathlib import Path

from kinsim.errors import ModelFileError, UnknownRobotError
from kinsim.model.dh import DHTable
from kinsim.model.fields import Fields, probe
from kinsim.model.fivebar import FiveBar
from kinsim.model.modelfile import Model, read_model
from kinsim.model.quadruped import Quadruped

SERIAL = "serial"
"""The ``kind`` of a DH-table model."""


MODELS_ENV = "KINSIM_MODELS"
"""Environment variable naming another folder of built-in models (a catalog of one's own)."""


def models_root() -> Path:
    """Folder holding the built-in models: ``$KINSIM_MODELS`` if set, else ``models/`` of
    the source tree (or of the wheel)."""
    own = os.environ.get(MODELS_ENV)
    if own:
        return Path(own)
    package = Path(__file__).resolve().parent.parent
    for candidate in (package.parent / "models", package / "_models"):
        if candidate.is_dir():
            return candidate
    return package.parent / "models"


def builtin_models() -> dict[str, str]:
    """Built-in model names and their ``kind``, sorted by name."""
    root = models_root()
    if not probe(root, "is_dir"):
        return {}
    out = {}
    for folder in sorted(root.iterdir()):
        path = folder / f"{folder.name}.toml"
        if path.is_file():
            try:
                kind = tomllib.loads(path.read_text(encoding="utf-8")).get("kind", SERIAL)
            except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError):
                kind = SERIAL  # reading it properly reports the problem
            out[folder.name] = str(kind)
    return out


def builtin_robot_names() -> list[str]:
    """Names of the built-in serial robots."""
    return [n for n, kind in builtin_models().items() if kind == SERIAL]


def builtin_linkage_names() -> list[str]:
    """Names of the built-in closed chains (five-bar, quadruped)."""
    return [n for n, kind in builtin_models().items() if kind != SERIAL]


def model_path(name_or_path: str | Path, known: list[str] | None = None) -> Path:
    """The model file of a built-in name, a ``.toml`` path, or a folder holding
    ``<folder>.toml``.

    Raises:
        UnknownRobotError: none of these; it lists ``known`` (default: every built-in).
    """
    text = str(name_or_path)
    if text in builtin_models():
        return models_root() / text / f"{text}.toml"
    path = Path(text)
    if probe(path, "is_dir") and probe(path / f"{path.name}.toml", "is_file"):
        return path / f"{path.name}.toml"
    if path.suffix == ".toml" or probe(path):
        return path
    raise UnknownRobotError(text, list(builtin_models()) if known is None else known)


def load_model(name_or_path: str | Path, known: list[str] | None = None) -> tuple[Model, Path]:
    """A model of any kind, and the file it came from (``known``: see :func:`model_path`)."""
    path = model_path(name_or_path, known)
    return read_model(path), path


def load_linkage(name_or_path: str | Path) -> FiveBar | Quadruped:
    """A built-in closed chain by name, or one from its model file (or its folder).

    Raises:
        ModelFileError: the file is missing, malformed, or not a closed chain.
    """
    try:
        model, path = load_model(name_or_path)
    except UnknownRobotError:
        raise Fields(name_or_path, ModelFileError).fail(
            "",
            f"no such linkage; expected a built-in name ({', '.join(builtin_linkage_names())}) "
            "or the path of a linkage model .toml file",
        ) from None
    if isinstance(model, DHTable):
        raise ModelFileError(path, "kind", "expected 'fivebar' or 'quadruped', got 'serial'")
    return model
