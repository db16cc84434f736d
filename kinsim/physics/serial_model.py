"""DH table -> MuJoCo model (MJCF) of a serial arm, with dm_control.mjcf.

The body tree follows the table brought to the modified convention (an exact regrouping,
see :meth:`kinsim.model.dh.DHTable.to_modified`): body *k* is modified DH frame *k*, placed in
its parent at ``Rx(alpha_{k-1}) Dx(a_{k-1}) Rz(theta_k) Dz(d_k)``, and joint *k* (hinge or
slide) lies on the body's own z axis at its origin. ``qpos`` is therefore exactly the DH
joint vector that :meth:`kinsim.model.chain.SerialChain.fk` takes (``ref`` is 0; offsets
are baked into the body frames). Sites ``frame0`` ... ``frameN`` sit at the table's own DH
frames (for a standard table, ``Dx(a_k) Rx(alpha_k)`` past body *k*), ``tool`` at the tool
frame.

Dynamics: every body carries a motor mass at its joint and capsule links to the next
origin (explicit inertials, so geoms do not change the masses); joints have armature.
One ``position`` actuator per joint (``ctrlrange`` = joint range) with
``kp = M_jj w^2`` and ``kv = 2 zeta M_jj w``, where ``M_jj`` is the largest joint-space
inertia of the joint over the home pose and 64 fixed random configurations, so every joint
servo keeps at least the bandwidth ``w`` [rad/s] with damping ratio ``zeta``
(:class:`~kinsim.physics.settings.SimSettings`). Bodies have ``gravcomp="1"``. Collision geoms
(group 3) are the link capsules, shortened by their radius at each end so that links meeting
at a joint do not touch; visual geoms (group 2) never collide. Robot geoms collide with the
world (floor, obstacles: ``contype`` 1) but not with each other in the dynamics
(``contype`` 2 / ``conaffinity`` 1); :class:`kinsim.physics.harness.Simulation` checks
self-contact separately.

Pairs of links joined only through bodies without collision geometry (intersecting wrist
axes) get a ``<contact><exclude>``, like parent and child.

What a person recognises, all visual (group 2, no contacts, no mass), so that no result
depends on it: a floor (a plane named ``floor``, :func:`kinsim.physics.xml.add_floor`); a
pedestal from the floor to frame 0 (:func:`stand`: an arm whose first link rises from
frame 0, a Panda or a UR arm, stands on its own base with frame 0 on the floor; one whose
frame 0 is its shoulder, the PUMA, stands on a column of about two thirds of its reach);
a flange at the tool frame and a two-finger tool along its z axis. World coordinates stay
those of the scenario files (frame 0 where the table puts it), so the floor lies at
``z = -height`` under a pedestal. The ``home`` keyframe is the model file's ready pose
(``ready``), else zero; the servos are tuned at zero and random poses, and the IK's
reference stays zero, so no scenario's result depends on the ready pose either.

Public functions: :func:`robot_model` (an ``mjcf.RootElement`` and its servos),
:func:`robot_xml` and :func:`scene_xml` (the committed file texts).
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from kinsim.model.chain import SerialChain
from kinsim.model.dh import Convention, DHRow
from kinsim.model.transforms import FloatArray, matrix_to_quat, x_screw, z_screw
from kinsim.physics import engine, scene
from kinsim.physics.engine import compile_model, mujoco
from kinsim.physics.serial_dress import (
    Stand,
    add_flange,
    add_pedestal,
    floor_height,
    link_radius,
    stand,
)
from kinsim.physics.settings import SimSettings
from kinsim.physics.xml import (
    Built,
    Servos,
    add_floor,
    add_materials,
    add_options,
    servo_gains,
    to_xml,
)

# Linear mass density of a link [kg/m] and the motor mass at each joint [kg]: a light
# aluminium arm; the numbers only have to make the dynamics plausible.
_LINK_DENSITY = 6.0
_MOTOR_MASS = 1.0
_ARMATURE_R = 0.01  # rotor inertia reflected through the gear [kg m^2]
_ARMATURE_P = 0.5  # reflected drive mass of a slide [kg]


# ---------------------------------------------------------------------------------------
# Geometry helpers


def _pose_attrs(t: FloatArray) -> dict[str, Any]:
    """``pos``/``quat`` attributes of a transform, omitting identities."""
    out: dict[str, Any] = {}
    p = t[:3, 3]
    if np.any(p != 0.0):
        out["pos"] = [float(v) + 0.0 for v in p]
    if not np.array_equal(t[:3, :3], np.eye(3)):
        out["quat"] = [float(v) + 0.0 for v in matrix_to_quat(t[:3, :3])]
    return out


@dataclass(frozen=True)
class _Segment:
    start: tuple[float, float, float]
    end: tuple[float, float, float]

    @property
    def length(self) -> float:
        return float(np.linalg.norm(np.subtract(self.end, self.start)))


def _segments(points: list[FloatArray]) -> list[_Segment]:
    """Consecutive segments of a polyline, skipping those under 1 um (MuJoCo rejects a
    capsule whose ends nearly coincide, and nothing that short is worth drawing)."""
    out = []
    for p0, p1 in itertools.pairwise(points):
        if np.linalg.norm(p1 - p0) > 1e-6:
            out.append(_Segment(tuple(float(v) for v in p0), tuple(float(v) for v in p1)))  # type: ignore[arg-type]
    return out


def _armature(row: DHRow) -> float:
    """The row's rotor inertia where its file gives one, else kinsim's default."""
    if row.armature is not None:
        return row.armature
    return _ARMATURE_P if row.is_prismatic else _ARMATURE_R


def _inertial(segments: list[_Segment], radius: float) -> tuple[FloatArray, float, FloatArray]:
    """COM [m], mass [kg] and inertia about the COM [kg m^2] of a motor plus rods."""
    masses = [_MOTOR_MASS]
    coms = [np.zeros(3)]
    sphere = 0.4 * _MOTOR_MASS * radius**2
    inertias = [np.eye(3) * sphere]
    for s in segments:
        p0, p1 = np.array(s.start), np.array(s.end)
        length = s.length
        m = _LINK_DENSITY * length
        u = (p1 - p0) / length
        perp = m * (3 * radius**2 + length**2) / 12.0
        axial = 0.5 * m * radius**2
        masses.append(m)
        coms.append(0.5 * (p0 + p1))
        inertias.append(perp * (np.eye(3) - np.outer(u, u)) + axial * np.outer(u, u))
    total = float(sum(masses))
    com = sum(m * c for m, c in zip(masses, coms, strict=True)) / total
    inertia = np.zeros((3, 3))
    for m, c, i in zip(masses, coms, inertias, strict=True):
        r = c - com
        inertia += i + m * (np.dot(r, r) * np.eye(3) - np.outer(r, r))
    return np.asarray(com, dtype=float), total, inertia


# ---------------------------------------------------------------------------------------
# Robot model


def _body_chain(robot: SerialChain) -> tuple[list[FloatArray], list[FloatArray], FloatArray]:
    """Parent-to-body transforms (bodies 1..n), site-in-body transforms (0..n), tool."""
    mod = robot.table.to_modified()
    parent_T_body = [x_screw(r.alpha, r.a) @ z_screw(r.theta, r.d) for r in mod.rows]
    body_T_site = [np.eye(4) for _ in range(robot.dof + 1)]
    if robot.table.convention is Convention.STANDARD:
        for k, r in enumerate(robot.table.rows, start=1):
            body_T_site[k] = x_screw(r.alpha, r.a)
        # Standard frame 0 is the base: identical to modified frame 0 only up to the first
        # row's x screw, which to_modified keeps in row 1, so frame 0 is the base body.
    return parent_T_body, body_T_site, mod.tool.matrix


def zero_q(robot: SerialChain) -> FloatArray:
    """Zero, clipped into the joint limits: the IK's reference and the pose the servos are
    tuned at (with random ones)."""
    return np.clip(np.zeros(robot.dof), robot.limits[:, 0], robot.limits[:, 1])


def home_q(robot: SerialChain) -> FloatArray:
    """The ``home`` keyframe: the model file's ready pose, else (none, or one that does not
    fit the table's joints) :func:`zero_q`."""
    ready = np.array(robot.table.ready, dtype=float)
    lo, hi = robot.limits[:, 0], robot.limits[:, 1]
    if ready.shape == (robot.dof,) and np.all((ready >= lo) & (ready <= hi)):
        return ready
    return zero_q(robot)


