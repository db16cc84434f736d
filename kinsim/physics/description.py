"""A robot description (URDF or MJCF) as MuJoCo loads it: its serial chains, their FK.

MuJoCo compiles both formats, so the file as MuJoCo loads it is the reference for what
the file means. For kinematics only, :func:`load_description` removes what would stop a
compile without changing a single frame: mesh, height-field and SDF geoms with their
assets, textures, materials, skins, flexes, sensors and contact pairs; bodies stay
separate (``fusestatic`` off) so that every link can be a base or a tip, and massless
links get a tiny mass (``boundmass``), which no pose depends on.

Inertias never stop an import: a file whose inertias break the triangle inequality
(``A + B >= C``, as several vendor URDFs do by a little) is compiled with MuJoCo's
``balanceinertia``, and a body whose inertia MuJoCo still refuses (not positive definite)
has its inertial dropped (kinematics only for it); each is one line in
:attr:`Description.notes`. :attr:`Description.dynamics` is the same file compiled again
without the bounds on mass and inertia, so that its masses are the file's own (``None``
where MuJoCo needs the bounds: a moving body without mass).

:func:`find_chain` picks the joints from a base body to a tip body or site, and refuses
what a DH table cannot be: a branched tree without a chosen tip, ball and free joints,
a URDF joint of several degrees of freedom (``planar``: MuJoCo makes it three joints),
joints coupled to others (URDF ``mimic``, MJCF joint equalities) and closed loops
(connect and weld equalities). :func:`chain_fk` is MuJoCo's own forward kinematics of
the chain, the reference every certificate compares with
(:func:`kinsim.physics.certificate.certify`).
"""

from __future__ import annotations

import math
import re
import stat
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from kinsim.errors import ModelFileError
from kinsim.model.bounds import MAX_DESCRIPTION_BYTES
from kinsim.model.transforms import FloatArray, homogeneous, inverse
from kinsim.physics.engine import batch, mujoco

_BLOCK = 10_000  # configurations per batch: memory stays bounded for any sample count

_MESHY = {mujoco.mjtGeom.mjGEOM_MESH, mujoco.mjtGeom.mjGEOM_HFIELD, mujoco.mjtGeom.mjGEOM_SDF}


@dataclass(frozen=True)
class Description:
    """A compiled robot description.

    Attributes:
        path: The file.
        kind: ``"urdf"`` or ``"mjcf"``.
        model: The compiled ``mujoco.MjModel`` (kinematics only, see the module).
        name: The model's own name (URDF ``robot name``, MJCF ``model``), maybe empty.
        notes: What was repaired to compile it (balanced or dropped inertias), one line each.
        dynamics: The file compiled without ``boundmass``/``boundinertia`` (the file's own
            masses and inertias, balanced as ``model``'s), or ``None`` (see the module).
        dropped: Names of the bodies whose inertial was dropped in ``dynamics`` (or in
            ``model`` where ``dynamics`` is ``None``).
    """

    path: Path
    kind: str
    model: Any
    name: str
    notes: tuple[str, ...] = ()
    dynamics: Any = None
    dropped: frozenset[str] = frozenset()

    def fail(self, field: str, reason: str) -> ModelFileError:
        """An error naming this file."""
        return ModelFileError(self.path, field, reason)


@dataclass(frozen=True)
class Chain:
    """The joints from a base body to a tip (a body or a site) of a description.

    Attributes:
        base: Base body name; ``base_id`` its id.
        tip: Tip name; ``tip_site`` True when it is a site; ``tip_id`` its id.
        joints: MuJoCo joint ids, base to tip.
    """

    base: str
    base_id: int
    tip: str
    tip_site: bool
    tip_id: int
    joints: tuple[int, ...]


def _root_tag(text: str) -> str:
    body = re.sub(r"<\?.*?\?>|<!--.*?-->|<!DOCTYPE[^>]*>", "", text, flags=re.S)
    found = re.search(r"<\s*([A-Za-z_][\w.-]*)", body)
    return found.group(1) if found else ""


