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

Dynamics (:func:`_links`): each moving link keeps the file's mass, centre of mass and
inertia as MuJoCo compiles them (``body_mass``, ``xipos``, ``ximat``, ``body_inertia`` at
the zero configuration), moved exactly into kinsim's modified-DH frame *k* of the link; the
bodies fixed to it (a flange, a ``*_link`` without a joint, the links past the tip) add
theirs (parallel-axis theorem); bodies moved by joints outside the chain are added where
the file's reference configuration puts them, with a note. The joints keep the file's
effort limit as ``torque`` (URDF ``effort``; MJCF ``actuatorfrcrange``, else the force
range of the actuators on the joint times their gear) and the URDF ``velocity``; 0 or
none means no limit.

Past the ~500-line guide on purpose: one path from a description file to a proven table
(the chain found, its axis lines, limits, dynamics, the certificate), whose steps share
the compiled description and its names.
"""

from __future__ import annotations

import contextlib
import hashlib
import math
import os
import re
import stat
import tomllib
import xml.etree.ElementTree as ET
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from kinsim.errors import KinsimError, ModelFileError, ParameterError
from kinsim.ik.robot import Robot
from kinsim.model.bounds import (
    MAX_CHECK_SAMPLES,
    MAX_DESCRIPTION_BYTES,
    MAX_DESCRIPTION_LINKS,
    MAX_JOINT_ANGLE,
    MAX_JOINT_EFFORT,
    MAX_JOINT_RATES,
    MAX_NAME,
    MIN_CERTIFICATE_SAMPLES,
    name_problem,
)
from kinsim.model.chain import SerialChain
from kinsim.model.dh import Convention, DHTable, JointType
from kinsim.model.dynamics import LinkInertia, inertia_tuple
from kinsim.model.from_axes import AxisLine, dh_from_axes
from kinsim.model.model_text import model_text
from kinsim.model.modelfile import parse_model
from kinsim.model.transforms import FloatArray
from kinsim.physics.certificate import Certificate, certify
from kinsim.physics.description import (
    Chain,
    Description,
    at_zero,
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
    if limited and not (math.isfinite(lo) and math.isfinite(hi) and lo <= hi):
        raise desc.fail(f"joint {name!a}", f"range {lo:g} {hi:g}: expected finite, lower <= upper")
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


_ELEMENT = re.compile(rb"<\s*(link|body)[\s/>]")


def _count_links(path: Path) -> None:
    """Refuse a file of more than :data:`MAX_DESCRIPTION_LINKS` links or bodies before
    MuJoCo compiles it (a 3,000-link chain took 85 s to fail there)."""
    try:
        st = path.stat()
        if not stat.S_ISREG(st.st_mode) or st.st_size > MAX_DESCRIPTION_BYTES:
            return  # load_description refuses it (a FIFO would block a read here)
        data = path.read_bytes()
    except (OSError, ValueError):
        return  # load_description says why
    n = sum(1 for _ in _ELEMENT.finditer(data))
    if n > MAX_DESCRIPTION_LINKS:
        raise ModelFileError(
            path, "", f"expected at most {MAX_DESCRIPTION_LINKS} links or bodies, got {n:,}"
        )


def _check_urdf_ranges(desc: Description) -> None:
    """A URDF joint's ``<limit lower upper>`` must be finite with lower <= upper: MuJoCo
    drops such a range silently and the joint would read as continuous."""
    try:
        root = ET.parse(desc.path).getroot()
    except (ET.ParseError, OSError, LookupError, ValueError):
        # MuJoCo's parser took it; Python's stricter one does not (a "--" inside a
        # comment, an encoding it does not know): MuJoCo's own reading of the limits,
        # proven against FK by the certificate, stands.
        return
    for joint in root.findall("joint"):
        limit = joint.find("limit")
        if limit is None or joint.attrib.get("type") not in ("revolute", "prismatic"):
            continue
        name = joint.attrib.get("name", "")
        values = {}
        for key in ("lower", "upper"):
            if key in limit.attrib:
                try:
                    values[key] = float(limit.attrib[key])
                except ValueError:
                    values[key] = math.nan
                if not math.isfinite(values[key]):
                    raise desc.fail(
                        f"joint {name!a}",
                        f"<limit {key}={limit.attrib[key]!a}>: expected a finite number",
                    )
        lo, hi = values.get("lower", 0.0), values.get("upper", 0.0)
        if lo > hi:
            raise desc.fail(
                f"joint {name!a}", f"<limit lower={lo:g} upper={hi:g}>: lower is above upper"
            )


def _urdf_joint_limits(path: Path) -> dict[str, tuple[float | None, float | None]]:
    """``{joint name: (effort, velocity)}`` of a URDF's ``<limit>`` elements (``None``
    where absent or unreadable); MuJoCo's compile keeps no velocity and drops effort 0."""
    try:
        root = ET.parse(path).getroot()
    except (ET.ParseError, OSError):  # pragma: no cover - MuJoCo has parsed it already
        return {}

    def number(element: ET.Element | None, key: str) -> float | None:
        try:
            return None if element is None else float(element.attrib[key])
        except (KeyError, ValueError):
            return None

    out = {}
    for joint in root.findall("joint"):  # not a <transmission>'s <joint>
        limit = joint.find("limit")
        out[joint.attrib.get("name", "")] = (number(limit, "effort"), number(limit, "velocity"))
    return out