def robot_model(robot: SerialChain, settings: SimSettings | None = None) -> Built:
    """The robot's MJCF (``dm_control.mjcf.RootElement``) and the servos it holds.

    Args:
        robot: The robot.
        settings: Physics settings (timestep, integrator, servo bandwidth); defaults apply.

    Returns:
        The root element (``to_xml_string()`` gives the model text) and the servos with the
        inertia they were tuned for.
    """
    settings = settings or SimSettings()
    root = _skeleton(robot, settings)
    inertia = _joint_inertia(root, robot)
    for j, name in enumerate(robot.joint_names):
        lo, hi = (float(v) for v in robot.limits[j])
        kp, kv = servo_gains(float(inertia[j]), settings.bandwidth, settings.dampratio)
        root.actuator.add(
            "position",
            name=name,
            joint=name,
            kp=kp,
            kv=kv,
            # A locked joint (lower == upper) has no range MuJoCo accepts: leave it free
            # to the servo, which holds it at its command.
            **(
                {"ctrllimited": "true", "ctrlrange": [lo, hi]}
                if lo < hi
                else {"ctrllimited": "false"}
            ),
        )
    home = [float(v) for v in home_q(robot)]
    root.keyframe.add("key", name="home", qpos=home, ctrl=home)
    return Built(root, Servos(tuple(robot.joint_names), inertia))