def _check_file(path: Path) -> str:
    """The file's root element; a missing, special, huge or non-XML file is one line."""
    try:
        info = path.stat()
    except FileNotFoundError:
        raise ModelFileError(path, "", "file not found") from None
    except (OSError, ValueError) as exc:
        raise ModelFileError(path, "", f"cannot be read ({type(exc).__name__})") from None
    if not stat.S_ISREG(info.st_mode):
        raise ModelFileError(path, "", "expected a regular file (a URDF or MJCF file)")
    if info.st_size > MAX_DESCRIPTION_BYTES:
        raise ModelFileError(
            path, "", f"expected at most {MAX_DESCRIPTION_BYTES:,} bytes, got {info.st_size:,}"
        )
    try:
        with path.open("rb") as fh:
            head = fh.read(1 << 16).decode("utf-8", errors="replace")
    except OSError as exc:
        raise ModelFileError(path, "", f"cannot be read ({exc.strerror or exc})") from None
    tag = _root_tag(head)
    if tag not in ("robot", "mujoco"):
        got = f"<{tag}>" if tag else "no XML element"
        raise ModelFileError(
            path, "", f"expected a URDF (<robot>) or MJCF (<mujoco>) file, got {got}"
        )
    return "urdf" if tag == "robot" else "mjcf"


def _strip(spec: Any) -> None:
    """Remove what a kinematic compile does not need and what would stop it."""
    for geom in list(spec.geoms):
        if geom.type in _MESHY:
            spec.delete(geom)
    for element in spec.geoms + spec.sites + spec.tendons:
        element.material = ""
    for group in ("meshes", "hfields", "skins", "flexes", "sensors", "pairs"):
        for element in list(getattr(spec, group)):
            spec.delete(element)
    for group in ("materials", "textures"):
        for element in list(getattr(spec, group)):
            spec.delete(element)
    spec.compiler.fusestatic = False
    spec.compiler.boundmass = 1e-6
    spec.compiler.boundinertia = 1e-9


_UNBALANCED = "A + B >= C"
_ELEMENT = re.compile(r"Element name '([^']*)'")
_INERTIA_ERRORS = ("inertia must", "positive eigenvalues", _UNBALANCED)


def _triangle_breakers(spec: Any) -> list[str]:
    """Names of the bodies whose explicit inertia breaks ``A + B >= C`` (as MuJoCo tests
    it: principal moments, relative slack 1e-10)."""
    out = []
    for body in spec.bodies:
        if not body.explicitinertial:
            continue
        full = np.asarray(body.fullinertia, dtype=float)
        if np.isfinite(full[0]):
            m = np.array(
                [
                    [full[0], full[3], full[4]],
                    [full[3], full[1], full[5]],
                    [full[4], full[5], full[2]],
                ]
            )
            moments = np.sort(np.linalg.eigvalsh(m))
        else:
            moments = np.sort(np.asarray(body.inertia, dtype=float))
        if moments[0] + moments[1] < moments[2] * (1.0 - 1e-10):
            out.append(str(body.name))
    return out


