"""``kinsim import``: a URDF or MJCF serial chain as a kinsim model, proven by MuJoCo.

:func:`import_robot` compiles the file with MuJoCo (:mod:`kinsim.physics.description`),
picks the chain from the base to the tip, reads every joint's axis line at the file's
zero configuration, turns them into DH rows (:func:`kinsim.model.from_axes.dh_from_axes`),
writes the model file's text and reads it back with kinsim's own loader, then compares FK
of that table with MuJoCo's FK of the original file at random configurations: the
certificate. :func:`write_import` writes ``<models>/<name>/<name>.toml``, its MJCF and its
scene only when the certificate passed.

Joint limits: a revolute joint's range as the file gives it (clipped to
:data:`~kinsim.model.bounds.MAX_JOINT_ANGLE`, with a note); a continuous (unlimited)
revolute joint gets -180..180 deg, which covers every angle (kinsim's IK wraps angles by
2 pi); an unlimited prismatic joint is refused (kinsim needs its stroke). Fixed joints
are folded into the frames; the tip is the tool frame. Names that are not valid kinsim
names (:func:`kinsim.model.bounds.name_problem`) become ``_`` where they break the rules.
"""

from __future__ import annotations

import hashlib
import math
import os
import re
import tomllib
from dataclasses import dataclass
from pathlib import Path

from kinsim.errors import KinsimError, ParameterError
from kinsim.ik.robot import Robot
from kinsim.model.bounds import (
    MAX_CHECK_SAMPLES,
    MAX_JOINT_ANGLE,
    MAX_NAME,
    MIN_CERTIFICATE_SAMPLES,
    name_problem,
)
from kinsim.model.dh import Convention, DHTable, JointType
from kinsim.model.from_axes import AxisLine, dh_from_axes
from kinsim.model.model_text import model_text
from kinsim.model.modelfile import parse_model
from kinsim.model.transforms import FloatArray
from kinsim.physics.certificate import Certificate, certify
from kinsim.physics.description import (
    Chain,
    Description,
    find_chain,
    load_description,
    zero_axes,
)
from kinsim.physics.engine import mujoco
from kinsim.physics.rigs import rig_for
from kinsim.version import __version__


@dataclass(frozen=True)
class Imported:
    """A chain of a description as a kinsim model, and its certificate.

    Attributes:
        table: The DH table, as kinsim's loader reads it back from ``text``.
        text: The model file's text.
        certificate: FK of ``table`` against MuJoCo's FK of the file.
        source: The file.
        kind: ``"urdf"`` or ``"mjcf"``.
        chain: The base, the tip and the joints taken.
        joint_names: The file's names of the joints, base to tip.
        notes: What was decided on the way (continuous joints, renamed joints, ...).
    """

    table: DHTable
    text: str
    certificate: Certificate
    source: Path
    kind: str
    chain: Chain
    joint_names: tuple[str, ...]
    notes: tuple[str, ...]


def safe_name(text: str, fallback: str = "robot") -> str:
    """``text`` made a valid kinsim name: other characters become ``_``."""
    out = re.sub(r"[^A-Za-z0-9_.-]", "_", text)[:MAX_NAME]
    if not out or out[0] in ".-":
        out = (fallback + "_" + out)[:MAX_NAME] if out else fallback
    return out


def _limits(
    desc: Description, j: int, name: str, prismatic: bool, notes: list[str]
) -> tuple[float, float]:
    model = desc.model
    limited = bool(model.jnt_limited[j])
    lo, hi = (float(v) for v in model.jnt_range[j])
    if prismatic:
        if not limited:
            raise desc.fail(
                f"joint {name!r}", "a prismatic joint without limits; kinsim needs its stroke"
            )
        return lo, hi
    if not limited:
        notes.append(f"joint {name}: continuous, given limits -180..180 deg (every angle)")
        return -math.pi, math.pi
    if max(abs(lo), abs(hi)) > MAX_JOINT_ANGLE:
        notes.append(
            f"joint {name}: range {math.degrees(lo):.6g}..{math.degrees(hi):.6g} deg "
            "clipped to -720..720 deg"
        )
        # One ulp inside, so that the file's degrees read back within the bound.
        edge = math.nextafter(MAX_JOINT_ANGLE, 0.0)
        lo, hi = max(lo, -edge), min(hi, edge)
    return lo, hi


def _axis_lines(
    desc: Description, chain: Chain, notes: list[str]
) -> tuple[list[AxisLine], FloatArray]:
    """The chain's axis lines and ``base_T_tip`` at the file's zero configuration."""
    model = desc.model
    anchors, axes, base_T_tip = zero_axes(desc, chain)
    lines, used = [], set()
    for k, j in enumerate(chain.joints):
        raw = str(mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_JOINT, j) or f"joint{k + 1}")
        shown = raw if raw.isprintable() else ascii(raw)
        prismatic = int(model.jnt_type[j]) == int(mujoco.mjtJoint.mjJNT_SLIDE)
        lo, hi = _limits(desc, j, shown, prismatic, notes)
        name = safe_name(raw, f"joint{k + 1}")
        while name in used:
            name = safe_name(f"{name[: MAX_NAME - 3]}_{k + 1}")
        if name != raw:
            notes.append(f"joint {shown} named {name}")
        used.add(name)
        lines.append(
            AxisLine(
                JointType.PRISMATIC if prismatic else JointType.REVOLUTE,
                tuple(float(v) for v in anchors[k]),  # type: ignore[arg-type]
                tuple(float(v) for v in axes[k]),  # type: ignore[arg-type]
                lo,
                hi,
                name,
            )
        )
    return lines, base_T_tip