def _skeleton(robot: SerialChain, settings: SimSettings) -> Any:
    """Bodies, joints, geoms, sites and keyframe; no actuators yet."""
    root = engine.mjcf.RootElement(model=robot.name)
    add_options(root, settings)
    radius = link_radius(robot)

    d = root.default
    d.geom.rgba = [0.75, 0.76, 0.8, 1.0]
    add_materials(root)
    vis = root.default.add("default", dclass="visual")
    vis.geom.group = 2
    vis.geom.material = "robot"
    vis.geom.contype = 0
    vis.geom.conaffinity = 0
    vis.geom.density = 0
    col = root.default.add("default", dclass="collision")
    col.geom.group = 3
    col.geom.contype = 2
    col.geom.conaffinity = 1
    col.geom.rgba = [0.9, 0.4, 0.2, 0.4]
    col.geom.density = 0
    ped = root.default.add("default", dclass="pedestal")
    for cls, rgba in (
        (ped, [0.36, 0.38, 0.42, 1.0]),
        (root.default.add("default", dclass="tool"), [0.25, 0.26, 0.28, 1.0]),
    ):
        cls.geom.group = 2
        cls.geom.contype = 0
        cls.geom.conaffinity = 0
        cls.geom.density = 0
        cls.geom.material = "robot"
        cls.geom.rgba = rgba
    frames = root.default.add("default", dclass="frame")
    frames.site.size = [round(radius * 0.3, 4)]
    frames.site.group = 4
    frames.site.rgba = [0.2, 0.6, 1.0, 0.8]

    parent_T_body, body_T_site, tool = _body_chain(robot)
    mod = robot.table.to_modified()
    body = root.worldbody.add("body", name="base", **_pose_attrs(mod.base.matrix))
    mount = stand(robot)
    floor_z = floor_height(robot)
    add_floor(root, floor_z, max(1.0, 1.5 * robot.reach))
    add_pedestal(body, mod.base.matrix, floor_z, mount, parent_T_body[0], radius)
    solid = [_fill_body(body, 0, robot, parent_T_body, body_T_site, tool, radius, mount)]
    for k, row in enumerate(mod.rows, start=1):
        # Each body is filled before its child is added, so the file reads base to tip.
        body = body.add("body", name=f"link{k}", gravcomp=1, **_pose_attrs(parent_T_body[k - 1]))
        body.add(
            "joint",
            name=robot.joint_names[k - 1],
            type="slide" if row.is_prismatic else "hinge",
            axis=[0.0, 0.0, 1.0],
            **(
                {"range": [float(row.lower), float(row.upper)]}
                if row.lower < row.upper
                else {"limited": "false"}
            ),
            armature=_armature(row),
            damping=row.damping,
            # Gravity compensation is the motor's work: routed through the actuators, it
            # counts against the joint's torque limit.
            actuatorgravcomp="true",
            **(
                {"actuatorfrclimited": "true", "actuatorfrcrange": [-row.torque, row.torque]}
                if math.isfinite(row.torque)
                else {}
            ),
        )
        solid.append(_fill_body(body, k, robot, parent_T_body, body_T_site, tool, radius, mount))
    # Links joined only through bodies without collision geometry (e.g. a wrist whose
    # axes intersect) meet at a joint like parent and child: exclude those pairs too.
    names = ["base"] + [f"link{k}" for k in range(1, robot.dof + 1)]
    for i in range(len(names)):
        for j in range(i + 2, len(names)):
            if any(solid[i + 1 : j]):
                break
            if solid[i] and solid[j]:
                root.contact.add(
                    "exclude", name=f"{names[i]}_{names[j]}", body1=names[i], body2=names[j]
                )
    return root


