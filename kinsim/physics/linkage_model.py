"""The lecture's closed chains as MuJoCo models (MJCF): the five-bar and the quadruped.

Geometry comes from :mod:`kinsim.model.fivebar` and :mod:`kinsim.model.quadruped`.

Both stand in the world's vertical x-z plane (the lecture's y up), inside a static body
``plane`` placed by the mechanism's ``task_frame``, on a floor at z = 0 (drawn, never
colliding). Drawn besides the links, all visual: a pin at every hinge (``*_pivot``), the
five-bar's ground link (``ground_link``, a block under O and D on the floor) and the
quadruped's feet on pads (``*_pad``).

**Five-bar** (``models/fivebar/fivebar.xml``): in the plane, hinges on its normal, the
pivots ``PIVOT_HEIGHT`` above the floor; every moving body gravity-compensated (gravity
now acts in the plane), so the dynamics are those of the flat linkage. The
left chain is ``crank_left`` (hinge ``t1`` at O, absolute angle) and ``coupler_left``
(hinge ``b`` at B, reading ``t2 - t1``) with sites ``A`` and ``E``; the right chain is
``crank_right`` (hinge ``t3`` at D) and ``coupler_right`` (hinge ``c`` at C, ``t4 - t3``)
with site ``A_right``. ``<equality><connect site1="A" site2="A_right"/>`` closes the loop
at A. Position actuators drive ``t1`` and ``t3`` (the actuated angles).

**Quadruped** (``models/doggy/doggy.xml``): the lecture's x-y plane (y up) is mapped onto
the world x-z plane by the body ``plane`` (``Rx(90 deg)``, the feet ``FOOT_HEIGHT`` above
the floor), so gravity acts along the lecture's -y. The ``torso`` is a planar floating
body (slides ``x_B``, ``y_B``, hinge ``phi_B``: qpos is the lecture's body pose). Each leg
is a thigh (hip hinge, relative to the body) and a shank (knee hinge, relative to the
thigh) whose tip site ``*_foot`` is pinned by a ``connect`` equality to a ground site
``*_ground`` at the fixed foot point. Position actuators drive ``theta_1 .. theta_4``
(hips and knees), the joints the lecture solves for. Every moving body is
gravity-compensated, as in the serial robots (without it the torso's 2 kg sag about 8 mm
against the servos).

Equality constraints use ``solref = (2 timestep, 1)`` (FIELD-NOTES: the default leaves a
0.2 mm gap) and the default timestep is 0.5 ms.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from kinsim.model.fivebar import PIVOT_HEIGHT, FiveBar, fivebar_joint_angles
from kinsim.model.linkage import PLANE_QUAT
from kinsim.model.quadruped import FOOT_HEIGHT, Quadruped
from kinsim.model.transforms import FloatArray
from kinsim.physics import engine
from kinsim.physics.engine import compile_model, mujoco
from kinsim.physics.settings import LINKAGE_SETTINGS, SimSettings
from kinsim.physics.xml import (
    Built,
    Servos,
    add_floor,
    add_materials,
    add_options,
    servo_gains,
    to_xml,
)

FLOOR_Z = 0.0
"""Height of the scene's floor [m] (the pivots and feet stand above it)."""
RADIUS = 0.012  # link capsule radius [m]
_DENSITY = 2.0  # link mass per length [kg/m]
_JOINT_MASS = 0.1  # mass at each joint [kg]
_ARMATURE = 0.002  # reflected rotor inertia [kg m^2]


def loop_solref(timestep: float) -> list[float]:
    """The loops' equality constraint ``solref``: a time constant of two steps, critically
    damped (FIELD-NOTES: MuJoCo's default leaves a 0.2 mm gap)."""
    return [2.0 * timestep, 1.0]