def _mjcf_effort(model: Any, j: int) -> float | None:
    """A joint's torque limit in an MJCF: its ``actuatorfrcrange``, else the force range
    of the actuators on it times their gear (all of them limited), else ``None``."""
    if bool(model.jnt_actfrclimited[j]):
        lo, hi = (float(v) for v in model.jnt_actfrcrange[j])
        return min(-lo, hi)
    total, found = 0.0, False
    for a in range(model.nu):
        if int(model.actuator_trntype[a]) != int(mujoco.mjtTrn.mjTRN_JOINT):
            continue
        if int(model.actuator_trnid[a, 0]) != j:
            continue
        if not bool(model.actuator_forcelimited[a]):
            return None
        lo, hi = (float(v) for v in model.actuator_forcerange[a])
        total += abs(float(model.actuator_gear[a, 0])) * min(-lo, hi)
        found = True
    return total if found else None


def _joint_rates(
    desc: Description, chain: Chain, table: DHTable, notes: list[str]
) -> list[tuple[float, float]]:
    """``(torque, velocity)`` of every chain joint (``inf``: none), see the module."""
    urdf = _urdf_joint_limits(desc.path) if desc.kind == "urdf" else {}
    out = []
    for j, row in zip(chain.joints, table.rows, strict=True):
        raw = str(mujoco.mj_id2name(desc.model, mujoco.mjtObj.mjOBJ_JOINT, j) or "")
        if desc.kind == "urdf":
            effort, velocity = urdf.get(raw, (None, None))
        else:
            effort, velocity = _mjcf_effort(desc.model, j), None
        unit = "N" if row.is_prismatic else "N m"
        torque = math.inf
        if effort is not None and effort == 0.0:
            notes.append(f"joint {row.name}: effort 0, taken as no torque limit")
        elif effort is not None and 0.0 < effort <= MAX_JOINT_EFFORT:
            torque = effort
        elif effort is not None:
            notes.append(f"joint {row.name}: effort {effort:.6g} {unit} ignored (no limit)")
        speed = math.inf
        if velocity is not None and 0.0 < velocity <= MAX_JOINT_RATES[0]:
            speed = velocity
        elif velocity is not None and velocity != 0.0:
            notes.append(f"joint {row.name}: velocity {velocity:.6g} ignored (no limit)")
        out.append((torque, speed))
    return out


def _link_of_bodies(desc: Description, chain: Chain) -> dict[int, tuple[int, bool]]:
    """``{body: (row k, moved by a joint outside the chain)}`` for every body that moves
    with chain joint *k* (the last chain joint between it and the base)."""
    model = desc.model
    row_of = {j: k for k, j in enumerate(chain.joints)}
    joints_of: dict[int, list[int]] = {}
    for j in range(model.njnt):
        joints_of.setdefault(int(model.jnt_bodyid[j]), []).append(j)
    out = {}
    for b in range(1, model.nbody):
        cur, outside = b, False
        while cur not in (0, chain.base_id):
            own = joints_of.get(cur, [])
            rows = [row_of[j] for j in own if j in row_of]
            if rows:
                out[b] = (max(rows), outside)
                break
            outside = outside or bool(own)
            cur = int(model.body_parentid[cur])
    return out