def _compile(spec: Any, notes: list[str], dropped: set[str], report: bool) -> Any:
    """``spec`` compiled; inertias MuJoCo refuses are balanced, then dropped (see the
    module), each with a line in ``notes`` when ``report``."""
    for _ in range(len(spec.bodies) + 2):
        try:
            return spec.compile()
        except Exception as exc:  # MuJoCo raises ValueError, or a bare Exception
            reason = " ".join(str(exc).split())
            found = _ELEMENT.search(reason)
            if _UNBALANCED in reason and not spec.compiler.balanceinertia:
                if report:
                    names = _triangle_breakers(spec) or [found.group(1) if found else "?"]
                    shown = ", ".join(names[:6]) + (
                        f" and {len(names) - 6} more" if len(names) > 6 else ""
                    )
                    notes.append(
                        f"inertias of {shown} break the triangle inequality (A + B >= C): "
                        "balanced by MuJoCo (balanceinertia)"
                    )
                spec.compiler.balanceinertia = True
                continue
            body = spec.body(found.group(1)) if found else None
            if body is None or not any(e in reason for e in _INERTIA_ERRORS):
                raise
            if report:
                notes.append(
                    f"inertia of {found.group(1) if found else '?'} dropped (kinematics only for "
                    f"it): MuJoCo: {reason.split(' Element name')[0].removeprefix('Error: ')}"
                )
            dropped.add(str(body.name))
            body.explicitinertial = False
            body.mass = 0.0
            body.ipos = [0.0, 0.0, 0.0]
            body.iquat = [1.0, 0.0, 0.0, 0.0]
            body.inertia = [0.0, 0.0, 0.0]
            body.fullinertia = [math.nan] * 6
    raise AssertionError("unreachable: every body dropped")  # pragma: no cover


def load_description(path: str | Path) -> Description:
    """Compile a URDF or MJCF file with MuJoCo, kinematics only (see the module).

    Raises:
        ModelFileError: the file is missing, not a regular file, too big, not URDF or
            MJCF, or MuJoCo cannot compile it (its own words).
    """
    p = Path(path)
    kind = _check_file(p)
    notes: list[str] = []
    dropped: set[str] = set()
    try:
        spec = mujoco.MjSpec.from_file(str(p))
        _strip(spec)
        model = _compile(spec, notes, dropped, report=True)
    except Exception as exc:  # MuJoCo raises ValueError, or a bare Exception from its parser
        reason = " ".join(str(exc).split())
        raise ModelFileError(p, "", f"MuJoCo cannot compile it: {reason}") from None
    dynamics = None
    try:
        # The file's own masses: the same repairs, no bounds (a body of 1e-7 kg stays so).
        spec.compiler.boundmass = 0.0
        spec.compiler.boundinertia = 0.0
        own: set[str] = set()
        dynamics = _compile(spec, notes, own, report=True)
        dropped |= own
    except Exception as exc:  # a moving body without mass: MuJoCo needs the bounds
        reason = " ".join(str(exc).split()).removeprefix("Error: ").split(" Element name")[0]
        notes.append(f"masses as MuJoCo bounds them (boundmass 1e-6 kg): {reason}")
    return Description(
        p, kind, model, str(spec.modelname or ""), tuple(notes), dynamics, frozenset(dropped)
    )


def _children(model: Any) -> dict[int, list[int]]:
    out: dict[int, list[int]] = {b: [] for b in range(model.nbody)}
    for b in range(1, model.nbody):
        out[int(model.body_parentid[b])].append(b)
    return out


def _body_joints(model: Any, body: int) -> list[int]:
    return [j for j in range(model.njnt) if int(model.jnt_bodyid[j]) == body]


def _name(model: Any, obj: Any, i: int) -> str:
    """An element's name, printable (as ``ascii`` when it is not), or ``#<id>``."""
    name = str(mujoco.mj_id2name(model, obj, i) or f"#{i}")
    return name if name.isprintable() else ascii(name)


def _body_id(desc: Description, name: str, option: str) -> int:
    i = int(mujoco.mj_name2id(desc.model, mujoco.mjtObj.mjOBJ_BODY, name))
    if i < 0 and name in ("world", "worldbody"):
        i = 0
    if i < 0:
        raise desc.fail(option, f"no link or body named {name!r}")
    return i