def _defaults(root: Any, settings: SimSettings) -> None:
    add_options(root, settings)
    d = root.default
    # Linkage links pass through each other in the plane: no contacts at all.
    d.geom.contype = 0
    d.geom.conaffinity = 0
    d.geom.group = 2
    d.geom.rgba = [0.75, 0.76, 0.8, 1.0]
    d.geom.material = "robot"
    add_materials(root)
    add_floor(root, FLOOR_Z, 1.0)
    d.site.size = [RADIUS * 0.6]
    d.site.group = 4
    d.site.rgba = [1.0, 0.3, 0.3, 1.0]
    d.joint.armature = _ARMATURE
    d.joint.damping = 0.01
    d.equality.solref = loop_solref(settings.timestep)


def _bar(body: Any, name: str, length: float) -> None:
    """A straight link along the body's x axis: capsule, explicit inertial."""
    m = _DENSITY * length
    mass = m + _JOINT_MASS
    com = 0.5 * length * m / mass
    r2 = RADIUS**2
    # Rod about its own centre plus the joint mass at x = 0, both moved to the COM.
    i_perp = m * (3 * r2 + length**2) / 12 + m * (0.5 * length - com) ** 2 + _JOINT_MASS * com**2
    i_axial = 0.5 * m * r2 + 0.4 * _JOINT_MASS * r2
    body.add("inertial", pos=[com, 0.0, 0.0], mass=mass, diaginertia=[i_axial, i_perp, i_perp])
    body.add(
        "geom", name=f"{name}_geom", type="capsule", size=[RADIUS], fromto=[0, 0, 0, length, 0, 0]
    )


_PIVOT_RGBA = [0.25, 0.26, 0.28, 1.0]
_GROUND_RGBA = [0.36, 0.38, 0.42, 1.0]


def _pivot(body: Any, name: str, x: float, y: float, length: float = 1.5) -> None:
    """A pin drawn at a hinge: a short cylinder on the plane's normal (local z)."""
    body.add(
        "geom",
        name=f"{name}_pivot",
        type="cylinder",
        size=[1.8 * RADIUS],
        fromto=[x, y, -1.5 * RADIUS, x, y, length * RADIUS],
        rgba=_PIVOT_RGBA,
    )


def _ground(body: Any, name: str, x: tuple[float, float], y: tuple[float, float]) -> None:
    """A ground block in the plane, behind the links (local z > 0, away from the camera),
    spanning lecture ``x`` and ``y`` [m]."""
    body.add(
        "geom",
        name=name,
        type="box",
        pos=[0.5 * (x[0] + x[1]), 0.5 * (y[0] + y[1]), 2.5 * RADIUS],
        size=[0.5 * (x[1] - x[0]), 0.5 * (y[1] - y[0]), RADIUS],
        rgba=_GROUND_RGBA,
    )


def _servos(
    root: Any,
    joints: list[str],
    settings: SimSettings,
    home_qpos: FloatArray,
    loops: list[tuple[str, str]],
) -> Servos:
    """Position actuators with ``kp = I w^2``, ``kv = 2 zeta I w`` (see :mod:`kinsim.mjcf`).

    ``I`` is the inertia the actuator feels in the *closed* chain at home: the inverse of
    the diagonal of ``P = M^-1 - M^-1 J^T (J M^-1 J^T)^+ J M^-1`` (``J`` the loop
    constraints' Jacobian), so the torso's mass moved through the legs counts.
    """
    model = compile_model(to_xml(root), str(root.model))
    data = mujoco.MjData(model)
    data.qpos[:] = home_qpos
    mujoco.mj_forward(model, data)
    full = np.zeros((model.nv, model.nv))
    mujoco.mj_fullM(model, data, full)
    minv = np.linalg.inv(full)
    rows = []
    for a, b in loops:
        ja, jb = np.zeros((3, model.nv)), np.zeros((3, model.nv))
        mujoco.mj_jacSite(model, data, ja, None, model.site(a).id)
        mujoco.mj_jacSite(model, data, jb, None, model.site(b).id)
        rows.append(ja - jb)
    jac = np.vstack(rows)
    proj = minv - minv @ jac.T @ np.linalg.pinv(jac @ minv @ jac.T, rcond=1e-10) @ jac @ minv
    inertias = []
    for name in joints:
        dof = model.jnt_dofadr[model.joint(name).id]
        inertia = 1.0 / float(proj[dof, dof])
        inertias.append(inertia)
        kp, kv = servo_gains(inertia, settings.bandwidth, settings.dampratio)
        root.actuator.add(
            "position",
            name=name,
            joint=name,
            kp=kp,
            kv=kv,
            ctrllimited="true",
            ctrlrange=[-math.pi, math.pi],
        )
    return Servos(tuple(joints), np.array(inertias))


