"""The lecture's closed chains in MuJoCo: MJCF, simulation, and the loop check.

Geometry and IK come from :mod:`kinsim.linkages` (read-only here); this module turns a
:class:`~kinsim.linkages.FiveBar` or :class:`~kinsim.linkages.Quadruped` into a MuJoCo
model and simulates it.

**Five-bar** (``models/fivebar/fivebar.xml``): in the world x-y plane, hinges on z. The
left chain is ``crank_left`` (hinge ``t1`` at O, absolute angle) and ``coupler_left``
(hinge ``b`` at B, reading ``t2 - t1``) with sites ``A`` and ``E``; the right chain is
``crank_right`` (hinge ``t3`` at D) and ``coupler_right`` (hinge ``c`` at C, ``t4 - t3``)
with site ``A_right``. ``<equality><connect site1="A" site2="A_right"/>`` closes the loop
at A. Position actuators drive ``t1`` and ``t3`` (the actuated angles).

**Quadruped** (``models/doggy/doggy.xml``): the lecture's x-y plane (y up) is mapped onto
the world x-z plane by the body ``plane`` (``Rx(90 deg)``), so gravity acts along the
lecture's -y. The ``torso`` is a planar floating body (slides ``x_B``, ``y_B``, hinge
``phi_B``: qpos is the lecture's body pose). Each leg is a thigh (hip hinge, relative to
the body) and a shank (knee hinge, relative to the thigh) whose tip site ``*_foot`` is
pinned by a ``connect`` equality to a ground site ``*_ground`` at the fixed foot point.
Position actuators drive ``theta_1 .. theta_4`` (hips and knees), the joints the lecture
solves for. Every moving body is gravity-compensated, as in the serial robots (without it
the torso's 2 kg sag about 8 mm against the servos).

Equality constraints use ``solref = (2 timestep, 1)`` (FIELD-NOTES: the default leaves a
0.2 mm gap) and the default timestep is 0.5 ms.

:class:`LinkageSimulation` steps the model through :func:`kinsim.sim.rollout` and returns
a :class:`LinkageTrace`; :func:`linkage_consistency` is ``kinsim check fivebar|doggy``.
"""

from __future__ import annotations

import math
import time as _time
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from kinsim._mujoco import mjcf, mujoco
from kinsim.errors import KinsimError, ShapeError, SimulationError
from kinsim.linkages import (
    FiveBar,
    Quadruped,
    fivebar_forward,
    fivebar_joint_angles,
    quadruped_ik,
)
from kinsim.mjcf import SettingsError, SimSettings, _round, scene_text, to_xml
from kinsim.sim import rollout
from kinsim.transforms import FloatArray

__all__ = [
    "LINKAGE_SETTINGS",
    "LinkageCheck",
    "LinkageSimulation",
    "LinkageTrace",
    "linkage_consistency",
    "linkage_model",
    "linkage_scene_xml",
    "linkage_xml",
]

LINKAGE_SETTINGS = SimSettings(timestep=0.0005)
"""Default physics settings of the closed chains (0.5 ms step)."""

Linkage = FiveBar | Quadruped

_RADIUS = 0.012  # link capsule radius [m]
_DENSITY = 2.0  # link mass per length [kg/m]
_JOINT_MASS = 0.1  # mass at each joint [kg]
_ARMATURE = 0.002  # reflected rotor inertia [kg m^2]


def _defaults(root: Any, settings: SimSettings) -> None:
    root.compiler.angle = "radian"
    root.compiler.autolimits = "true"
    root.option.timestep = settings.timestep
    root.option.integrator = settings.integrator
    root.option.gravity = [0.0, 0.0, -9.81 if settings.gravity else 0.0]
    d = root.default
    # Linkage links pass through each other in the plane: no contacts at all.
    d.geom.contype = 0
    d.geom.conaffinity = 0
    d.geom.group = 2
    d.geom.rgba = [0.75, 0.76, 0.8, 1.0]
    d.site.size = [_RADIUS * 0.6]
    d.site.group = 4
    d.site.rgba = [1.0, 0.3, 0.3, 1.0]
    d.joint.armature = _ARMATURE
    d.joint.damping = 0.01
    d.equality.solref = [2.0 * settings.timestep, 1.0]