def _links(
    desc: Description, chain: Chain, table: DHTable, source: str, notes: list[str]
) -> list[LinkInertia | None]:
    """Every row's link (mass, com, inertia in modified-DH frame *k*), see the module.

    At the zero configuration MuJoCo gives each body's centre of mass ``xipos`` and
    principal axes ``ximat`` in the world; kinsim's FK of its own table gives frame *k*
    there (the file's base body is kinsim's world), so ``com_k = R_k^T (xipos - p_k)`` and
    ``I_k = (R_k^T ximat) diag(body_inertia) (R_k^T ximat)^T``, summed over the bodies of the
    link about their common centre of mass.
    """
    model = desc.dynamics if desc.dynamics is not None else desc.model
    data, world_T_base = at_zero(model, chain)
    frames = world_T_base @ SerialChain(table.to_modified()).fk_all(np.zeros(table.dof))
    parts: list[list[int]] = [[] for _ in table.rows]
    outside: set[int] = set()
    for b, (k, moved) in _link_of_bodies(desc, chain).items():
        if float(model.body_mass[b]) > 0.0 or str(model.body(b).name) in desc.dropped:
            parts[k].append(b)
            if moved:
                outside.add(k)
    out: list[LinkInertia | None] = []
    for k, bodies in enumerate(parts):
        row = table.rows[k]
        names = [str(model.body(b).name) for b in bodies]
        lost = [n for n in names if n in desc.dropped]
        if lost:
            notes.append(f"link of joint {row.name}: no dynamics (inertia of {lost[0]} dropped)")
            out.append(None)
            continue
        r_k, p_k = frames[k + 1][:3, :3], frames[k + 1][:3, 3]
        masses = np.array([float(model.body_mass[b]) for b in bodies])
        total = float(masses.sum())
        if not bodies or total <= 0.0:
            notes.append(f"link of joint {row.name}: massless in the file (no dynamics)")
            out.append(None)
            continue
        coms = np.array([r_k.T @ (data.xipos[b] - p_k) for b in bodies])
        com = masses @ coms / total
        inertia = np.zeros((3, 3))
        for m, c, b in zip(masses, coms, bodies, strict=True):
            axes = r_k.T @ data.ximat[b].reshape(3, 3)
            d = c - com
            inertia += axes @ np.diag(model.body_inertia[b]) @ axes.T
            inertia += m * (float(d @ d) * np.eye(3) - np.outer(d, d))
        if k in outside:
            notes.append(
                f"link of joint {row.name}: includes bodies moved by joints outside the chain, "
                "at the file's reference configuration"
            )
        try:
            link = LinkInertia(
                total,
                (float(com[0]), float(com[1]), float(com[2])),
                inertia_tuple(inertia),
                source,
            )
        except ParameterError as exc:
            notes.append(f"link of joint {row.name}: no dynamics ({exc})")
            out.append(None)
            continue
        out.append(link)
    return out


MAX_CANDIDATES = 40
"""Tip candidates an error names at most (a humanoid has more links than a line holds)."""


def _tip_candidates(desc: Description, base: str | None) -> str:
    """The links (bodies) and sites below ``base`` with a joint on the way, in words."""
    model = desc.model
    base_id = 0
    if base is not None:
        base_id = max(0, int(mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, base)))
    jointed = {int(b) for b in model.jnt_bodyid}
    below = {base_id: False}  # body below the base -> a joint between them (its own too)
    for b in range(1, model.nbody):  # MuJoCo numbers a parent before its children
        up = below.get(int(model.body_parentid[b]))
        if up is not None:
            below[b] = up or b in jointed

    def names(obj: Any, ids: list[int]) -> str:
        shown = []
        for i in ids[:MAX_CANDIDATES]:
            name = str(mujoco.mj_id2name(model, obj, i) or f"#{i}")
            shown.append(name if name.isprintable() else ascii(name))
        more = f" and {len(ids) - MAX_CANDIDATES} more" if len(ids) > MAX_CANDIDATES else ""
        return ", ".join(shown) + more

    links = [b for b, moved in below.items() if moved]
    sites = [s for s in range(model.nsite) if below.get(int(model.site_bodyid[s]))]
    if not links:
        return "no link below the base has a joint on the way"
    out = f"candidate tips: links {names(mujoco.mjtObj.mjOBJ_BODY, links)}"
    if sites:
        out += f"; sites {names(mujoco.mjtObj.mjOBJ_SITE, sites)}"
    return out