def _key(values: FloatArray) -> list[float]:
    """Keyframe values rounded to 1e-12: the home pose comes from a solver whose last bit
    differs between numpy builds, and a committed model must not depend on it."""
    return [round(float(v), 12) for v in values]


def fivebar_home_qpos(fb: FiveBar) -> FloatArray:
    """qpos ``(t1, t2 - t1, t3, t4 - t3)`` [rad] of the home pose."""
    return np.asarray(fivebar_joint_angles(fb.home_angles())[:4], dtype=float)


def quadruped_home_qpos(qd: Quadruped) -> FloatArray:
    """qpos ``(x_B, y_B, phi_B, theta_1 .. theta_4)`` of the home pose."""
    return np.concatenate([np.array(qd.home, dtype=float), qd.home_angles()])


def fivebar_model(fb: FiveBar, settings: SimSettings = LINKAGE_SETTINGS) -> Built:
    """The five-bar's MJCF (``dm_control.mjcf.RootElement``) and its servos."""
    root = engine.mjcf.RootElement(model=fb.name)
    _defaults(root, settings)
    # The lecture's plane stands vertically, the pivots on a stand (fb.task_frame).
    wb = root.worldbody.add(
        "body", name="plane", pos=[0.0, 0.0, PIVOT_HEIGHT], quat=list(PLANE_QUAT)
    )
    wb.add("site", name="O", pos=[0.0, 0.0, 0.0])
    wb.add("site", name="D", pos=[fb.d, 0.0, 0.0])
    lo, hi = min(0.0, fb.d), max(0.0, fb.d)
    _ground(wb, "ground_link", (lo - 3 * RADIUS, hi + 3 * RADIUS), (-PIVOT_HEIGHT, 2 * RADIUS))
    _pivot(wb, "O", 0.0, 0.0, 2.5)
    _pivot(wb, "D", fb.d, 0.0, 2.5)
    crank_l = wb.add("body", name="crank_left", gravcomp=1)
    crank_l.add("joint", name="t1", type="hinge", axis=[0, 0, 1])
    _bar(crank_l, "crank_left", fb.l1)
    coupler_l = crank_l.add("body", name="coupler_left", pos=[fb.l1, 0.0, 0.0], gravcomp=1)
    coupler_l.add("joint", name="b", type="hinge", axis=[0, 0, 1])
    _bar(coupler_l, "coupler_left", max(fb.l2, fb.l5))
    coupler_l.add("site", name="B", pos=[0.0, 0.0, 0.0])
    coupler_l.add("site", name="A", pos=[fb.l5, 0.0, 0.0])
    coupler_l.add("site", name="E", pos=[fb.l2, 0.0, 0.0], rgba=[0.2, 0.6, 1.0, 1.0])
    _pivot(coupler_l, "B", 0.0, 0.0)
    _pivot(coupler_l, "A", fb.l5, 0.0)
    coupler_l.add(
        "geom",
        name="E_point",
        type="sphere",
        size=[1.6 * RADIUS],
        pos=[fb.l2, 0.0, 0.0],
        rgba=[0.85, 0.3, 0.25, 1.0],
    )
    crank_r = wb.add("body", name="crank_right", pos=[fb.d, 0.0, 0.0], gravcomp=1)
    crank_r.add("joint", name="t3", type="hinge", axis=[0, 0, 1])
    _bar(crank_r, "crank_right", fb.l3)
    coupler_r = crank_r.add("body", name="coupler_right", pos=[fb.l3, 0.0, 0.0], gravcomp=1)
    coupler_r.add("joint", name="c", type="hinge", axis=[0, 0, 1])
    _bar(coupler_r, "coupler_right", fb.l4)
    coupler_r.add("site", name="C", pos=[0.0, 0.0, 0.0])
    coupler_r.add("site", name="A_right", pos=[fb.l4, 0.0, 0.0])
    _pivot(coupler_r, "C", 0.0, 0.0)
    root.equality.add("connect", name="loop_A", site1="A", site2="A_right")
    home = fivebar_home_qpos(fb)
    servos = _servos(root, ["t1", "t3"], settings, home, [("A", "A_right")])
    root.keyframe.add("key", name="home", qpos=_key(home), ctrl=_key(home[[0, 2]]))
    return Built(root, servos)