def _bar(body: Any, name: str, length: float) -> None:
    """A straight link along the body's x axis: capsule, explicit inertial."""
    m = _DENSITY * length
    mass = m + _JOINT_MASS
    com = 0.5 * length * m / mass
    r2 = _RADIUS**2
    # Rod about its own centre plus the joint mass at x = 0, both moved to the COM.
    i_perp = m * (3 * r2 + length**2) / 12 + m * (0.5 * length - com) ** 2 + _JOINT_MASS * com**2
    i_axial = 0.5 * m * r2 + 0.4 * _JOINT_MASS * r2
    body.add("inertial", pos=[com, 0.0, 0.0], mass=mass, diaginertia=[i_axial, i_perp, i_perp])
    body.add(
        "geom", name=f"{name}_geom", type="capsule", size=[_RADIUS], fromto=[0, 0, 0, length, 0, 0]
    )


def _servos(
    root: Any,
    joints: list[str],
    settings: SimSettings,
    home_qpos: FloatArray,
    loops: list[tuple[str, str]],
) -> None:
    """Position actuators with ``kp = I w^2``, ``kv = 2 zeta I w`` (see :mod:`kinsim.mjcf`).

    ``I`` is the inertia the actuator feels in the *closed* chain at home: the inverse of
    the diagonal of ``P = M^-1 - M^-1 J^T (J M^-1 J^T)^+ J M^-1`` (``J`` the loop
    constraints' Jacobian), so the torso's mass moved through the legs counts.
    """
    model = mujoco.MjModel.from_xml_string(to_xml(root))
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
    w, zeta = settings.bandwidth, settings.dampratio
    for name in joints:
        dof = model.jnt_dofadr[model.joint(name).id]
        inertia = 1.0 / float(proj[dof, dof])
        root.actuator.add(
            "position",
            name=name,
            joint=name,
            kp=_round(inertia * w * w),
            kv=_round(2.0 * zeta * inertia * w),
            ctrllimited="true",
            ctrlrange=[-math.pi, math.pi],
        )


def fivebar_home_qpos(fb: FiveBar) -> FloatArray:
    """qpos ``(t1, t2 - t1, t3, t4 - t3)`` [rad] of the home pose."""
    return np.asarray(fivebar_joint_angles(fb.home_angles())[:4], dtype=float)


def quadruped_home_qpos(qd: Quadruped) -> FloatArray:
    """qpos ``(x_B, y_B, phi_B, theta_1 .. theta_4)`` of the home pose."""
    return np.concatenate([np.array(qd.home, dtype=float), qd.home_angles()])


def fivebar_model(fb: FiveBar, settings: SimSettings = LINKAGE_SETTINGS) -> Any:
    """The five-bar's MJCF (``dm_control.mjcf.RootElement``)."""
    root = mjcf.RootElement(model=fb.name)
    _defaults(root, settings)
    wb = root.worldbody
    wb.add("site", name="O", pos=[0.0, 0.0, 0.0])
    wb.add("site", name="D", pos=[fb.d, 0.0, 0.0])
    crank_l = wb.add("body", name="crank_left")
    crank_l.add("joint", name="t1", type="hinge", axis=[0, 0, 1])
    _bar(crank_l, "crank_left", fb.l1)
    coupler_l = crank_l.add("body", name="coupler_left", pos=[fb.l1, 0.0, 0.0])
    coupler_l.add("joint", name="b", type="hinge", axis=[0, 0, 1])
    _bar(coupler_l, "coupler_left", max(fb.l2, fb.l5))
    coupler_l.add("site", name="B", pos=[0.0, 0.0, 0.0])
    coupler_l.add("site", name="A", pos=[fb.l5, 0.0, 0.0])
    coupler_l.add("site", name="E", pos=[fb.l2, 0.0, 0.0], rgba=[0.2, 0.6, 1.0, 1.0])
    crank_r = wb.add("body", name="crank_right", pos=[fb.d, 0.0, 0.0])
    crank_r.add("joint", name="t3", type="hinge", axis=[0, 0, 1])
    _bar(crank_r, "crank_right", fb.l3)
    coupler_r = crank_r.add("body", name="coupler_right", pos=[fb.l3, 0.0, 0.0])
    coupler_r.add("joint", name="c", type="hinge", axis=[0, 0, 1])
    _bar(coupler_r, "coupler_right", fb.l4)
    coupler_r.add("site", name="C", pos=[0.0, 0.0, 0.0])
    coupler_r.add("site", name="A_right", pos=[fb.l4, 0.0, 0.0])
    root.equality.add("connect", name="loop_A", site1="A", site2="A_right")
    home = fivebar_home_qpos(fb)
    _servos(root, ["t1", "t3"], settings, home, [("A", "A_right")])
    root.keyframe.add("key", name="home", qpos=[float(v) for v in home], ctrl=[home[0], home[2]])
    return root


