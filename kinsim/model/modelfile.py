"""Model files (``models/<name>/<name>.toml``): validated into SI-unit model objects.

Every model file has a ``kind``: ``"serial"`` (a DH table; the key may be left out) gives
a :class:`~kinsim.model.dh.DHTable`, ``"fivebar"`` a :class:`~kinsim.model.fivebar.FiveBar`
and ``"quadruped"`` a :class:`~kinsim.model.quadruped.Quadruped`. Units are converted here,
once; every mistake raises :class:`~kinsim.errors.ModelFileError` naming the file, the
field and what was expected.

A serial joint may carry the makers' dynamics, always in SI whatever the file's
``angle_unit`` and ``length_unit`` (except ``link.com``): ``torque`` [N m] (P: [N]), the
motor's limit; ``armature`` [kg m^2] (P: [kg]), the rotor inertia reflected to the joint;
``damping`` [N m s/rad] (P: [N s/m]); ``friction`` [N m] (P: [N]), Coulomb; and a sub-table
``[joints.link]`` for the link after the joint: ``mass`` [kg], ``com`` (3 numbers in the
file's ``length_unit``), ``inertia`` (``ixx iyy izz ixy ixz iyz`` about the centre of mass,
**kg m^2 whatever the length unit**) and ``source`` (text, required). ``com`` and
``inertia`` are given in the file's own convention's DH frame *k* (a standard file: the
frame at the link's distal end, as UR and Corke publish them) and are moved once, here, to
the modified-DH frame *k* kinsim keeps them in (:mod:`kinsim.model.dynamics`).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

from kinsim.errors import ModelFileError, ParameterError
from kinsim.model.bounds import (
    MAX_JOINT_ANGLE,
    MAX_JOINT_EFFORT,
    MAX_JOINT_RATES,
    MAX_JOINTS,
    MAX_MASS,
    MIN_LINK,
)
from kinsim.model.dh import Convention, DHRow, DHTable, Frame, JointType
from kinsim.model.dynamics import LinkInertia, inertia_problem, standard_to_modified
from kinsim.model.fields import Fields
from kinsim.model.fivebar import FiveBar
from kinsim.model.quadruped import Leg, Quadruped

MODEL_KINDS = ("serial", "fivebar", "quadruped")
"""The ``kind`` values of a model file."""

Model = DHTable | FiveBar | Quadruped

_TOP_REQUIRED = ("name", "convention", "angle_unit", "length_unit", "joints")
_TOP_OPTIONAL = ("kind", "base", "tool", "description", "sources", "ready")
_JOINT_REQUIRED = ("type", "alpha", "a", "d", "theta")
_JOINT_OPTIONAL = ("limits", "name", "velocity", "acceleration", "jerk")
_JOINT_DYNAMICS = ("torque", "armature", "damping", "friction", "link")
_LINK_KEYS = ("mass", "com", "inertia", "source")
# Per joint type: the SI unit of torque, armature, damping and friction.
_EFFORT_UNITS = {
    JointType.REVOLUTE: ("N m", "kg m^2", "N m s/rad", "N m"),
    JointType.PRISMATIC: ("N", "kg", "N s/m", "N"),
}
# Published rate limits: key, per-second power in its unit.
_RATES = (("velocity", "/s"), ("acceleration", "/s^2"), ("jerk", "/s^3"))


def parse_any(data: dict[str, Any], path: str | Path) -> Model:
    """Validate parsed TOML of a model file of any ``kind``."""
    f = Fields(path, ModelFileError)
    kind = f.string(data.get("kind", "serial"), "kind", MODEL_KINDS)
    return parse_model(data, path) if kind == "serial" else parse_linkage(data, path)


def read_model(path: str | Path) -> Model:
    """Read and validate a model file of any ``kind``.

    Raises:
        ModelFileError: naming the file, the field and what was expected.
    """
    return parse_any(Fields(path, ModelFileError).load(), path)


def parse_model(data: dict[str, Any], path: str | Path) -> DHTable:
    """Validate parsed TOML of a serial model file and build its :class:`DHTable` in SI units."""
    f = Fields(path, ModelFileError)
    f.keys(data, "", _TOP_REQUIRED, _TOP_OPTIONAL)
    if "kind" in data:
        f.string(data["kind"], "kind", ["serial"])
    name = f.name(data["name"], "name")
    convention = Convention(
        f.string(data["convention"], "convention", [c.value for c in Convention])
    )
    f.units(data)
    if "description" in data:
        f.text(data["description"], "description")
    if "sources" in data:
        sources = data["sources"]
        if not isinstance(sources, list):
            raise f.fail("sources", "expected an array of strings")
        for i, source in enumerate(sources):
            f.text(source, f"sources[{i}]")

    rows = []
    names: dict[str, int] = {}
    joints = f.tables(data["joints"], "joints")
    if len(joints) > MAX_JOINTS:
        raise f.fail("joints", f"expected at most {MAX_JOINTS} joints, got {len(joints)}")
    for i, joint in enumerate(joints):
        at = f"joints[{i}]"
        f.keys(joint, at, _JOINT_REQUIRED, (*_JOINT_OPTIONAL, *_JOINT_DYNAMICS))
        jtype = JointType(f.string(joint["type"], f"{at}.type", [t.value for t in JointType]))
        alpha = f.angle(joint["alpha"], f"{at}.alpha")
        a = f.length(joint["a"], f"{at}.a")
        d = f.length(joint["d"], f"{at}.d")
        theta = f.angle(joint["theta"], f"{at}.theta")
        if "limits" in joint:
            lo, hi = f.interval(joint["limits"], f"{at}.limits")
            if jtype is JointType.PRISMATIC:
                lo, hi = f.length(lo, f"{at}.limits[0]"), f.length(hi, f"{at}.limits[1]")
            else:
                bound = MAX_JOINT_ANGLE
                lo = f.angle(lo, f"{at}.limits[0]", bound=bound)
                hi = f.angle(hi, f"{at}.limits[1]", bound=bound)
        elif jtype is JointType.PRISMATIC:
            raise f.fail(
                f"{at}.limits", "missing; a prismatic joint needs its stroke [lower, upper]"
            )
        else:
            lo, hi = -math.pi, math.pi
        jname = f.name(joint.get("name", f"joint{i + 1}"), f"{at}.name")
        if jname in names:
            raise f.fail(
                f"{at}.name",
                f"expected a unique name; {jname!r} is already the name of joints[{names[jname]}]",
            )
        names[jname] = i
        rates: dict[str, Any] = {}
        for (key, per), bound in zip(_RATES, MAX_JOINT_RATES, strict=True):
            if key in joint:
                factor = f.length_factor if jtype is JointType.PRISMATIC else f.angle_factor
                unit = f.length_unit if jtype is JointType.PRISMATIC else f.angle_unit
                rates[key] = f.ranged(joint[key], f"{at}.{key}", bound, factor, unit + per, True)
        dynamics = _dynamics(f, joint, at, jtype, convention, alpha, a)
        rows.append(DHRow(jtype, alpha, a, d, theta, lo, hi, jname, **rates, **dynamics))

    frames = {}
    for key in ("base", "tool"):
        frames[key] = Frame()
        if key in data:
            t = f.table(data[key], key)
            f.keys(t, key, (), ("xyz", "rpy"))
            xyz = f.lengths(t.get("xyz", [0.0, 0.0, 0.0]), f"{key}.xyz", 3)
            rpy = f.angles(t.get("rpy", [0.0, 0.0, 0.0]), f"{key}.rpy", 3)
            frames[key] = Frame.from_xyz_rpy(xyz, rpy)
    return DHTable(
        name=name,
        convention=convention,
        rows=tuple(rows),
        base=frames["base"],
        tool=frames["tool"],
        description=str(data.get("description", "")),
        ready=_ready(f, data, rows),
    )


def _dynamics(
    f: Fields,
    joint: dict[str, Any],
    at: str,
    jtype: JointType,
    convention: Convention,
    alpha: float,
    a: float,
) -> dict[str, Any]:
    """A joint's ``torque``, ``armature``, ``damping``, ``friction`` and ``link`` (SI; the
    link moved to modified-DH frame *k*), as :class:`DHRow` keyword arguments."""
    out: dict[str, Any] = {}
    keys = ("torque", "armature", "damping", "friction")
    units = dict(zip(keys, _EFFORT_UNITS[jtype], strict=True))
    for key, unit in units.items():
        if key not in joint:
            continue
        value = joint[key]
        x = f.number(value, f"{at}.{key}")
        if key == "torque" and not 0.0 < x <= MAX_JOINT_EFFORT:
            raise f.fail(
                f"{at}.{key}",
                f"expected a number of {unit} in (0, {MAX_JOINT_EFFORT:.6g}], got {value!r}",
            )
        if not 0.0 <= x <= MAX_JOINT_EFFORT:
            raise f.fail(
                f"{at}.{key}",
                f"expected a number of {unit} in [0, {MAX_JOINT_EFFORT:.6g}], got {value!r}",
            )
        out[key] = x
    if "link" in joint:
        out["link"] = _link(f, joint["link"], f"{at}.link", convention, alpha, a)
    return out


def _link(
    f: Fields, value: Any, at: str, convention: Convention, alpha: float, a: float
) -> LinkInertia:
    """``[joints.link]``: mass [kg], com [length_unit], inertia [kg m^2], source."""
    t = f.table(value, at)
    f.keys(t, at, _LINK_KEYS, ())
    mass = t["mass"]
    if (
        isinstance(mass, bool)
        or not isinstance(mass, int | float)
        or not (math.isfinite(mass) and 0.0 < mass <= MAX_MASS)
    ):
        raise f.fail(
            f"{at}.mass",
            f"expected a positive finite number of kg, at most {MAX_MASS:.6g}, got {mass!r}",
        )
    x, y, z = f.lengths(t["com"], f"{at}.com", 3)
    inertia = f.vector(t["inertia"], f"{at}.inertia", 6)
    problem = inertia_problem(inertia)
    if problem:
        raise f.fail(f"{at}.inertia", f"{problem} (ixx, iyy, izz, ixy, ixz, iyz in kg m^2)")
    source = f.text(t["source"], f"{at}.source")
    if not source.strip():
        raise f.fail(f"{at}.source", "expected where the figures come from, got empty text")
    link = LinkInertia(float(mass), (x, y, z), tuple(inertia), source)  # type: ignore[arg-type]
    return standard_to_modified(link, alpha, a) if convention is Convention.STANDARD else link


def _ready(f: Fields, data: dict[str, Any], rows: list[DHRow]) -> tuple[float, ...]:
    """``ready``: one value per joint, in the file's units, within the joint's limits."""
    if "ready" not in data:
        return ()
    values = data["ready"]
    if not isinstance(values, list) or len(values) != len(rows):
        raise f.fail("ready", f"expected an array of {len(rows)} numbers, one per joint")
    out = []
    for i, (row, value) in enumerate(zip(rows, values, strict=True)):
        prismatic = row.joint_type is JointType.PRISMATIC
        x = f.number(value, f"ready[{i}]") * (f.length_factor if prismatic else f.angle_factor)
        if not row.lower <= x <= row.upper:
            factor = f.length_factor if prismatic else f.angle_factor
            unit = f.length_unit if prismatic else f.angle_unit
            raise f.fail(
                f"ready[{i}]",
                f"expected a value within the joint's limits [{row.lower / factor:.6g}, "
                f"{row.upper / factor:.6g}] {unit}, got {value!r}",
            )
        out.append(x)
    return tuple(out)


def load_model_file(path: str | Path) -> DHTable:
    """Read and validate a serial model ``.toml`` file.

    Raises:
        ModelFileError: naming the file, the field and what was expected; a closed-chain
            file is refused here (see :func:`read_model`).
    """
    model = read_model(path)
    if not isinstance(model, DHTable):
        raise ModelFileError(path, "kind", f"expected a serial robot, got {model.kind!r}")
    return model


def parse_linkage(data: dict[str, Any], path: str | Path) -> FiveBar | Quadruped:
    """Validate parsed TOML of a closed-chain model file and build it in SI units."""
    f = Fields(path, ModelFileError)
    if "kind" not in data:
        raise f.fail("kind", 'missing; expected "fivebar" or "quadruped"')
    kind = f.string(data["kind"], "kind", ["fivebar", "quadruped"])
    common = ("kind", "name", "angle_unit", "length_unit")
    if kind == "fivebar":
        f.keys(data, "", (*common, "links", "home"), ("description",))
    else:
        f.keys(data, "", (*common, "rear", "front", "home"), ("description",))
    name = f.name(data["name"], "name")
    f.units(data)
    description = f.text(data.get("description", ""), "description")
    if kind == "fivebar":
        links = f.table(data["links"], "links")
        f.keys(links, "links", ("l1", "l2", "l3", "l4", "l5", "d"), ())
        lv = {
            k: f.length(links[k], f"links.{k}", positive=True, minimum=MIN_LINK)
            if k != "d"
            else f.length(links[k], "links.d")
            for k in links
        }
        home = f.table(data["home"], "home")
        f.keys(home, "home", ("t1", "t3"), ("mode",))
        mode = f.string(home.get("mode", "+"), "home.mode", ["+", "-"])
        fb = FiveBar(
            name=name,
            l1=lv["l1"],
            l2=lv["l2"],
            l3=lv["l3"],
            l4=lv["l4"],
            l5=lv["l5"],
            d=lv["d"],
            home=(f.angle(home["t1"], "home.t1"), f.angle(home["t3"], "home.t3")),
            home_mode=mode,
            description=description,
        )
        try:
            fb.home_angles()
        except ParameterError:
            raise f.fail(
                "home", "the home angles cannot be assembled (the loop does not close)"
            ) from None
        return fb
    legs = []
    for key in ("rear", "front"):
        t = f.table(data[key], key)
        f.keys(t, key, ("hip", "foot", "thigh", "shank"), ("knee",))
        legs.append(
            Leg(
                hip=_point(f, t["hip"], f"{key}.hip"),
                foot=_point(f, t["foot"], f"{key}.foot"),
                thigh=f.length(t["thigh"], f"{key}.thigh", positive=True, minimum=MIN_LINK),
                shank=f.length(t["shank"], f"{key}.shank", positive=True, minimum=MIN_LINK),
                knee=f.string(t.get("knee", "+"), f"{key}.knee", ["+", "-"]),
            )
        )
    home = f.table(data["home"], "home")
    f.keys(home, "home", ("body",), ())
    bx, by, bphi = f.vector(home["body"], "home.body", 3)
    qd = Quadruped(
        name=name,
        rear=legs[0],
        front=legs[1],
        home=(
            f.length(bx, "home.body[0]"),
            f.length(by, "home.body[1]"),
            f.angle(bphi, "home.body[2]"),
        ),
        description=description,
    )
    try:
        qd.home_angles()
    except ParameterError:
        raise f.fail("home.body", "the feet cannot be reached from this body pose") from None
    return qd


def _point(f: Fields, value: Any, field: str) -> tuple[float, float]:
    x, y = f.lengths(value, field, 2)
    return (x, y)
