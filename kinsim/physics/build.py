"""The committed model files: ``models/<name>/<name>.xml`` and ``scene.xml``, regenerated
from their model ``.toml`` files, or checked against them (``kinsim build --check``)."""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path

from kinsim.errors import BuildCheckError, ModelFileError
from kinsim.ik.robot import load_mechanism
from kinsim.model.catalog import builtin_models, model_path
from kinsim.physics.rigs import rig_for


@dataclass(frozen=True)
class BuildResult:
    """One generated file.

    Attributes:
        path: Where it lives.
        changed: The committed file differed (or was missing) before this build.
        seconds: Time to generate the model text [s].
    """

    path: Path
    changed: bool
    seconds: float


def build(names: list[str] | None = None, check: bool = False) -> list[BuildResult]:
    """Regenerate ``models/<name>/<name>.xml`` and ``scene.xml``.

    Args:
        names: Built-in model names; ``None`` or empty means all.
        check: Write nothing; raise :class:`~kinsim.errors.BuildCheckError` naming every
            stale file.

    Returns:
        One result per file.
    """
    results = []
    for name in list(names) if names else list(builtin_models()):
        start = time.perf_counter()
        mechanism = load_mechanism(name)
        rig = rig_for(mechanism)
        folder = model_path(name).parent
        texts = {
            folder / f"{mechanism.name}.xml": rig.model_xml(),
            folder / "scene.xml": rig.scene_xml(),
        }
        for path in texts:
            # Names are checked at loading; this keeps the output inside the model's folder.
            if path.resolve().parent != folder.resolve():
                raise ModelFileError(path, "name", f"expected a file inside {folder}")
        elapsed = time.perf_counter() - start
        for path, text in texts.items():
            old = path.read_text() if path.exists() else None
            changed = old != text
            if changed and not check:
                path.write_text(text)
            results.append(BuildResult(path, changed, elapsed))
    if check:
        stale = [r.path for r in results if r.changed]
        if stale:
            raise BuildCheckError(stale)
    return results