def quadruped_model(qd: Quadruped, settings: SimSettings = LINKAGE_SETTINGS) -> Any:
    """The quadruped's MJCF (``dm_control.mjcf.RootElement``)."""
    root = mjcf.RootElement(model=qd.name)
    _defaults(root, settings)
    half = math.sqrt(0.5)
    plane = root.worldbody.add("body", name="plane", quat=[half, half, 0.0, 0.0])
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
        size=[2 * _RADIUS],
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
        shank = thigh.add("body", name=f"{tag}_shank", pos=[leg.thigh, 0.0, 0.0], gravcomp=1)
        shank.add("joint", name=knee_j, type="hinge", axis=[0, 0, 1])
        _bar(shank, f"{tag}_shank", leg.shank)
        shank.add("site", name=f"{tag}_knee", pos=[0.0, 0.0, 0.0])
        shank.add("site", name=f"{tag}_foot", pos=[leg.shank, 0.0, 0.0])
        plane.add("site", name=f"{tag}_ground", pos=[*leg.foot, 0.0], rgba=[0.2, 0.6, 1.0, 1.0])
        root.equality.add("connect", name=f"{tag}_pin", site1=f"{tag}_foot", site2=f"{tag}_ground")
        joints += [hip_j, knee_j]
    home = quadruped_home_qpos(qd)
    loops = [(f"{tag}_foot", f"{tag}_ground") for tag in ("rear", "front")]
    _servos(root, joints, settings, home, loops)
    root.keyframe.add(
        "key", name="home", qpos=[float(v) for v in home], ctrl=[float(v) for v in home[3:]]
    )
    return root


def linkage_model(linkage: Linkage, settings: SimSettings = LINKAGE_SETTINGS) -> Any:
    """The MJCF of a five-bar or a quadruped."""
    if isinstance(linkage, FiveBar):
        return fivebar_model(linkage, settings)
    return quadruped_model(linkage, settings)


def linkage_xml(linkage: Linkage) -> str:
    """The text of ``models/<name>/<name>.xml``."""
    header = "<!-- Generated by `kinsim build` from linkage.toml; do not edit. -->\n"
    return header + to_xml(linkage_model(linkage))


def linkage_scene_xml(linkage: Linkage) -> str:
    """The text of ``models/<name>/scene.xml``."""
    if isinstance(linkage, FiveBar):
        size = linkage.l1 + max(linkage.l2, linkage.l5) + abs(linkage.d)
        return scene_text(linkage.name, [linkage.d / 2, 0.2, 0.0], size, -0.05, "coupler_left")
    size = float(np.linalg.norm(np.subtract(linkage.front.hip, linkage.rear.hip)))
    return scene_text(linkage.name, [0.0, 0.0, linkage.home[1]], size, -_RADIUS, "torso")


# ---------------------------------------------------------------------------------------
# Simulation


@dataclass(frozen=True)
class LinkageTrace:
    """What a closed-chain run recorded, one row per sample.

    Attributes:
        time: ``(T,)`` [s].
        qpos: ``(T, njoint)`` joint readings in ``joint_names`` order [rad, m].
        actuated: ``(T, nact)`` the actuated joints' readings [rad].
        cmd: ``(T, nact)`` the commands [rad].
        end: Five-bar: ``(T, 2)`` end point E [m]; quadruped: ``(T, 3)`` body pose
            ``(x_B, y_B, phi_B)`` [m, m, rad].
        closure: ``(T,)`` largest loop gap [m] (A to A_right; each foot to its ground point).
        site_poses: ``(T, nsite, 4, 4)`` world frame; ``site_names`` their names.
        body_poses: ``(T, nbody, 4, 4)`` world frame; ``body_names`` their names.
    """

    time: FloatArray
    qpos: FloatArray
    actuated: FloatArray
    cmd: FloatArray
    end: FloatArray
    closure: FloatArray
    site_poses: FloatArray
    body_poses: FloatArray
    joint_names: list[str] = field(default_factory=list)
    actuated_names: list[str] = field(default_factory=list)
    site_names: list[str] = field(default_factory=list)
    body_names: list[str] = field(default_factory=list)