def _fill_body(
    body: Any,
    k: int,
    robot: SerialChain,
    parent_T_body: list[FloatArray],
    body_T_site: list[FloatArray],
    tool: FloatArray,
    radius: float,
    mount: Stand,
) -> bool:
    """Inertial, visual and collision geoms, and sites of body ``k``; True if it collides."""
    mod = robot.table.to_modified()
    # The link drawn in body k: from its origin along x (a_k), then to the child's origin
    # at the child's q = 0 (constant in this body); the last body reaches to the tool.
    if k < robot.dof:
        pts = [np.zeros(3), np.array([mod.rows[k].a, 0.0, 0.0]), parent_T_body[k][:3, 3]]
    else:
        pts = [np.zeros(3), tool[:3, 3]]
    if k >= 1 and mod.rows[k - 1].is_prismatic:
        # A slide carries its rod behind it, one stroke long.
        row = mod.rows[k - 1]
        stroke = max(row.upper - row.lower, 2 * radius)
        pts = [np.array([0.0, 0.0, -stroke]), *pts]
    segs = _segments(pts)
    link = mod.rows[k - 1].link if k >= 1 else None
    if link is not None:
        # The maker's figures, already in modified-DH frame k: this body's frame.
        body.add("inertial", pos=list(link.com), mass=link.mass, fullinertia=list(link.inertia))
    elif k >= 1:
        com, mass, inertia = _inertial(segs, radius)
        body.add(
            "inertial",
            pos=[float(v) for v in com],
            mass=mass,
            fullinertia=[
                inertia[0, 0],
                inertia[1, 1],
                inertia[2, 2],
                inertia[0, 1],
                inertia[0, 2],
                inertia[1, 2],
            ],
        )
    # An arm on its own base has no motor sphere at frame 0 (it would sink into the floor):
    # its base housing (the pedestal) stands there, and its first link is a flat cylinder.
    on_floor = k == 0 and mount.own_base
    # A body whose origin is its parent's (intersecting axes) shares the parent's sphere:
    # two coincident spheres would flicker (z-fighting) in every renderer.
    shared = k >= 1 and not np.any(parent_T_body[k - 1][:3, 3])
    if not (on_floor or shared):
        body.add(
            "geom", dclass="visual", type="sphere", size=[round(radius * 1.3, 4)], name=f"motor{k}"
        )
    for i, seg in enumerate(segs):
        body.add(
            "geom",
            dclass="visual",
            type="cylinder" if on_floor and i == 0 else "capsule",
            size=[radius],
            fromto=[*seg.start, *seg.end],
            name=f"link{k}_visual{i}",
        )
        p0, p1 = np.array(seg.start), np.array(seg.end)
        if seg.length > 2.5 * radius:
            # Shortened by the radius at both ends: links meeting at a joint never touch.
            u = (p1 - p0) / seg.length
            a, b = p0 + u * radius, p1 - u * radius
            body.add(
                "geom",
                dclass="collision",
                type="capsule",
                size=[round(radius * 0.8, 4)],
                fromto=[*(float(v) for v in a), *(float(v) for v in b)],
                name=f"link{k}_collision{i}",
            )
    _add_site(body, f"frame{k}", body_T_site[k])
    if k == robot.dof:
        _add_site(body, "tool", tool, rgba=[1.0, 0.3, 0.3, 1.0])
        add_flange(body, tool, radius)
    return any(seg.length > 2.5 * radius for seg in segs)


