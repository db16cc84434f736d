"""Where models are found: the built-in catalog, the user's ``./models/``, ``$KINSIM_MODELS``.

A model is ``<folder>/<name>/<name>.toml``, each with a ``kind``: serial robots and closed
chains live side by side (:data:`kinsim.model.modelfile.MODEL_KINDS`). A *name* is looked
up in one order, by :func:`model_path` and nothing else: the built-in models
(:func:`models_root`), then ``./models/<name>/`` of the current folder (where
``kinsim import`` writes), then ``<folder>/<name>/`` of each folder of ``$KINSIM_MODELS``
(``os.pathsep``-separated); the first found wins, so a built-in name always means the
built-in model. A path (the ``.toml`` file, or a folder holding ``<folder>.toml``) is
taken as it is. A URDF or MJCF path is a description, not a model: the error says how to
import it (this layer cannot compile one; :mod:`kinsim.physics.importer` does).
"""

from __future__ import annotations

import os
import stat
import tomllib
from pathlib import Path

from kinsim.errors import ModelFileError, UnknownRobotError
from kinsim.model.bounds import name_problem
from kinsim.model.dh import DHTable
from kinsim.model.fields import Fields, probe
from kinsim.model.fivebar import FiveBar
from kinsim.model.modelfile import Model, read_model
from kinsim.model.quadruped import Quadruped

SERIAL = "serial"
"""The ``kind`` of a DH-table model."""


MODELS_ENV = "KINSIM_MODELS"
"""Environment variable: more folders of models (``os.pathsep``-separated), searched by name
after the built-in models and ``./models/``."""

LOCAL_MODELS = "models"
"""The folder of the current folder searched after the built-in models; ``kinsim import``
writes there by default."""

DESCRIPTION_SUFFIXES = (".urdf", ".xml")
"""Suffixes of robot descriptions (URDF, MJCF): imported, not loaded, see :func:`model_path`."""


def models_root() -> Path:
    """Folder holding the built-in models: ``models/`` of the source tree (or of the wheel)."""
    package = Path(__file__).resolve().parent.parent
    for candidate in (package.parent / "models", package / "_models"):
        if candidate.is_dir():
            return candidate
    return package.parent / "models"


def local_models() -> Path | None:
    """``./models`` of the current folder, absolute; ``None`` when the current folder is
    gone (removed under the process)."""
    try:
        return Path.cwd() / LOCAL_MODELS
    except OSError:
        return None


def _places() -> list[tuple[Path, str]]:
    """:func:`search_folders`, each with where it comes from, in words."""
    out = [(models_root(), "built-in")]
    local = local_models()
    if local is not None and not _same(local, models_root()):  # run from a kinsim checkout
        out.append((local, f"./{LOCAL_MODELS}"))
    entries = os.environ.get(MODELS_ENV, "").split(os.pathsep)
    return out + [(Path(e), f"${MODELS_ENV}") for e in entries if e]


def _same(a: Path, b: Path) -> bool:
    try:
        return a.resolve() == b.resolve()
    except OSError:
        return False


def search_folders() -> list[Path]:
    """The folders searched for a model by name, in order: the built-in models,
    ``./models`` of the current folder, then each folder of ``$KINSIM_MODELS``."""
    return [folder for folder, _ in _places()]


def is_model_name(text: str) -> bool:
    """``text`` is looked up as a model's name: a valid name, not a path, not a file name
    with a model or description suffix."""
    return not name_problem(text) and not text.lower().endswith((".toml", *DESCRIPTION_SUFFIXES))


def find_by_name(name: str) -> Path | None:
    """The model file of ``name`` in the first of :func:`search_folders` that holds
    ``<name>/<name>.toml``, or ``None``."""
    if not is_model_name(name):
        return None
    for folder in search_folders():
        path = folder / name / f"{name}.toml"
        if probe(path, "is_file"):
            return path
    return None


def found_models() -> dict[str, Path]:
    """Every model a name finds, and its file: the built-in ones first, then those of
    ``./models`` and of ``$KINSIM_MODELS`` that no earlier folder shadows, each folder's
    sorted by name."""
    out: dict[str, Path] = {}
    for folder in search_folders():
        if not probe(folder, "is_dir"):
            continue
        try:
            subs = sorted(folder.iterdir())
        except OSError:
            continue  # an unreadable folder holds nothing a name can find
        for sub in subs:
            path = sub / f"{sub.name}.toml"
            if sub.name not in out and is_model_name(sub.name) and probe(path, "is_file"):
                out[sub.name] = path
    return out