class LinkageSimulation:
    """A compiled five-bar or quadruped with its servos.

    Attributes:
        linkage: The parameters.
        settings: Physics settings.
        model, data: MuJoCo model and data (data holds the last state after a run).
        joint_names: Every joint; ``actuated_names``: the driven ones.
        site_names, body_names: What a trace records.
        home_cmd: ``(nact,)`` actuator commands of the home pose [rad].
    """

    def __init__(self, linkage: Linkage, settings: SimSettings = LINKAGE_SETTINGS) -> None:
        self.linkage = linkage
        self.settings = settings
        self.xml = to_xml(linkage_model(linkage, settings))
        self.model = mujoco.MjModel.from_xml_string(self.xml)
        self.data = mujoco.MjData(self.model)
        m = self.model
        self.joint_names = [m.joint(j).name for j in range(m.njnt)]
        self.actuated_names = [m.joint(m.actuator_trnid[a, 0]).name for a in range(m.nactuator)]
        self.site_names = [m.site(s).name for s in range(m.nsite)]
        self.body_names = [m.body(b).name for b in range(1, m.nbody)]
        self._act_dof = np.array([m.jnt_dofadr[m.actuator_trnid[a, 0]] for a in range(m.nactuator)])
        self.kv = -m.actuator_biasprm[:, 2].copy()
        self.inertia = self.kv / (2.0 * settings.dampratio * settings.bandwidth)
        self.home_cmd = m.key_ctrl[0].copy()
        if isinstance(linkage, FiveBar):
            pairs = [("A", "A_right")]
        else:
            pairs = [("rear_foot", "rear_ground"), ("front_foot", "front_ground")]
        self._loops = [(m.site(a).id, m.site(b).id) for a, b in pairs]
        self._batches: dict[int, Any] = {}

    def _batch(self, nsim: int) -> Any:
        from mujoco import batch

        b = self._batches.get(nsim)
        if b is None:
            b = batch.Batch(self.model, nsim=nsim, nthread=0)
            for name in ("site_xpos", "site_xmat", "xpos", "xmat"):
                b.bind(name)
            self._batches = {nsim: b}
        return b

    def initial_qpos(self, cmd0: FloatArray, body0: FloatArray | None = None) -> FloatArray:
        """An assembled qpos for first commands ``(B, nact)`` (``body0``: quadruped poses)."""
        lk = self.linkage
        if isinstance(lk, FiveBar):
            pose = fivebar_forward(lk, cmd0[:, 0], cmd0[:, 1])
            k = pose.modes.index(lk.home_mode)
            if not np.all(pose.valid[:, k]):
                raise SimulationError("five-bar: the first command cannot be assembled", 0.0)
            return np.asarray(fivebar_joint_angles(pose.angles[:, k])[:, :4], dtype=float)
        body = np.tile(np.array(lk.home), (cmd0.shape[0], 1)) if body0 is None else body0
        return np.concatenate([body, cmd0], axis=1)

    def run(
        self,
        time: ArrayLike,
        cmd: ArrayLike,
        cmd_vel: ArrayLike | None = None,
        body0: ArrayLike | None = None,
    ) -> LinkageTrace:
        """Drive the actuated joints along commands, one step per sample.

        The state starts assembled at the first command: for the five-bar from the
        forward solution in the home assembly mode, for the quadruped at ``body0``
        (default: the home body pose) with the legs at the first command.

        Args:
            time: ``(T,)`` sample times, ``timestep`` apart [s].
            cmd: ``(T, nact)`` commands of the actuated joints [rad].
            cmd_vel: ``(T, nact)`` their velocity setpoints [rad/s] (differentiated if None).
            body0: ``(3,)`` initial quadruped body pose.

        Returns:
            The trace.
        """
        c = np.asarray(cmd, dtype=float)
        cv = None if cmd_vel is None else np.asarray(cmd_vel, dtype=float)[None]
        b0 = None if body0 is None else np.asarray(body0, dtype=float).reshape(1, 3)
        return self.run_many(time, c[None], cv, b0)[0]

    def run_many(
        self,
        time: ArrayLike,
        cmd: ArrayLike,
        cmd_vel: ArrayLike | None = None,
        body0: ArrayLike | None = None,
    ) -> list[LinkageTrace]:
        """:meth:`run` for ``(B, T, nact)`` commands at once (``body0``: ``(B, 3)``)."""
        t = np.asarray(time, dtype=float)
        m = self.model
        nact = m.nactuator
        if t.ndim != 1 or t.size == 0:
            raise ShapeError("time", "(T,) with T >= 1", t.shape)
        n = t.size
        c = np.asarray(cmd, dtype=float)
        if c.ndim != 3 or c.shape[1:] != (n, nact) or c.shape[0] == 0:
            raise ShapeError("cmd", f"(B, {n}, {nact})", c.shape)
        dt = self.settings.timestep
        if n > 1 and not np.allclose(np.diff(t), dt, rtol=1e-9, atol=1e-12):
            raise SettingsError("timestep", f"time samples must be {dt} s apart (one step each)")
        if not np.all(np.isfinite(c)):
            raise SimulationError("commands are not finite", float(t[0]))
        if cmd_vel is None:
            cv = np.gradient(c, t, axis=1) if n > 1 else np.zeros_like(c)
        else:
            cv = np.asarray(cmd_vel, dtype=float)
            if cv.shape != c.shape:
                raise ShapeError("cmd_vel", str(c.shape), cv.shape)
        nsim = c.shape[0]
        qfrc = np.zeros((nsim, n, m.nv))
        if self.settings.feedforward:
            acc = np.gradient(cv, t, axis=1) if n > 1 else np.zeros_like(c)
            qfrc[:, :, self._act_dof] = self.kv * cv + self.inertia * acc
        b0 = None if body0 is None else np.asarray(body0, dtype=float).reshape(nsim, 3)
        qpos0 = self.initial_qpos(c[:, 0], b0)
        qvel0 = np.zeros((nsim, m.nv))
        sites = np.arange(m.nsite)
        bodies = np.arange(1, m.nbody)
        out = rollout(self._batch(nsim), t, dt, qpos0, qvel0, c, qfrc, sites, bodies)
        spec = int(mujoco.mjtState.mjSTATE_INTEGRATION)
        mujoco.mj_setState(m, self.data, np.asarray(self._batch(nsim).state[0]), spec)
        mujoco.mj_forward(m, self.data)
        gaps = np.stack(
            [
                np.linalg.norm(
                    out.site_poses[:, :, i, :3, 3] - out.site_poses[:, :, j, :3, 3], axis=-1
                )
                for i, j in self._loops
            ],
            axis=-1,
        ).max(axis=-1)
        qadr = np.array([m.jnt_qposadr[j] for j in range(m.njnt)])
        qpos = out.qpos[:, :, qadr]
        act = np.stack(
            [out.qpos[:, :, m.jnt_qposadr[m.actuator_trnid[a, 0]]] for a in range(nact)], axis=-1
        )
        if isinstance(self.linkage, FiveBar):
            e = m.site("E").id
            end = out.site_poses[:, :, e, :2, 3]
        else:
            end = out.qpos[:, :, :3]
        return [
            LinkageTrace(
                time=t.copy(),
                qpos=qpos[i],
                actuated=act[i],
                cmd=c[i].copy(),
                end=end[i],
                closure=gaps[i],
                site_poses=out.site_poses[i],
                body_poses=out.body_poses[i],
                joint_names=list(self.joint_names),
                actuated_names=list(self.actuated_names),
                site_names=list(self.site_names),
                body_names=list(self.body_names),
            )
            for i in range(nsim)
        ]