def _find_chain(desc: Description, base: str | None, tip: str | None) -> Chain:
    """:func:`~kinsim.physics.description.find_chain`; a missing or wrong tip's error lists
    the candidate tips."""
    try:
        return find_chain(desc, base, tip)
    except ModelFileError as exc:
        if exc.field != "--tip":
            raise
        raise ModelFileError(
            exc.path, exc.field, f"{exc.reason}; {_tip_candidates(desc, base)}"
        ) from None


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
    _count_links(Path(path))
    desc = load_description(path)
    if desc.kind == "urdf":
        _check_urdf_ranges(desc)
    chain = _find_chain(desc, base, tip)
    notes: list[str] = list(desc.notes)
    lines, base_T_tip = _axis_lines(desc, chain, notes)
    model_name = name or safe_name(desc.name or desc.path.stem)
    src = desc.path.name if desc.path.name.isprintable() else ascii(desc.path.name)
    description = f"imported from {src} ({desc.kind.upper()}): {chain.base} -> {chain.tip}"
    try:
        table = dh_from_axes(model_name, lines, base_T_tip, convention, description[:2000])
    except ParameterError as exc:
        raise desc.fail("", f"the chain does not fit a kinsim model: {exc}") from None
    links = _links(desc, chain, table, f"imported from {src}", notes)
    rates = _joint_rates(desc, chain, table, notes)
    table = replace(
        table,
        rows=tuple(
            replace(row, link=link, torque=torque, velocity=velocity)
            for row, link, (torque, velocity) in zip(table.rows, links, rates, strict=True)
        ),
    )
    comments = [
        f"Imported by `kinsim import` (kinsim {__version__}) from {desc.path.name!a}",
        f"(sha256 {_digest(desc.path)}), {desc.kind.upper()}: base {chain.base!a}, tip "
        f"{chain.tip!a}.",
        "DH rows from the joint axes at the file's zero configuration; the file's zero is",
        "the DH zero. Link masses, centres of mass and inertias as MuJoCo compiles the",
        "file, moved into the modified-DH frame of each link (fixed links added); torque and",
        "velocity limits as the file gives them. No meshes.",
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


def load_description_robot(
    path: str | Path,
    *,
    base: str | None = None,
    tip: str | None = None,
    convention: str = "modified",
    name: str | None = None,
) -> Robot:
    """A URDF or MJCF chain as a :class:`~kinsim.ik.robot.Robot`, in memory: what
    ``kinsim import`` would write, proven by the same certificate, nothing written
    (:func:`kinsim.ik.robot.load_robot` reads model files only; it cannot compile one).

    Args: as :func:`import_robot`.

    Raises:
        ModelFileError: the file cannot be imported, or its certificate failed.
        ParameterError: an argument out of range.
    """
    imported = import_robot(path, base=base, tip=tip, convention=convention, name=name)
    cert = imported.certificate
    if not cert.passed:
        raise ModelFileError(
            imported.source,
            "",
            f"the DH table does not reproduce the file (certificate: {cert.position_error:.3g} "
            f"m, {cert.rotation_error:.3g} rad, tolerance {cert.tolerance:g})",
        )
    return Robot(imported.table, source=imported.source)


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
    write_all(texts, folder, "--models")
    return list(texts)


def write_all(texts: dict[Path, str], folder: Path, field: str) -> None:
    """Write every file of ``texts`` (all in ``folder``) or none: each to a temporary
    first, all replaced once all are written; on a failure (a full disk) the temporaries
    are removed, the old files stay as they were, and a folder made for them is removed.

    Raises:
        ParameterError: ``field`` names what cannot be written, and why.
    """
    made = not folder.exists()
    temps: dict[Path, Path] = {}
    try:
        folder.mkdir(parents=True, exist_ok=True)
        for path, text in texts.items():
            tmp = temps[path] = path.with_name(f".{path.name}.{os.getpid()}.tmp")
            with tmp.open("w", encoding="utf-8") as fh:
                fh.write(text)
                fh.flush()
                os.fsync(fh.fileno())
        for path, tmp in temps.items():
            os.replace(tmp, path)
    except OSError as exc:
        for tmp in temps.values():
            tmp.unlink(missing_ok=True)
        if made:
            with contextlib.suppress(OSError):
                folder.rmdir()
        raise ParameterError(field, f"cannot write {folder} ({exc.strerror or exc})") from None