def searched(name: str) -> str:
    """Where a name was looked for, in words (for the error of an unknown name)."""
    places = _places()
    shown = ", ".join(f"{folder} ({what})" for folder, what in places)
    unset = "" if places[-1][1] == f"${MODELS_ENV}" else f"; ${MODELS_ENV} is not set"
    return f"looked for {name}/{name}.toml in {shown}{unset}"


def _description_error(path: Path) -> ModelFileError:
    """A URDF or MJCF given where a model file is expected: how to import it."""
    beside = path.with_suffix(".toml")
    if path.suffix.lower() == ".xml" and probe(beside, "is_file"):
        return ModelFileError(
            path, "", f"the MJCF kinsim generates from {beside}: expected that model file"
        )
    kind = "a URDF" if path.suffix.lower() == ".urdf" else "an MJCF (robot description)"
    stem = path.stem if is_model_name(path.stem) else "arm"
    return ModelFileError(
        path,
        "",
        f"{kind}, not a kinsim model file (.toml): run `kinsim import {path} --name {stem}`, "
        f"then use the name {stem!r} (load_robot({stem!r})) from this folder; in Python, "
        f"kinsim.load_description_robot({str(path)!r}) imports it in memory",
    )


_KINDS: dict[Path, tuple[int, int, str]] = {}  # a model file's mtime, size and kind


def builtin_models() -> dict[str, str]:
    """Built-in model names (of :func:`models_root` only) and their ``kind``, sorted by
    name. A file's kind is read again only when the file changed (its modification time
    or size): a sweep asks for every variant (~0.6 ms a file to parse)."""
    root = models_root()
    if not probe(root, "is_dir"):
        return {}
    out = {}
    for folder in sorted(root.iterdir()):
        path = folder / f"{folder.name}.toml"
        try:
            st = path.stat()
        except OSError:
            continue
        if not stat.S_ISREG(st.st_mode):
            continue
        seen = _KINDS.get(path)
        if seen is not None and seen[:2] == (st.st_mtime_ns, st.st_size):
            out[folder.name] = seen[2]
            continue
        try:
            kind = str(tomllib.loads(path.read_text(encoding="utf-8")).get("kind", SERIAL))
        except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError):
            kind = SERIAL  # reading it properly reports the problem
        _KINDS[path] = (st.st_mtime_ns, st.st_size, kind)
        out[folder.name] = kind
    return out


def builtin_robot_names() -> list[str]:
    """Names of the built-in serial robots."""
    return [n for n, kind in builtin_models().items() if kind == SERIAL]


def builtin_linkage_names() -> list[str]:
    """Names of the built-in closed chains (five-bar, quadruped)."""
    return [n for n, kind in builtin_models().items() if kind != SERIAL]


def model_path(
    name_or_path: str | Path, known: list[str] | None = None, relative_to: Path | None = None
) -> Path:
    """The model file of a name (see the module for the search order), a ``.toml`` path,
    or a folder holding ``<folder>.toml``; every model a name or path can mean is found here.

    Args:
        name_or_path: A name, or a path.
        known: The names an error lists (default: every built-in).
        relative_to: The folder a relative path is relative to (a scenario's folder;
            default: the current folder). Names are searched as always.

    Raises:
        UnknownRobotError: none of these; it lists ``known`` and where it looked.
        ModelFileError: a URDF or MJCF file, with how to import it.
    """
    text = str(name_or_path)
    found = find_by_name(text)
    if found is not None:
        return found
    path = Path(text)
    if relative_to is not None and not path.is_absolute():
        path = relative_to / path
    if probe(path, "is_dir") and probe(path / f"{path.name}.toml", "is_file"):
        return path / f"{path.name}.toml"
    if path.suffix.lower() in DESCRIPTION_SUFFIXES and probe(path, "is_file"):
        raise _description_error(path)
    if path.suffix == ".toml" or probe(path):
        return path
    names = list(builtin_models()) if known is None else known
    raise UnknownRobotError(text, names, searched(text) if is_model_name(text) else "")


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
            "or the path of a linkage model .toml file"
            + (f"; {searched(str(name_or_path))}" if is_model_name(str(name_or_path)) else ""),
        ) from None
    if isinstance(model, DHTable):
        raise ModelFileError(path, "kind", "expected 'fivebar' or 'quadruped', got 'serial'")
    return model