# ---------------------------------------------------------------------------------------
# Consistency check of the closed chains

LOOP_TOLERANCE = 1e-5
"""Pass bound of the loop closure and of the simulated-vs-solver figures [m, rad]."""


@dataclass(frozen=True)
class LinkageCheck:
    """Simulated closed chain against the linkage solver, after settling.

    Attributes:
        robot: Linkage name.
        samples: Number of random targets.
        closure_error: Largest loop gap at the end of the runs [m].
        position_error: Five-bar: end point E against the solver's forward solution of the
            simulated cranks; quadruped: hip points against the solver's step 1 [m].
        angle_error: Passive / leg joint angles against the solver [rad].
        tracking_error: Actuated joints (five-bar) or body pose (quadruped) against the
            commands [rad or m].
        tolerance: Pass bound of closure, position and angle errors.
        seconds: Wall time [s].
    """

    robot: str
    samples: int
    closure_error: float
    position_error: float
    angle_error: float
    tracking_error: float
    tolerance: float
    seconds: float

    @property
    def passed(self) -> bool:
        """Closure, position and angle errors within the tolerance."""
        return max(self.closure_error, self.position_error, self.angle_error) <= self.tolerance

    def to_dict(self) -> dict[str, Any]:
        """Plain dictionary, for JSON."""
        out = asdict(self)
        out["passed"] = self.passed
        return out