def _default_tip(desc: Description, base: int) -> int:
    """Down from the base while one child subtree holds joints, then along a single
    chain of fixed links; a second subtree with joints is a branch, refused."""
    model = desc.model
    kids = _children(model)
    memo: dict[int, bool] = {}

    def moves(b: int) -> bool:
        if b not in memo:
            memo[b] = bool(_body_joints(model, b)) or any(moves(c) for c in kids[b])
        return memo[b]

    cur = base
    while True:
        moving = [c for c in kids[cur] if moves(c)]
        if len(moving) > 1:
            names = ", ".join(_name(model, mujoco.mjtObj.mjOBJ_BODY, c) for c in moving)
            raise desc.fail(
                "--tip",
                f"the tree branches at {_name(model, mujoco.mjtObj.mjOBJ_BODY, cur)!r} into "
                f"{names} (each with joints): choose the tip link with --tip",
            )
        if not moving:
            break
        cur = moving[0]
    while len(kids[cur]) == 1:
        cur = kids[cur][0]
    return cur


def find_chain(desc: Description, base: str | None = None, tip: str | None = None) -> Chain:
    """The chain from ``base`` (default: the world) to ``tip`` (a body or site; default:
    see :func:`_default_tip`), checked to be a serial chain of 1-DOF joints.

    Raises:
        ModelFileError: an unknown name, a base that is not above the tip, a branched tree
            without ``tip``, no joints, or a joint a DH table cannot hold (see the module).
    """
    model = desc.model
    base_id = 0 if base is None else _body_id(desc, base, "--base")
    tip_site = False
    if tip is None:
        tip_id = _default_tip(desc, base_id)
    else:
        tip_id = int(mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, tip))
        if tip_id < 0:
            tip_id = int(mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, tip))
            tip_site = tip_id >= 0
        if tip_id < 0:
            raise desc.fail("--tip", f"no link, body or site named {tip!r}")
    body = int(model.site_bodyid[tip_id]) if tip_site else tip_id
    path = []
    while body != base_id:
        if body == 0:
            raise desc.fail(
                "--base",
                f"{_name(model, mujoco.mjtObj.mjOBJ_BODY, base_id)!r} is not on the way from "
                "the world to the tip: expected a link above the tip",
            )
        path.append(body)
        body = int(model.body_parentid[body])
    joints: list[int] = []
    for b in reversed(path):
        own = _body_joints(model, b)
        if desc.kind == "urdf" and len(own) > 1:
            first = _name(model, mujoco.mjtObj.mjOBJ_JOINT, own[0])
            raise desc.fail(
                f"joint {first.rsplit('_', 1)[0]!r}",
                f"a joint of {len(own)} degrees of freedom (URDF planar); expected 1-DOF "
                "revolute, continuous or prismatic joints",
            )
        joints += own
    tip_kind = mujoco.mjtObj.mjOBJ_SITE if tip_site else mujoco.mjtObj.mjOBJ_BODY
    tip_name = _name(model, tip_kind, tip_id)
    chain = Chain(
        base=_name(model, mujoco.mjtObj.mjOBJ_BODY, base_id),
        base_id=base_id,
        tip=tip_name,
        tip_site=tip_site,
        tip_id=tip_id,
        joints=tuple(joints),
    )
    _check_joints(desc, chain, set(path))
    return chain


def _check_joints(desc: Description, chain: Chain, bodies: set[int]) -> None:
    model = desc.model
    if not chain.joints:
        raise desc.fail(
            "--tip", f"no joints between {chain.base!r} and {chain.tip!r}: expected at least one"
        )
    kinds = {
        int(mujoco.mjtJoint.mjJNT_FREE): "free (floating)",
        int(mujoco.mjtJoint.mjJNT_BALL): "ball",
    }
    joint_set = set(chain.joints)
    for j in chain.joints:
        kind = kinds.get(int(model.jnt_type[j]))
        if kind:
            raise desc.fail(
                f"joint {_name(model, mujoco.mjtObj.mjOBJ_JOINT, j)!r}",
                f"a {kind} joint; expected 1-DOF revolute (hinge) or prismatic (slide) joints",
            )
    for e in range(model.neq):
        eq = int(model.eq_type[e])
        a, b = int(model.eq_obj1id[e]), int(model.eq_obj2id[e])
        if eq == int(mujoco.mjtEq.mjEQ_JOINT) and ({a, b} & joint_set):
            j = a if a in joint_set else b
            what = (
                "mimics another joint (URDF mimic)"
                if desc.kind == "urdf"
                else "is coupled to another joint by an equality constraint"
            )
            raise desc.fail(
                f"joint {_name(model, mujoco.mjtObj.mjOBJ_JOINT, j)!r}",
                f"{what}; kinsim's DH tables have independent joints",
            )
        if eq in (int(mujoco.mjtEq.mjEQ_CONNECT), int(mujoco.mjtEq.mjEQ_WELD)):
            objtype = int(model.eq_objtype[e])
            ends = {a, b}
            if objtype == int(mujoco.mjtObj.mjOBJ_SITE):
                ends = {int(model.site_bodyid[s]) for s in (a, b) if s >= 0}
            if ends & bodies:
                raise desc.fail(
                    f"equality {_name(model, mujoco.mjtObj.mjOBJ_EQUALITY, e)!r}",
                    "closes a loop through the chain; expected a serial chain (open tree)",
                )