# MuJoCo treats a site whose offset from its body is within about 1e-6 of zero (or whose
# rotation is that close to the identity) as sitting exactly on the body frame, and drops
# the offset: up to 1e-6 m or rad of error. Such a site gets a child body of its own.
_SAMEFRAME = 1e-5


def _add_site(body: Any, name: str, body_T_site: FloatArray, **attrs: Any) -> None:
    p = body_T_site[:3, 3]
    q = matrix_to_quat(body_T_site[:3, :3])
    exact_rot = np.array_equal(body_T_site[:3, :3], np.eye(3))
    near_pos = bool(np.any(p != 0.0)) and float(np.abs(p).max()) < _SAMEFRAME
    near_rot = not exact_rot and float(np.abs(q - [1.0, 0.0, 0.0, 0.0]).max()) < _SAMEFRAME
    if near_pos or near_rot:
        holder = body.add("body", name=f"{name}_offset", **_pose_attrs(body_T_site))
        holder.add("site", dclass="frame", name=name, **attrs)
        return
    body.add("site", dclass="frame", name=name, **attrs, **_pose_attrs(body_T_site))


def _joint_inertia(root: Any, robot: SerialChain) -> FloatArray:
    """Diagonal of the joint-space inertia [kg m^2 or kg] over the workspace.

    The reflected inertia of a joint changes with the configuration (a vertical first axis
    sees almost none with the arm upright); the servo is tuned for the largest value over
    the home pose and a fixed set of random in-limit configurations, so that it keeps its
    bandwidth everywhere (elsewhere it is only stiffer, which the implicit damping absorbs).
    """
    model = compile_model(root.to_xml_string(precision=17), robot.name)
    data = mujoco.MjData(model)
    rng = np.random.default_rng(0)
    qs = np.vstack([zero_q(robot)[None], robot.random_q(_INERTIA_SAMPLES, rng)])
    diag = np.empty(qs.shape)
    full = np.zeros((model.nv, model.nv))
    for i, q in enumerate(qs):
        data.qpos[:] = q
        mujoco.mj_forward(model, data)
        mujoco.mj_fullM(model, data, full)
        diag[i] = np.diag(full)
    return np.asarray(diag.max(axis=0), dtype=float)


_INERTIA_SAMPLES = 64


def robot_xml(robot: SerialChain, settings: SimSettings | None = None) -> str:
    """The text of ``models/<robot>/<robot>.xml``."""
    header = f"<!-- Generated by `kinsim build` from {robot.name}.toml; do not edit. -->\n"
    return header + to_xml(robot_model(robot, settings).root)


def scene_xml(robot: SerialChain) -> str:
    """The text of ``models/<robot>/scene.xml``: the robot, camera and light
    (:mod:`kinsim.physics.scene`)."""
    q = robot.random_q(16, np.random.default_rng(0))
    heights = robot.fk_all(q)[..., 2, 3]
    flat = float(np.ptp(heights)) < 1e-9 * max(1.0, robot.reach)
    elevation = scene.FLAT_ELEVATION if flat else scene.ELEVATION
    return scene.scene_xml(robot.name, robot_xml(robot), elevation=elevation)
