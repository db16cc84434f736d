"""One simulation harness for every mechanism: drive the servos, step, read back.

:class:`Simulation` builds a mechanism's MJCF through its rig (:mod:`kinsim.physics.rigs`),
adds obstacles, compiles it once, and offers :meth:`Simulation.run` (one physics step per
command sample, returning a :class:`~kinsim.physics.rig.SimTrace`),
:meth:`Simulation.run_many` (many command trajectories at once), and, for joint vectors of
the model's joints, :meth:`Simulation.kinematics` (site poses, no dynamics) and
:meth:`Simulation.collisions` (contact with an obstacle, or self-contact between links).
The kinematic and collision variants of the model are compiled on first use.

Servo and feed-forward (the documented choice): each actuated joint has one MuJoCo
``position`` actuator, ``force = kp (ctrl - q) - kv qdot`` with ``ctrl = q_cmd``. A bare
position servo lags its command by about ``kv qd / kp``; so, with
``SimSettings.feedforward``, the generalised force ``kv qd_cmd + M_jj qdd_cmd`` is applied
as ``qfrc_applied`` (``M_jj`` the inertia the model builder tuned the servo for, ``kv`` the
compiled damping; ``qd_cmd`` given or differentiated from ``q_cmd``, ``qdd_cmd``
differentiated). Together with the actuator this is a PD law on position *and* velocity
setpoints with an inertial feed-forward; gravity is cancelled by ``gravcomp``.

Simulated time starts on the commands (the rig's initial state), one physics step per
sample; commands must be smooth when the feed-forward is on (they are differentiated).
Measured: PUMA 560, 0.5 rad sines at 0.5 Hz on all joints, gravity on, default settings:
tool within 0.19 mm of FK of the commands after 0.2 s (1 ms step, servo bandwidth 20 Hz);
without the feed-forward 26 mm.

Collisions: the dynamics model lets links touch the world (obstacles, floor) but not each
other; :meth:`Simulation.collisions` uses a copy where every collision capsule meets every
other one, except parent-child pairs and links joined only through bodies without
collision geometry. Short links (under 2.5 radii) carry no collision geometry.

Past the ~500-line guide on purpose: the one harness every mechanism kind runs through
(building, stepping, kinematics, collisions, inverse dynamics share one compiled model
and its indices).
"""

from __future__ import annotations

import copy
from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from kinsim.errors import ParameterError, SettingsError, ShapeError, SimulationError
from kinsim.model.mechanism import Mechanism
from kinsim.model.transforms import FloatArray, homogeneous, matrix_to_quat, rpy_to_matrix
from kinsim.physics.engine import batch, compile_model, mujoco
from kinsim.physics.rig import SimTrace
from kinsim.physics.rigs import rig_for
from kinsim.physics.rollout import Rollout, Stepper, rollout
from kinsim.physics.serial_dress import PEDESTAL, PEDESTAL_RADIUS
from kinsim.physics.settings import Obstacle, SimSettings
from kinsim.physics.stability import STATES, Stability, servo_stability
from kinsim.physics.stored import ModelText, stored_text
from kinsim.physics.world import World
from kinsim.physics.xml import (
    FEEDFORWARD,
    FLOOR,
    gravity_vector,
    servo_gains,
    to_xml,
)

__all__ = ["Obstacle", "SimSettings", "SimTrace", "Simulation"]

COLLISION_BLOCK = 256
"""Configurations a collision query hands MuJoCo's threads at once."""


def _add_obstacles(root: Any, obstacles: Sequence[Obstacle]) -> None:
    """Obstacle geoms in the world body: they collide with the robot's links in the
    dynamics (``contype`` 1, ``conaffinity`` 2; the collision variant sets both to 1)."""
    names: set[str] = set()
    for ob in obstacles:
        if ob.name in names:
            raise SettingsError("Obstacle.name", f"expected unique names, got {ob.name!r} twice")
        names.add(ob.name)
        quat = matrix_to_quat(rpy_to_matrix(np.array(ob.rpy)))
        root.worldbody.add(
            "geom",
            name=f"obstacle_{ob.name}",
            type=ob.kind,
            size=list(ob.size),
            pos=list(ob.pos),
            quat=[float(v) for v in quat],
            contype=1,
            conaffinity=2,
            rgba=[0.8, 0.2, 0.2, 0.5],
        )