def chain_fk(desc: Description, chain: Chain, q: FloatArray) -> FloatArray:
    """MuJoCo's ``base_T_tip`` ``(N, 4, 4)`` at chain joint values ``q`` ``(N, n)``
    (every other joint at its reference position)."""
    model = desc.model
    qadr = np.array([model.jnt_qposadr[j] for j in chain.joints], dtype=int)
    n = q.shape[0]
    out = np.empty((n, 4, 4))
    for lo in range(0, n, _BLOCK):
        block = q[lo : lo + _BLOCK]
        b = batch.Batch(model, nsim=block.shape[0], nthread=0)
        qpos = b.bind("qpos")
        xpos, xmat = b.bind("xpos"), b.bind("xmat")
        spos, smat = b.bind("site_xpos"), b.bind("site_xmat")
        qpos[:] = model.qpos0
        qpos[:, qadr] = block
        b.forward(stage=int(mujoco.mjtStage.mjSTAGE_POS))
        k = block.shape[0]
        world_T_base = homogeneous(xmat[:, chain.base_id].reshape(k, 3, 3), xpos[:, chain.base_id])
        pos, mat = (spos, smat) if chain.tip_site else (xpos, xmat)
        world_T_tip = homogeneous(mat[:, chain.tip_id].reshape(k, 3, 3), pos[:, chain.tip_id])
        out[lo : lo + k] = inverse(world_T_base) @ world_T_tip
    return out


def at_zero(model: Any, chain: Chain) -> tuple[Any, FloatArray]:
    """``model``'s kinematics at chain joint values 0 (the others at ``qpos0``): its
    ``MjData`` and ``world_T_base`` of the chain's base body."""
    data = mujoco.MjData(model)
    data.qpos[:] = model.qpos0
    for j in chain.joints:
        data.qpos[model.jnt_qposadr[j]] = 0.0
    mujoco.mj_kinematics(model, data)
    world_T_base = homogeneous(data.xmat[chain.base_id].reshape(3, 3), data.xpos[chain.base_id])
    return data, world_T_base


def zero_axes(desc: Description, chain: Chain) -> tuple[FloatArray, FloatArray, FloatArray]:
    """At chain joint values 0: anchors ``(n, 3)`` and axes ``(n, 3)`` of the joints and
    ``base_T_tip`` (4x4), all in the base frame."""
    data, world_T_base = at_zero(desc.model, chain)
    base_T_world = inverse(world_T_base)
    rot, off = base_T_world[:3, :3], base_T_world[:3, 3]
    idx = list(chain.joints)
    anchors = data.xanchor[idx] @ rot.T + off
    axes = data.xaxis[idx] @ rot.T
    pos, mat = (data.site_xpos, data.site_xmat) if chain.tip_site else (data.xpos, data.xmat)
    world_T_tip = homogeneous(mat[chain.tip_id].reshape(3, 3), pos[chain.tip_id])
    return anchors, axes, base_T_world @ world_T_tip