def quadruped_model(qd: Quadruped, settings: SimSettings = LINKAGE_SETTINGS) -> Built:
    """The quadruped's MJCF (``dm_control.mjcf.RootElement``) and its servos."""
    root = engine.mjcf.RootElement(model=qd.name)
    _defaults(root, settings)
    plane = root.worldbody.add(
        "body", name="plane", pos=[0.0, 0.0, FOOT_HEIGHT], quat=list(PLANE_QUAT)
    )
    torso = plane.add("body", name="torso", gravcomp=1)
    torso.add("joint", name="x_B", type="slide", axis=[1, 0, 0])
    torso.add("joint", name="y_B", type="slide", axis=[0, 1, 0])
    torso.add("joint", name="phi_B", type="hinge", axis=[0, 0, 1])
    hips = np.array([qd.rear.hip, qd.front.hip])
    span = float(np.linalg.norm(hips[1] - hips[0]))
    torso.add(
        "inertial",
        pos=[float(v) for v in hips.mean(axis=0)] + [0.0],
        mass=2.0,
        diaginertia=[0.01, 2.0 * span**2 / 12 + 0.005, 2.0 * span**2 / 12 + 0.005],
    )
    torso.add(
        "geom",
        name="torso_geom",
        type="capsule",
        size=[2 * RADIUS],
        fromto=[*qd.rear.hip, 0.0, *qd.front.hip, 0.0],
    )
    torso.add("site", name="B", pos=[0.0, 0.0, 0.0])
    joints = []
    for leg, tag, hip_j, knee_j in (
        (qd.rear, "rear", "theta_1", "theta_2"),
        (qd.front, "front", "theta_3", "theta_4"),
    ):
        thigh = torso.add("body", name=f"{tag}_thigh", pos=[*leg.hip, 0.0], gravcomp=1)
        thigh.add("joint", name=hip_j, type="hinge", axis=[0, 0, 1])
        _bar(thigh, f"{tag}_thigh", leg.thigh)
        thigh.add("site", name=f"{tag}_hip", pos=[0.0, 0.0, 0.0])
        _pivot(thigh, f"{tag}_hip", 0.0, 0.0)
        shank = thigh.add("body", name=f"{tag}_shank", pos=[leg.thigh, 0.0, 0.0], gravcomp=1)
        shank.add("joint", name=knee_j, type="hinge", axis=[0, 0, 1])
        _bar(shank, f"{tag}_shank", leg.shank)
        shank.add("site", name=f"{tag}_knee", pos=[0.0, 0.0, 0.0])
        _pivot(shank, f"{tag}_knee", 0.0, 0.0)
        shank.add("site", name=f"{tag}_foot", pos=[leg.shank, 0.0, 0.0])
        plane.add("site", name=f"{tag}_ground", pos=[*leg.foot, 0.0], rgba=[0.2, 0.6, 1.0, 1.0])
        fx, fy = leg.foot
        _pivot(plane, f"{tag}_foot", fx, fy, 2.5)
        _ground(plane, f"{tag}_pad", (fx - 0.035, fx + 0.035), (fy - FOOT_HEIGHT, fy))
        root.equality.add("connect", name=f"{tag}_pin", site1=f"{tag}_foot", site2=f"{tag}_ground")
        joints += [hip_j, knee_j]
    home = quadruped_home_qpos(qd)
    loops = [(f"{tag}_foot", f"{tag}_ground") for tag in ("rear", "front")]
    servos = _servos(root, joints, settings, home, loops)
    root.keyframe.add("key", name="home", qpos=_key(home), ctrl=_key(home[3:]))
    return Built(root, servos)