def _poses(xpos: FloatArray, xmat: FloatArray) -> FloatArray:
    """``(..., 3)`` positions and ``(..., 9)`` row-major rotations to ``(..., 4, 4)``."""
    return homogeneous(xmat.reshape((*xmat.shape[:-1], 3, 3)), xpos)


class Simulation:
    """A compiled MuJoCo model of a mechanism, its servos, and optional obstacles.

    Attributes:
        mechanism: The mechanism (a :class:`~kinsim.ik.robot.Robot`, a five-bar, ...).
        rig: Its MuJoCo side.
        settings: Physics settings.
        obstacles: The obstacles in the model.
        model: ``mujoco.MjModel`` used for dynamics.
        data: ``mujoco.MjData``; holds the last state after :meth:`run`.
        joint_names: Every joint of the model; ``actuated_names``: the driven ones.
        site_names, body_names: What a trace records.
        kv: ``(nact,)`` compiled servo damping [N m s/rad or N s/m].
        inertia: ``(nact,)`` the inertia each servo was tuned for.
        xml: The model text.
    """

    def __init__(
        self,
        mechanism: Mechanism,
        settings: SimSettings | None = None,
        obstacles: Sequence[Obstacle] = (),
    ) -> None:
        self.mechanism = mechanism
        self.rig = rig_for(mechanism)
        self.settings = settings if settings is not None else self.rig.default_settings
        self.obstacles = tuple(obstacles)
        made = stored_text(mechanism, self.settings, self.obstacles, self._made)
        self._xml: str | None = made.xml
        self.model = compile_model(made.xml, mechanism.name)
        self.data = mujoco.MjData(self.model)
        m = self.model
        self.joint_names = tuple(m.joint(j).name for j in range(m.njnt))
        self.actuated_names = made.joints
        sites, bodies = self.rig.recorded(m)
        self.site_names, self.body_names = tuple(sites), tuple(bodies)
        self._site_ids = np.array([m.site(s).id for s in sites], dtype=int)
        self._body_ids = np.array([m.body(b).id for b in bodies], dtype=int)
        self._qadr = np.array([m.jnt_qposadr[m.joint(n).id] for n in self.joint_names])
        self._vadr = np.array([m.jnt_dofadr[m.joint(n).id] for n in self.joint_names])
        self._act_q = np.array([m.jnt_qposadr[m.joint(n).id] for n in self.actuated_names])
        self._act_v = np.array([m.jnt_dofadr[m.joint(n).id] for n in self.actuated_names])
        # kv per servo as compiled: force = kp (ctrl - q) - kv qdot.
        nact = len(self.actuated_names)
        self.kv = -m.actuator_biasprm[:nact, 2].copy()
        jid = [m.joint(n).id for n in self.actuated_names]
        limited = np.asarray(m.jnt_actfrclimited[jid], dtype=bool)
        self.torque_limits = np.where(limited, m.jnt_actfrcrange[jid, 1], np.inf)
        """``(nact,)`` each driven joint's motor limit [N m | N]; inf where none."""
        slide = int(mujoco.mjtJoint.mjJNT_SLIDE)
        self.force_units = tuple("N" if m.jnt_type[j] == slide else "N m" for j in jid)
        """The unit of each driven joint's torque: ``N m``, or ``N`` for a slide."""
        self._inverse: tuple[Any, Any] | None = None
        self._check_settings()
        self.inertia = np.asarray(made.inertia, dtype=float)
        self._variants: dict[str, Any] = {}
        self._batches: dict[tuple[str, int], Any] = {}
        # The simulation a with_settings copy came from, whose collision model, batches and
        # world checks it uses (no servo gain touches them); None: its own.
        self._collider: Simulation | None = None

    def _made(self) -> ModelText:
        """The model's MJCF text under this simulation's settings, written by its rig, and
        its servos (:func:`~kinsim.physics.stored.stored_text` keeps them)."""
        built = self.rig.build(self.settings)
        _add_obstacles(built.root, self.obstacles)
        # The feed-forward acts through a motor on each driven joint, beside its servo:
        # the joint's torque limit (actuatorfrcrange) clamps their sum, gravity included.
        for name in built.servos.joints:
            built.root.actuator.add(
                "motor", name=f"{name}{FEEDFORWARD}", joint=name, ctrllimited="false"
            )
        inertia = tuple(float(v) for v in np.asarray(built.servos.inertia, dtype=float))
        return ModelText(to_xml(built.root), tuple(built.servos.joints), inertia)

    @property
    def xml(self) -> str:
        """The model text (a :meth:`with_settings` copy writes its own on first use)."""
        if self._xml is None:
            made = stored_text(self.mechanism, self.settings, self.obstacles, self._made)
            self._xml = made.xml
        return self._xml

    def with_settings(self, settings: SimSettings) -> Simulation:
        """This simulation under other ``settings`` (a sweep over the servos' bandwidth or
        damping, the timestep, gravity, the integrator, the feed-forward).

        The compiled model is copied and what the settings write into it is set there as
        the model builders write it (each servo's ``kp`` and ``kv``:
        :func:`~kinsim.physics.xml.servo_gains` of the inertia it was tuned for; the
        timestep, the integrator and gravity: :func:`~kinsim.physics.xml.add_options`;
        what the rig derives from the timestep: its
        :meth:`~kinsim.physics.rig.Rig.retime`): the same model, field for field, as one
        built anew (``tests/physics/test_with_settings.py``), in ~1 ms instead of the ~45
        that writing and compiling its MJCF take. The collision model and the world checks
        (~40 ms more), which none of these settings touch, are this one's.

        Raises:
            SettingsError: ``settings`` ask for computed torque on a closed chain.
        """
        if settings == self.settings:
            return self
        new = copy.copy(self)
        new.settings = settings
        new._check_settings()
        new._xml = None
        new.model = m = copy.copy(self.model)
        m.opt.timestep = settings.timestep
        self.rig.retime(m, settings.timestep)
        # A model file's integrator name is MuJoCo's enum name: Euler -> mjINT_EULER.
        integrator = getattr(mujoco.mjtIntegrator, f"mjINT_{settings.integrator.upper()}")
        m.opt.integrator = int(integrator)
        m.opt.gravity[:] = gravity_vector(settings)
        nact = len(self.actuated_names)
        for j, inertia in enumerate(self.inertia):
            kp, kv = servo_gains(float(inertia), settings.bandwidth, settings.dampratio)
            m.actuator_gainprm[j, 0] = kp
            m.actuator_biasprm[j, 1:3] = -kp, -kv
        new.data = mujoco.MjData(m)
        new.kv = -m.actuator_biasprm[:nact, 2].copy()
        new._inverse = None
        new._variants, new._batches = {}, {}
        new._collider = self if self._collider is None else self._collider
        return new

    def _check_settings(self) -> None:
        m = self.model
        if self.settings.computed_torque and (m.neq or len(self.actuated_names) != m.njnt):
            raise SettingsError(
                "SimSettings.computed_torque",
                "expected a serial arm: a closed chain's torques need its loop forces",
            )

    # -----------------------------------------------------------------------------------

    def _variant(self, which: str) -> Any:
        """The dynamics model, or (compiled on first use) a copy for kinematics only
        (contacts off) or for collision checks."""
        if which == "dyn":
            return self.model
        if which == "col" and self._collider is not None:
            return self._collider._variant(which)
        found = self._variants.get(which)
        if found is None:
            if which == "kin":
                found = copy.copy(self.model)
                found.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_CONTACT)
            else:
                found = self._collision_model()
            self._variants[which] = found
        return found

    def _collision_model(self) -> Any:
        """The collision variant: every collision capsule meets every other geom it may
        touch, the floor, the pedestal and the obstacles included.

        Edited from the dynamics model's text with ``mujoco.MjSpec`` (MuJoCo's broad phase
        filters by per-body masks compiled from the geoms, so the masks are set before the
        compile). Parent-child pairs stay filtered by MuJoCo, and the capsules are
        shortened at joints, so a contact means links that are not neighbours overlap, or
        a link touches the world. A box obstacle becomes a convex mesh of its eight
        corners: MuJoCo's dedicated capsule-box test misses a capsule that pierces a thin
        box with both ends outside it, while the general convex (mesh) test finds it.
        """
        spec = mujoco.MjSpec.from_string(self.xml)
        world_parts = {FLOOR, *PEDESTAL}
        boxes = {f"obstacle_{ob.name}": ob for ob in self.obstacles if ob.kind == "box"}
        for geom in spec.geoms:
            if geom.classname.name == "collision" or geom.name in world_parts:
                geom.contype, geom.conaffinity = 1, 1
            elif geom.name.startswith("obstacle_"):
                geom.contype, geom.conaffinity = 1, 1
                ob = boxes.get(geom.name)
                if ob is not None:
                    corners = np.array(np.meshgrid(*[[-1, 1]] * 3, indexing="ij")).reshape(3, -1).T
                    spec.add_mesh(name=geom.name, uservert=(corners * ob.size).ravel().tolist())
                    geom.type = mujoco.mjtGeom.mjGEOM_MESH
                    geom.meshname = geom.name
            if geom.name == PEDESTAL[0]:
                # The column stops two link radii under frame 0: the first link's housing
                # stands there (it is the first link, not the pedestal, that the arm meets).
                ends = np.reshape(np.array(geom.fromto, dtype=float), (2, 3))
                length = float(np.linalg.norm(ends[1] - ends[0]))
                cut = min(2.0 * float(geom.size[0]) / PEDESTAL_RADIUS, 0.5 * length)
                ends[1] -= (ends[1] - ends[0]) / length * cut
                geom.fromto = ends.ravel()
        names = {b.name for b in spec.bodies}
        if {"base", "link1"} <= names:
            # The first moving link stands on the base (its pedestal): neighbours, like
            # parent and child (MuJoCo's parent filter spares the base, welded to the world).
            spec.add_exclude(name="base_link1_world", bodyname1="base", bodyname2="link1")
        try:
            return spec.compile()
        except ValueError as exc:
            reason = " ".join(str(exc).split())
            raise ParameterError(self.mechanism.name, f"MuJoCo cannot compile: {reason}") from None

    def world(self) -> World | None:
        """The world checks of this mechanism (:class:`~kinsim.physics.world.World`: the
        floor, the pedestal, the obstacles and its own links), None where it carries no
        collision geometry to judge."""
        if self._collider is not None:
            return self._collider.world()
        if "world" not in self._variants:
            lev = self.rig.levers()
            self._variants["world"] = (
                None if lev is None else World(self._variant("col"), self._qadr, lev)
            )
        found: World | None = self._variants["world"]
        return found

    def _batch(self, which: str, nsim: int) -> Any:
        if which == "col" and self._collider is not None:
            return self._collider._batch(which, nsim)
        key = (which, nsim)
        b = self._batches.get(key)
        if b is None:
            b = batch.Batch(self._variant(which), nsim=nsim, nthread=0)
            # Outputs must be bound before a call to be filled by it.
            for name in (
                "site_xpos",
                "site_xmat",
                "xpos",
                "xmat",
                "ncon",
                "ctrl",
                "actuator_force",
                "qfrc_actuator",
                "qfrc_gravcomp",
            ):
                b.bind(name)
            if len(self._batches) > 8:
                self._batches.clear()
            self._batches[key] = b
        return b

    def _q_batch(self, q: ArrayLike) -> tuple[FloatArray, tuple[int, ...]]:
        arr = np.asarray(q, dtype=float)
        n = len(self.joint_names)
        if arr.ndim == 0 or arr.shape[-1] != n:
            raise ShapeError("q", f"(..., {n})", arr.shape)
        return arr.reshape(-1, n), arr.shape[:-1]

    def kinematics(self, q: ArrayLike) -> FloatArray:
        """Site poses of joint vectors, by MuJoCo's kinematics (no dynamics).

        Args:
            q: ``(..., njoint)`` positions of the model's joints [rad, m].

        Returns:
            ``(..., nsite, 4, 4)`` ``world_T_site`` in ``site_names`` order.
        """
        flat, shape = self._q_batch(q)
        b = self._batch("kin", flat.shape[0])
        b.bind("qpos")[:, self._qadr] = flat
        b.forward(stage=int(mujoco.mjtStage.mjSTAGE_POS))
        xpos = b.bind("site_xpos")[:, self._site_ids]
        xmat = b.bind("site_xmat")[:, self._site_ids]
        return _poses(xpos, xmat).reshape((*shape, len(self.site_names), 4, 4))

    def collisions(self, q: ArrayLike) -> np.ndarray:
        """Whether each joint vector touches an obstacle or itself.

        Self-contact counts between links that are not parent and child.

        Args:
            q: ``(..., njoint)`` positions of the model's joints.

        Returns:
            ``(...)`` bool.
        """
        flat, shape = self._q_batch(q)
        out = np.zeros(len(flat), dtype=bool)
        # Blocks of one size: a batch (one MjData a simulation) is made once, not per call.
        size = min(COLLISION_BLOCK, max(len(flat), 1))
        b = self._batch("col", size)
        qpos = b.bind("qpos")
        for lo in range(0, len(flat), size):
            block = flat[lo : lo + size]
            qpos[: len(block), self._qadr] = block
            b.forward(stage=int(mujoco.mjtStage.mjSTAGE_POS))
            out[lo : lo + len(block)] = np.asarray(b.bind("ncon"))[: len(block)] > 0
        return out.reshape(shape)

    def inverse_dynamics(self, q: FloatArray, qd: FloatArray, qdd: FloatArray) -> FloatArray:
        """``(N, nact)`` the torque each driven joint's motor must give to move the
        mechanism along ``q``, ``qd``, ``qdd`` ``(N, njoint)`` (MuJoCo's ``mj_inverse``
        with contacts off: inertia, Coriolis, gravity and joint damping) [N m | N]."""
        return self._inverse_parts(q, qd, qdd)[0]

    def _inverse_parts(
        self, q: FloatArray, qd: FloatArray, qdd: FloatArray
    ) -> tuple[FloatArray, FloatArray]:
        """:meth:`inverse_dynamics` and the gravity compensation of each state
        ``(N, nact)``, which the actuators give by themselves."""
        if self._inverse is None:
            model = self._variant("kin")
            self._inverse = (model, mujoco.MjData(model))
        model, data = self._inverse
        out = np.empty((len(q), len(self._act_v)))
        gravity = np.empty_like(out)
        for i in range(len(q)):
            data.qpos[self._qadr] = q[i]
            data.qvel[self._vadr] = qd[i]
            data.qacc[self._vadr] = qdd[i]
            mujoco.mj_inverse(model, data)
            out[i] = data.qfrc_inverse[self._act_v]
            gravity[i] = data.qfrc_gravcomp[self._act_v]
        return out, gravity

    def stability(self, states: int = STATES, seed: int = 0) -> Stability:
        """Whether the integrator keeps the servos stable (:mod:`kinsim.physics.stability`)."""
        s = self.settings
        return servo_stability(
            self.model,
            self.rig.states(self.model, states, seed),
            self._act_v,
            self.actuated_names,
            s.bandwidth,
            s.dampratio,
            s.integrator,
            s.timestep,
        )

    # -----------------------------------------------------------------------------------

    def feedforward(
        self, time: FloatArray, q_cmd: FloatArray, qd_cmd: FloatArray | None
    ) -> tuple[FloatArray, FloatArray]:
        """Velocity setpoints and the feed-forward force ``kv qd + M_jj qdd`` per sample."""
        # Commands are (..., T, nact): time runs along axis -2. The samples are one step
        # apart (checked by run_many): differences by the step, so that a path cut into
        # pieces (one sample of overlap each side) is differentiated to the same bits.
        dt = self.settings.timestep
        if qd_cmd is None:
            qd = np.gradient(q_cmd, dt, axis=-2) if len(time) > 1 else np.zeros_like(q_cmd)
        else:
            qd = qd_cmd
        if not self.settings.feedforward:
            return qd, np.zeros_like(q_cmd)
        qdd = np.gradient(qd, dt, axis=-2) if len(time) > 1 else np.zeros_like(q_cmd)
        if self.settings.computed_torque:
            # The motor carries gravity itself (actuatorgravcomp): the rest of what the
            # commands need, and the servo's damping of the commanded velocity.
            flat = [a.reshape(-1, a.shape[-1]) for a in np.broadcast_arrays(q_cmd, qd, qdd)]
            needed, gravity = self._inverse_parts(*flat)
            return qd, self.kv * qd + (needed - gravity).reshape(qd.shape)
        return qd, self.kv * qd + self.inertia * qdd

    def run(
        self,
        time: ArrayLike,
        q_cmd: ArrayLike,
        qd_cmd: ArrayLike | None = None,
        start: ArrayLike | None = None,
    ) -> SimTrace:
        """Simulate the servos tracking commands, one physics step per sample.

        The state starts on the commands (the rig's initial state; ``start`` is the first
        target, ``(4, 4)``, where the commands do not fix the state); the command of
        sample ``k`` acts during the step from ``time[k]`` to ``time[k + 1]``. Afterwards
        :attr:`data` holds the state of the last sample, kinematics up to date.

        With ``SimSettings.feedforward`` the commands must be smooth (they are
        differentiated); for step commands turn the feed-forward off.

        Args:
            time: ``(T,)`` sample times [s], ``time[k] = time[0] + k * timestep``.
            q_cmd: ``(T, nact)`` commands of the actuated joints [rad, m].
            qd_cmd: ``(T, nact)`` velocity setpoints [rad/s, m/s]; differentiated from
                ``q_cmd`` when not given.
            start: ``(4, 4)`` the first target, in the mechanism's task frame.

        Returns:
            The recorded trace.

        Raises:
            SimulationError: MuJoCo warned (divergence); names the time and the joint.
        """
        q = np.asarray(q_cmd, dtype=float)
        qd = None if qd_cmd is None else np.asarray(qd_cmd, dtype=float)
        nact = len(self.actuated_names)
        if q.ndim != 2:
            raise ShapeError("q_cmd", f"(T, {nact})", q.shape)
        if qd is not None and qd.ndim != 2:
            raise ShapeError("qd_cmd", f"(T, {nact})", qd.shape)
        first = None if start is None else np.asarray(start, dtype=float)[None]
        return self.run_many(time, q[None], None if qd is None else qd[None], first)[0]

    def run_many(
        self,
        time: ArrayLike,
        commands: ArrayLike,
        velocities: ArrayLike | None = None,
        start: ArrayLike | None = None,
    ) -> list[SimTrace]:
        """Simulate many command trajectories at once, on a thread pool (:mod:`mujoco.batch`).

        Args:
            time: ``(T,)`` sample times [s], shared by all trajectories.
            commands: ``(B, T, nact)`` commands of the actuated joints.
            velocities: ``(B, T, nact)`` velocity setpoints, or None.
            start: ``(B, 4, 4)`` first targets (see :meth:`run`), or None.

        Returns:
            One trace per trajectory; :attr:`data` holds trajectory 0's last state.

        Raises:
            SimulationError: a simulation diverged; names the time and the joint.
        """
        t = np.asarray(time, dtype=float)
        nact = len(self.actuated_names)
        if t.ndim != 1 or t.size == 0:
            raise ShapeError("time", "(T,) with T >= 1", t.shape)
        n = t.size
        q = np.asarray(commands, dtype=float)
        if q.ndim != 3 or q.shape[1:] != (n, nact) or q.shape[0] == 0:
            raise ShapeError("q_cmd", f"(B, {n}, {nact})", q.shape)
        nsim = q.shape[0]
        qd_in = None
        if velocities is not None:
            qd_in = np.asarray(velocities, dtype=float)
            if qd_in.shape != q.shape:
                raise ShapeError("qd_cmd", str(q.shape), qd_in.shape)
        dt = self.settings.timestep
        if n > 1 and not np.allclose(np.diff(t), dt, rtol=1e-9, atol=1e-12):
            raise SettingsError(
                "SimSettings.timestep", f"time samples must be {dt} s apart (one step each)"
            )
        if not (np.all(np.isfinite(q)) and (qd_in is None or np.all(np.isfinite(qd_in)))):
            raise SimulationError("commands are not finite", float(t[0]))
        qd, ff = self.feedforward(t, q, qd_in)
        first = None if start is None else np.asarray(start, dtype=float)

        m = self.model
        b = self._batch("dyn", nsim)
        qpos0, qvel0 = self.rig.initial_state(m, q[:, 0], qd[:, 0], first)
        out = rollout(b, t, dt, qpos0, qvel0, self.controls(q, ff), self._site_ids, self._body_ids)
        self.sync_data(b, q[0, -1], ff[0, -1])
        return self.traces(t, q, ff, out)

    def stepper(
        self, t0: float, q0: FloatArray, qd0: FloatArray, start: FloatArray | None
    ) -> Stepper:
        """A rollout of one trajectory taken piece by piece (:class:`Stepper`), starting
        on the first command ``q0`` ``(nact,)`` at velocity ``qd0`` (``start``: the first
        target, see :meth:`run`); :meth:`traces` turns its records into a trace."""
        first = None if start is None else np.asarray(start, dtype=float)[None]
        qpos0, qvel0 = self.rig.initial_state(self.model, q0[None], qd0[None], first)
        b = self._batch("dyn", 1)
        return Stepper(b, t0, self.settings.timestep, qpos0, qvel0, self._site_ids, self._body_ids)

    def controls(self, q: FloatArray, ff: FloatArray) -> FloatArray:
        """``(B, T, nu)`` MuJoCo's controls: servo setpoints ``q`` and feed-forward ``ff``,
        both ``(B, T, nact)``."""
        return np.concatenate([q, ff], axis=-1)

    def traces(self, t: FloatArray, q: FloatArray, ff: FloatArray, out: Rollout) -> list[SimTrace]:
        """One :class:`SimTrace` per trajectory of a rollout's records."""
        qpos = out.qpos[:, :, self._qadr]
        qvel = out.qvel[:, :, self._vadr]
        act = out.qpos[:, :, self._act_q]
        nact = len(self.actuated_names)
        servo, motor = out.actuator_force[..., :nact], out.actuator_force[..., nact:]
        needed = servo + motor + out.qfrc_gravcomp[:, :, self._act_v]
        applied = out.qfrc_actuator[:, :, self._act_v]
        return [
            SimTrace(
                time=t.copy(),
                qpos=qpos[i],
                qvel=qvel[i],
                actuated=act[i],
                ctrl=q[i].copy(),
                qfrc_feedforward=ff[i],
                site_poses=out.site_poses[i],
                body_poses=out.body_poses[i],
                joint_names=self.joint_names,
                actuated_names=self.actuated_names,
                site_names=self.site_names,
                body_names=self.body_names,
                torque=applied[i],
                torque_needed=needed[i],
            )
            for i in range(len(q))
        ]

    def sync_data(self, b: Any, ctrl: FloatArray, ff: FloatArray) -> None:
        """Put the batch's final state into ``self.data``, with its last command, forward."""
        spec = int(mujoco.mjtState.mjSTATE_INTEGRATION)
        mujoco.mj_setState(self.model, self.data, np.asarray(b.state[0]), spec)
        self.data.ctrl[:] = np.concatenate([ctrl, ff])
        mujoco.mj_forward(self.model, self.data)