def _ramp(t: FloatArray, move: float) -> FloatArray:
    """Smooth 0 -> 1 over ``move`` seconds (cosine), then 1."""
    s = np.clip(t / move, 0.0, 1.0)
    return 0.5 - 0.5 * np.cos(np.pi * s)


def _wrap(a: FloatArray) -> FloatArray:
    return np.asarray(np.angle(np.exp(1j * a)), dtype=float)


def linkage_consistency(
    linkage: Linkage,
    samples: int = 64,
    seed: int = 0,
    tolerance: float = LOOP_TOLERANCE,
    move: float = 0.4,
    settle: float = 0.3,
) -> LinkageCheck:
    """Move to random targets, let the simulation settle, compare with the solver.

    Five-bar: random crank angles within 25 deg of home (home assembly mode); after
    settling, the simulated passive angles and end point E are compared with
    :func:`~kinsim.linkages.fivebar_forward` of the simulated crank angles. Quadruped: random
    body poses near home, commanded through :func:`~kinsim.linkages.quadruped_ik` along a
    smooth path; after settling, the simulated leg angles are compared with the IK of the
    simulated body pose.
    """
    start = _time.perf_counter()
    rng = np.random.default_rng(seed)
    sim = LinkageSimulation(linkage)
    dt = sim.settings.timestep
    t: FloatArray = np.arange(round((move + settle) / dt) + 1, dtype=float) * dt
    s = _ramp(t, move)[None, :, None]
    if isinstance(linkage, FiveBar):
        home = sim.home_cmd
        targets = np.empty((0, 2))
        while targets.shape[0] < samples:
            cand = home + rng.uniform(-1, 1, (samples, 2)) * math.radians(25.0)
            pose = fivebar_forward(linkage, cand[:, 0], cand[:, 1])
            targets = np.vstack([targets, cand[pose.valid[:, 0]]])
        targets = targets[:samples]
        cmd = home + (targets - home)[:, None, :] * s
        traces = sim.run_many(t, cmd)
        final = np.array([tr.qpos[-1] for tr in traces])  # t1, b, t3, c
        sol = fivebar_forward(linkage, final[:, 0], final[:, 2])
        k = sol.modes.index(linkage.home_mode)
        want = fivebar_joint_angles(sol.angles[:, k])
        angle = np.abs(_wrap(final[:, [1, 3]] - want[:, [1, 3]])).max()
        position = np.linalg.norm(
            np.array([tr.end[-1] for tr in traces]) - sol.end[:, k], axis=-1
        ).max()
        tracking = np.abs(_wrap(final[:, [0, 2]] - targets)).max()
    else:
        home_body = np.array(linkage.home)
        branch = f"{linkage.rear.knee}/{linkage.front.knee}"
        targets = home_body + rng.uniform(-1, 1, (samples, 3)) * np.array(
            [0.04, 0.03, math.radians(8.0)]
        )
        path = home_body + (targets - home_body)[:, None, :] * s  # (B, T, 3)
        ik = quadruped_ik(linkage, path.reshape(-1, 3))
        k = ik.branches.index(branch)
        if not np.all(ik.valid[:, k]):
            raise KinsimError(f"{linkage.name}: a random body pose near home is unreachable")
        cmd = ik.angles[:, k].reshape(samples, t.size, 4)
        traces = sim.run_many(t, cmd, body0=np.tile(home_body, (samples, 1)))
        body = np.array([tr.end[-1] for tr in traces])
        legs = np.array([tr.actuated[-1] for tr in traces])
        qsol = quadruped_ik(linkage, body)
        angle = np.abs(_wrap(legs - qsol.angles[:, k])).max()
        hips_sim = np.array(
            [
                [
                    tr.site_poses[-1, tr.site_names.index(h), [0, 2], 3]
                    for h in ("rear_hip", "front_hip")
                ]
                for tr in traces
            ]
        )
        position = np.linalg.norm(hips_sim - qsol.hips, axis=-1).max()
        tracking = np.abs(body - targets).max()
    closure = max(float(tr.closure[-1]) for tr in traces)
    return LinkageCheck(
        robot=linkage.name,
        samples=samples,
        closure_error=closure,
        position_error=float(position),
        angle_error=float(angle),
        tracking_error=float(tracking),
        tolerance=tolerance,
        seconds=_time.perf_counter() - start,
    )