def _digest(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()[:16]


def import_robot(
    path: str | Path,
    *,
    base: str | None = None,
    tip: str | None = None,
    convention: str = "modified",
    name: str | None = None,
    samples: int = MIN_CERTIFICATE_SAMPLES,
    seed: int = 0,
) -> Imported:
    """A URDF or MJCF chain as a kinsim model, with its certificate (see the module).

    Args:
        path: The URDF or MJCF file.
        base: Base link or body (default: the world, i.e. the file's root frame).
        tip: Tip link, body or site (default: the end of the one chain of joints).
        convention: ``"modified"`` or ``"standard"``.
        name: The model's name (default: the file's robot or model name).
        samples: Random configurations of the certificate (at least 10,000).
        seed: Their seed.

    Raises:
        ModelFileError: the file cannot be compiled, or its chain cannot be a DH table.
        ParameterError: an argument out of range.
    """
    if not MIN_CERTIFICATE_SAMPLES <= samples <= MAX_CHECK_SAMPLES:
        raise ParameterError(
            "--samples",
            f"expected {MIN_CERTIFICATE_SAMPLES:,} to {MAX_CHECK_SAMPLES:,}, got {samples:,}",
        )
    if convention not in [c.value for c in Convention]:
        raise ParameterError(
            "--convention", f"expected 'modified' or 'standard', got {convention!r}"
        )
    if name is not None and name_problem(name):
        raise ParameterError("--name", name_problem(name))
    desc = load_description(path)
    chain = find_chain(desc, base, tip)
    notes: list[str] = []
    lines, base_T_tip = _axis_lines(desc, chain, notes)
    model_name = name or safe_name(desc.name or desc.path.stem)
    src = desc.path.name if desc.path.name.isprintable() else ascii(desc.path.name)
    description = f"imported from {src} ({desc.kind.upper()}): {chain.base} -> {chain.tip}"
    try:
        table = dh_from_axes(model_name, lines, base_T_tip, convention, description[:2000])
    except ParameterError as exc:
        raise desc.fail("", f"the chain does not fit a kinsim model: {exc}") from None
    comments = [
        f"Imported by `kinsim import` (kinsim {__version__}) from {desc.path.name!a}",
        f"(sha256 {_digest(desc.path)}), {desc.kind.upper()}: base {chain.base!a}, tip "
        f"{chain.tip!a}.",
        "DH rows from the joint axes at the file's zero configuration; the file's zero is",
        "the DH zero. Kinematics only: lengths and joints, no meshes or masses.",
    ]
    sources = [f"{src} ({desc.kind.upper()}, sha256 {_digest(desc.path)})"]
    text = model_text(table, comments=comments, sources=sources)
    try:
        table = parse_model(tomllib.loads(text), f"{model_name}.toml")
    except KinsimError as exc:  # pragma: no cover - model_text writes what parse_model reads
        raise desc.fail("", f"the table does not read back: {exc}") from None
    cert = certify(desc, chain, Robot(table), samples, seed)
    comments.append(
        f"Certificate: {cert.samples} random configurations, FK against MuJoCo's FK of the "
        f"file: max {cert.position_error:.3g} m, {cert.rotation_error:.3g} rad."
    )
    text = model_text(table, comments=comments, sources=sources)
    names = tuple(
        str(mujoco.mj_id2name(desc.model, mujoco.mjtObj.mjOBJ_JOINT, j)) for j in chain.joints
    )
    return Imported(table, text, cert, desc.path, desc.kind, chain, names, tuple(notes))


def write_import(imported: Imported, models: str | Path, force: bool = False) -> list[Path]:
    """Write ``<models>/<name>/<name>.toml``, ``<name>.xml`` and ``scene.xml``.

    Raises:
        ParameterError: the certificate failed (nothing is written), the folder already
            holds a model and ``force`` is False, or the folder cannot be written.
    """
    if not imported.certificate.passed:
        raise ParameterError("certificate", "the certificate failed; nothing is written")
    name = imported.table.name
    folder = Path(models) / name
    target = folder / f"{name}.toml"
    if target.exists() and not force:
        raise ParameterError(
            "--name", f"{folder} already holds a model; choose another --name or pass --force"
        )
    rig = rig_for(Robot(imported.table, source=target))
    texts = {target: imported.text, folder / f"{name}.xml": rig.model_xml()}
    texts[folder / "scene.xml"] = rig.scene_xml()
    try:
        folder.mkdir(parents=True, exist_ok=True)
        for path, text in texts.items():
            tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
            tmp.write_text(text, encoding="utf-8")
            os.replace(tmp, path)
    except OSError as exc:
        raise ParameterError("--models", f"cannot write {folder} ({exc.strerror or exc})") from None
    return list(texts)
