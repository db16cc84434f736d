"""MuJoCo simulation of a robot: drive the position servos, step, read back poses.

What this module provides:

* :class:`SimSettings` (from :mod:`kinsim.mjcf`): timestep, gravity, servo bandwidth and
  damping ratio, integrator, feed-forward on/off.
* :class:`Obstacle`: a box or sphere placed in the world frame.
* :class:`Simulation`: builds the robot's MJCF in memory (plus obstacles), compiles it,
  and offers :meth:`Simulation.run` (one physics step per command sample, returning a
  :class:`SimTrace`), :meth:`Simulation.kinematics` (site poses of many configurations, no
  dynamics) and :meth:`Simulation.collisions` (contact with an obstacle, or self-contact
  between links, per configuration); :meth:`Simulation.run_many` runs many command
  trajectories at once.
* :func:`rollout`: the stepping core, shared with the closed chains.
* ``LinkageSimulation`` / ``LinkageTrace`` (re-exported from :mod:`kinsim.linkage_sim`):
  the five-bar and the quadruped, ``run(time, cmd)`` returning actuated joints, end point
  or body pose, and the loop-closure gap per sample.

Servo and feed-forward (the documented choice): each joint has one MuJoCo ``position``
actuator, ``force = kp (ctrl - q) - kv qdot`` with ``ctrl = q_cmd``. A bare position
servo lags its command by about ``kv qd / kp``; so, with ``SimSettings.feedforward``, the
generalised force ``kv qd_cmd + M_jj qdd_cmd`` is applied as ``qfrc_applied`` (``M_jj`` the
joint's largest inertia, as the gains use; ``qd_cmd`` given or differentiated from ``q_cmd``,
``qdd_cmd`` differentiated). Together with the actuator this is a PD law on position *and*
velocity setpoints with an inertial feed-forward; gravity is cancelled by ``gravcomp``.

Throughput: :meth:`Simulation.run` steps in C through :mod:`mujoco.batch` (``rollout``
records ``qpos``, ``qvel``, site and body poses after every step, without the GIL), and
:meth:`Simulation.kinematics` / :meth:`Simulation.collisions` evaluate all configurations
on a thread pool. MuJoCo's derived fields after ``mj_step`` describe the state *before*
the step, so the recorded poses of step ``k`` are matched with the state at sample ``k``
(never with the state the step produced): every pose in a :class:`SimTrace` belongs to the
``qpos`` of the same row.

Simulated time starts on the commands (``qpos = q_cmd[0]``), one physics step per sample;
commands must be smooth when the feed-forward is on (they are differentiated). Measured:
PUMA 560, 0.5 rad sines at 0.5 Hz on all joints, gravity on, default settings: tool within
0.19 mm of FK of the commands after 0.2 s (1 ms step, servo bandwidth 20 Hz); without the
feed-forward 26 mm.

Collisions: the dynamics model lets links touch the world (obstacles, floor) but not each
other; :meth:`Simulation.collisions` uses a copy where every collision capsule meets every
other one, except parent-child pairs and links joined only through bodies without
collision geometry. Short links (under 2.5 radii) carry no collision geometry.

Divergence: a step that raises any MuJoCo warning (bad qacc, bad qpos, full contact
buffers, ...) stops the batch; :class:`kinsim.errors.SimulationError` then names the
simulation time and the joint MuJoCo reported.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from kinsim._mujoco import mujoco
from kinsim.errors import ShapeError, SimulationError
from kinsim.mjcf import SettingsError, SimSettings, robot_model, to_xml
from kinsim.robot import Robot
from kinsim.transforms import FloatArray, homogeneous, rpy_to_matrix

__all__ = [
    "Obstacle",
    "Rollout",
    "SimSettings",
    "SimTrace",
    "Simulation",
    "rollout",
    "warning_names",
]

_OBSTACLE_KINDS = ("box", "sphere")
_TIME = int(mujoco.mjtState.mjSTATE_TIME)
_CHUNK = 2048  # steps per rollout call


@dataclass(frozen=True)
class Obstacle:
    """A fixed box or sphere in the world frame.

    Attributes:
        kind: ``"box"`` or ``"sphere"``.
        name: Unique name (the MuJoCo geom is ``obstacle_<name>``).
        pos: Centre [m], world frame.
        size: Half-sizes ``(3,)`` [m] of a box, or ``(radius,)`` [m] of a sphere.
        rpy: Orientation, fixed-axis X-Y-Z roll, pitch, yaw [rad].
    """

    kind: str
    name: str
    pos: tuple[float, float, float]
    size: tuple[float, ...]
    rpy: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def __post_init__(self) -> None:
        if self.kind not in _OBSTACLE_KINDS:
            raise SettingsError("Obstacle.kind", f"expected box or sphere, got {self.kind!r}")
        object.__setattr__(self, "pos", tuple(float(v) for v in self.pos))
        object.__setattr__(self, "size", tuple(float(v) for v in self.size))
        object.__setattr__(self, "rpy", tuple(float(v) for v in self.rpy))
        want = 3 if self.kind == "box" else 1
        if len(self.pos) != 3 or len(self.rpy) != 3:
            raise SettingsError(f"Obstacle {self.name}", "pos and rpy need 3 numbers each")
        if len(self.size) != want or not all(math.isfinite(v) and v > 0 for v in self.size):
            raise SettingsError(
                f"Obstacle {self.name}.size",
                f"expected {want} positive number(s) for a {self.kind}, got {self.size}",
            )


@dataclass(frozen=True)
class SimTrace:
    """What a simulation run recorded, one row per command sample.

    Attributes:
        time: ``(T,)`` simulation time [s].
        qpos: ``(T, dof)`` joint positions [rad, m].
        qvel: ``(T, dof)`` joint velocities [rad/s, m/s].
        site_poses: ``(T, nsite, 4, 4)`` ``world_T_site`` of ``site_names``.
        body_poses: ``(T, nbody, 4, 4)`` ``world_T_body`` of ``body_names``.
        site_names: ``frame0`` ... ``frameN``, ``tool``.
        body_names: ``base``, ``link1`` ... ``linkN``.
        ctrl: ``(T, dof)`` the actuator commands [rad, m].
        qfrc_feedforward: ``(T, dof)`` the applied feed-forward [N m, N].
    """

    time: FloatArray
    qpos: FloatArray
    qvel: FloatArray
    site_poses: FloatArray
    body_poses: FloatArray
    site_names: list[str] = field(default_factory=list)
    body_names: list[str] = field(default_factory=list)
    ctrl: FloatArray = field(default_factory=lambda: np.zeros((0, 0)))
    qfrc_feedforward: FloatArray = field(default_factory=lambda: np.zeros((0, 0)))

    @property
    def tool_poses(self) -> FloatArray:
        """``(T, 4, 4)`` ``world_T_tool``."""
        return self.site_poses[:, self.site_names.index("tool")]


def warning_names() -> list[str]:
    """MuJoCo's warning names in ``mjtWarning`` order."""
    n = int(mujoco.mjtWarning.mjNWARNING)
    return [mujoco.mjtWarning(i).name for i in range(n)]


def _add_obstacles(
    root: Any, obstacles: Sequence[Obstacle], box_meshes: bool = False, self_contact: bool = False
) -> None:
    """Obstacle geoms in the world body.

    With ``box_meshes`` a box becomes a convex mesh of its eight corners: MuJoCo's
    dedicated capsule-box test misses a capsule that pierces a thin box with both ends
    outside it, while the general convex (mesh) test finds the overlap. With
    ``self_contact`` the obstacles use the collision-query masks (contype = conaffinity = 1).
    """
    from kinsim.transforms import matrix_to_quat

    names: set[str] = set()
    for ob in obstacles:
        if ob.name in names:
            raise SettingsError("Obstacle.name", f"expected unique names, got {ob.name!r} twice")
        names.add(ob.name)
        quat = matrix_to_quat(rpy_to_matrix(np.array(ob.rpy)))
        shape: dict[str, Any] = {"type": ob.kind, "size": list(ob.size)}
        if box_meshes and ob.kind == "box":
            corners = (
                np.array(np.meshgrid([-1, 1], [-1, 1], [-1, 1], indexing="ij")).reshape(3, -1).T
            )
            mesh = root.asset.add(
                "mesh", name=f"obstacle_{ob.name}", vertex=(corners * ob.size).ravel().tolist()
            )
            shape = {"type": "mesh", "mesh": mesh}
        root.worldbody.add(
            "geom",
            name=f"obstacle_{ob.name}",
            **shape,
            pos=list(ob.pos),
            quat=[float(v) for v in quat],
            contype=1,
            conaffinity=1 if self_contact else 2,
            rgba=[0.8, 0.2, 0.2, 0.5],
        )


def _poses(xpos: FloatArray, xmat: FloatArray) -> FloatArray:
    """``(..., 3)`` positions and ``(..., 9)`` row-major rotations to ``(..., 4, 4)``."""
    return homogeneous(xmat.reshape((*xmat.shape[:-1], 3, 3)), xpos)


class Simulation:
    """A compiled MuJoCo model of a robot, its servos, and optional obstacles.

    Attributes:
        robot: The robot.
        settings: Physics settings.
        obstacles: The obstacles in the model.
        model: ``mujoco.MjModel`` used for dynamics.
        data: ``mujoco.MjData``; holds the last state after :meth:`run`.
        site_names: ``frame0`` ... ``frameN``, ``tool``.
        body_names: ``base``, ``link1`` ... ``linkN``.
        xml: The model text.
    """

    def __init__(
        self,
        robot: Robot,
        settings: SimSettings = SimSettings(),  # noqa: B008 - frozen, so sharing is safe
        obstacles: Sequence[Obstacle] = (),
    ) -> None:
        self.robot = robot
        self.settings = settings
        self.obstacles = tuple(obstacles)
        root = robot_model(robot, settings)
        _add_obstacles(root, self.obstacles)
        self.xml = to_xml(root)
        self.model = mujoco.MjModel.from_xml_string(self.xml)
        self.data = mujoco.MjData(self.model)
        m = self.model
        self.site_names = [f"frame{k}" for k in range(robot.dof + 1)] + ["tool"]
        self._site_ids = np.array(
            [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, s) for s in self.site_names]
        )
        self.body_names = ["base"] + [f"link{k}" for k in range(1, robot.dof + 1)]
        self._body_ids = np.array(
            [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, b) for b in self.body_names]
        )
        self._qadr = np.array([m.jnt_qposadr[m.joint(n).id] for n in robot.joint_names])
        self._vadr = np.array([m.jnt_dofadr[m.joint(n).id] for n in robot.joint_names])
        # kp and kv per joint as compiled: force = kp (ctrl - q) - kv qdot.
        self.kp = m.actuator_gainprm[:, 0].copy()
        self.kv = -m.actuator_biasprm[:, 2].copy()
        self.inertia = self.kv / (2.0 * settings.dampratio * settings.bandwidth)
        self._kin_model = self._variant(contacts=False)
        # For collision queries every collision geom meets every other one, obstacles
        # included (set in the XML: MuJoCo's broad phase also filters by per-body masks
        # compiled from the geoms). Parent-child pairs stay filtered by MuJoCo, and the
        # capsules are shortened at joints, so a contact means links that are not
        # neighbours overlap, or a link touches an obstacle.
        col_root = robot_model(robot, settings)
        col_class = col_root.find("default", "collision")
        col_class.geom.contype = 1
        col_class.geom.conaffinity = 1
        _add_obstacles(col_root, self.obstacles, box_meshes=True, self_contact=True)
        self._col_model = self._variant(contacts=True, xml=to_xml(col_root))
        self._batches: dict[tuple[str, int], Any] = {}

    # -----------------------------------------------------------------------------------

    def _variant(self, contacts: bool, xml: str | None = None) -> Any:
        """A copy of the model for kinematics only (contacts off) or for collision checks."""
        m = mujoco.MjModel.from_xml_string(xml or self.xml)
        if not contacts:
            m.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_CONTACT)
        return m

    def _batch(self, which: str, nsim: int) -> Any:
        from mujoco import batch

        key = (which, nsim)
        b = self._batches.get(key)
        if b is None:
            model = {"kin": self._kin_model, "col": self._col_model, "dyn": self.model}[which]
            b = batch.Batch(model, nsim=nsim, nthread=0)
            # Outputs must be bound before a call to be filled by it.
            for name in ("site_xpos", "site_xmat", "xpos", "xmat", "ncon"):
                b.bind(name)
            if len(self._batches) > 8:
                self._batches.clear()
            self._batches[key] = b
        return b

    def _q_batch(self, q: ArrayLike) -> tuple[FloatArray, tuple[int, ...]]:
        arr = np.asarray(q, dtype=float)
        if arr.ndim == 0 or arr.shape[-1] != self.robot.dof:
            raise ShapeError("q", f"(..., {self.robot.dof})", arr.shape)
        return arr.reshape(-1, self.robot.dof), arr.shape[:-1]

    def kinematics(self, q: ArrayLike) -> FloatArray:
        """Site poses of configurations, by MuJoCo's kinematics (no dynamics).

        Args:
            q: ``(..., dof)`` joint positions [rad, m].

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
        """Whether each configuration touches an obstacle or itself.

        Self-contact counts between links that are not parent and child.

        Args:
            q: ``(..., dof)`` joint positions.

        Returns:
            ``(...)`` bool.
        """
        flat, shape = self._q_batch(q)
        b = self._batch("col", flat.shape[0])
        b.bind("qpos")[:, self._qadr] = flat
        b.forward(stage=int(mujoco.mjtStage.mjSTAGE_POS))
        return np.asarray(b.bind("ncon") > 0).reshape(shape)

    # -----------------------------------------------------------------------------------

    def feedforward(
        self, time: FloatArray, q_cmd: FloatArray, qd_cmd: FloatArray | None
    ) -> tuple[FloatArray, FloatArray]:
        """Velocity setpoints and the feed-forward force ``kv qd + M_jj qdd`` per sample."""
        # Commands are (..., T, dof): time runs along axis -2.
        if qd_cmd is None:
            qd = np.gradient(q_cmd, time, axis=-2) if len(time) > 1 else np.zeros_like(q_cmd)
        else:
            qd = qd_cmd
        if not self.settings.feedforward:
            return qd, np.zeros_like(q_cmd)
        qdd = np.gradient(qd, time, axis=-2) if len(time) > 1 else np.zeros_like(q_cmd)
        return qd, self.kv * qd + self.inertia * qdd

    def run(self, time: ArrayLike, q_cmd: ArrayLike, qd_cmd: ArrayLike | None = None) -> SimTrace:
        """Simulate the servos tracking joint commands, one physics step per sample.

        The state starts on the commands (``qpos = q_cmd[0]``, ``qvel = qd_cmd[0]``); the
        command of sample ``k`` acts during the step from ``time[k]`` to ``time[k + 1]``.
        Afterwards :attr:`data` holds the state of the last sample, kinematics up to date.

        With ``SimSettings.feedforward`` the commands must be smooth (they are
        differentiated); for step commands turn the feed-forward off.

        Args:
            time: ``(T,)`` sample times [s], ``time[k] = time[0] + k * timestep``.
            q_cmd: ``(T, dof)`` joint position commands [rad, m].
            qd_cmd: ``(T, dof)`` velocity setpoints [rad/s, m/s]; differentiated from
                ``q_cmd`` when not given.

        Returns:
            The recorded trace.

        Raises:
            SimulationError: MuJoCo warned (divergence); names the time and the joint.
        """
        q = np.asarray(q_cmd, dtype=float)
        qd = None if qd_cmd is None else np.asarray(qd_cmd, dtype=float)
        if q.ndim != 2:
            raise ShapeError("q_cmd", f"(T, {self.robot.dof})", q.shape)
        if qd is not None and qd.ndim != 2:
            raise ShapeError("qd_cmd", f"(T, {self.robot.dof})", qd.shape)
        return self.run_many(time, q[None], None if qd is None else qd[None])[0]

    def run_many(
        self, time: ArrayLike, q_cmd: ArrayLike, qd_cmd: ArrayLike | None = None
    ) -> list[SimTrace]:
        """Simulate many command trajectories at once, on a thread pool (:mod:`mujoco.batch`).

        Args:
            time: ``(T,)`` sample times [s], shared by all trajectories.
            q_cmd: ``(B, T, dof)`` joint position commands.
            qd_cmd: ``(B, T, dof)`` velocity setpoints, or None.

        Returns:
            One trace per trajectory; :attr:`data` holds trajectory 0's last state.

        Raises:
            SimulationError: a simulation diverged; names the time and the joint.
        """
        t = np.asarray(time, dtype=float)
        dof = self.robot.dof
        if t.ndim != 1 or t.size == 0:
            raise ShapeError("time", "(T,) with T >= 1", t.shape)
        n = t.size
        q = np.asarray(q_cmd, dtype=float)
        if q.ndim != 3 or q.shape[1:] != (n, dof) or q.shape[0] == 0:
            raise ShapeError("q_cmd", f"(B, {n}, {dof})", q.shape)
        nsim = q.shape[0]
        qd_in = None
        if qd_cmd is not None:
            qd_in = np.asarray(qd_cmd, dtype=float)
            if qd_in.shape != q.shape:
                raise ShapeError("qd_cmd", str(q.shape), qd_in.shape)
        dt = self.settings.timestep
        if n > 1 and not np.allclose(np.diff(t), dt, rtol=1e-9, atol=1e-12):
            raise SettingsError("timestep", f"time samples must be {dt} s apart (one step each)")
        if not (np.all(np.isfinite(q)) and (qd_in is None or np.all(np.isfinite(qd_in)))):
            raise SimulationError("commands are not finite", float(t[0]))
        qd, ff = self.feedforward(t, q, qd_in)

        m = self.model
        b = self._batch("dyn", nsim)
        qpos0 = np.tile(m.qpos0, (nsim, 1))
        qpos0[:, self._qadr] = q[:, 0]
        qvel0 = np.zeros((nsim, m.nv))
        qvel0[:, self._vadr] = qd[:, 0]
        qfrc = np.zeros((nsim, n, m.nv))
        qfrc[:, :, self._vadr] = ff
        out = rollout(b, t, dt, qpos0, qvel0, q, qfrc, self._site_ids, self._body_ids)
        qpos = out.qpos[:, :, self._qadr]
        qvel = out.qvel[:, :, self._vadr]
        site, body = out.site_poses, out.body_poses
        self._sync_data(b, q[0, -1], ff[0, -1])
        return [
            SimTrace(
                time=t.copy(),
                qpos=qpos[i],
                qvel=qvel[i],
                site_poses=site[i],
                body_poses=body[i],
                site_names=list(self.site_names),
                body_names=list(self.body_names),
                ctrl=q[i].copy(),
                qfrc_feedforward=ff[i],
            )
            for i in range(nsim)
        ]

    def _sync_data(self, b: Any, ctrl: FloatArray, ff: FloatArray) -> None:
        """Put the batch's final state into ``self.data``, with its last command, forward."""
        spec = int(mujoco.mjtState.mjSTATE_INTEGRATION)
        mujoco.mj_setState(self.model, self.data, np.asarray(b.state[0]), spec)
        self.data.ctrl[:] = ctrl
        self.data.qfrc_applied[:] = 0.0
        self.data.qfrc_applied[self._vadr] = ff
        mujoco.mj_forward(self.model, self.data)


@dataclass(frozen=True)
class Rollout:
    """Raw records of :func:`rollout`, one row per sample, all of the model's dofs."""

    qpos: FloatArray
    """``(B, T, nq)``."""
    qvel: FloatArray
    """``(B, T, nv)``."""
    site_poses: FloatArray
    """``(B, T, nsite, 4, 4)`` of the requested sites."""
    body_poses: FloatArray
    """``(B, T, nbody, 4, 4)`` of the requested bodies."""


def rollout(
    b: Any,
    t: FloatArray,
    dt: float,
    qpos0: FloatArray,
    qvel0: FloatArray,
    ctrl: FloatArray,
    qfrc: FloatArray,
    site_ids: np.ndarray,
    body_ids: np.ndarray,
) -> Rollout:
    """Step a :class:`mujoco.batch.Batch` once per sample and record poses of each sample.

    Args:
        b: The batch (``site_xpos``, ``site_xmat``, ``xpos``, ``xmat`` bound beforehand).
        t: ``(T,)`` sample times [s].
        dt: The model's timestep [s].
        qpos0: ``(B, nq)`` initial positions; ``qvel0``: ``(B, nv)`` initial velocities.
        ctrl: ``(B, T, nu)`` controls; ``qfrc``: ``(B, T, nv)`` applied forces per sample.
        site_ids: Sites to record; ``body_ids``: bodies to record.

    Returns:
        Poses and states, every row at the same sample.

    Raises:
        SimulationError: a simulation raised a MuJoCo warning.
    """
    m = b.model
    nsim, n = ctrl.shape[0], t.size
    sites, bodies = _as_index(site_ids), _as_index(body_ids)
    b.reset(stage=int(mujoco.mjtStage.mjSTAGE_NONE))
    b.bind("time")[:] = t[0]
    b.bind("qpos")[:] = qpos0
    b.bind("qvel")[:] = qvel0
    site = np.empty((nsim, n, len(site_ids), 4, 4))
    body = np.empty((nsim, n, len(body_ids), 4, 4))
    qpos = np.empty((nsim, n, m.nq))
    qvel = np.empty((nsim, n, m.nv))
    qpos[:, 0], qvel[:, 0] = qpos0, qvel0
    steps = n - 1
    if steps > 0:
        control = np.concatenate([ctrl[:, :-1], qfrc[:, :-1]], axis=2)
        spec = int(mujoco.mjtState.mjSTATE_CTRL | mujoco.mjtState.mjSTATE_QFRC_APPLIED)
        fields = (_TIME, "qpos", "qvel", "site_xpos", "site_xmat", "xpos", "xmat")

        def fill(start: int, stop: int, rec: dict[Any, FloatArray]) -> None:
            _fill_poses(
                site[:, start:stop], rec["site_xpos"][:, :, sites], rec["site_xmat"][:, :, sites]
            )
            _fill_poses(body[:, start:stop], rec["xpos"][:, :, bodies], rec["xmat"][:, :, bodies])

        # Step in chunks: while MuJoCo steps one chunk (without the GIL), a second thread
        # turns the previous chunk's records into 4x4 poses.
        with ThreadPoolExecutor(max_workers=1) as pool:
            jobs = []
            for start in range(0, steps, _CHUNK):
                stop = min(start + _CHUNK, steps)
                rec = b.rollout(
                    stop - start, control=control[:, start:stop], control_spec=spec, record=fields
                )
                for i in range(nsim):
                    _raise_on_warning(b, i, rec[_TIME][i, :, 0], t[start:], dt)
                # Row k of the records holds the state after step k and the poses computed
                # during step k, i.e. at the state of sample k: the states shift by one.
                qpos[:, start + 1 : stop + 1] = rec["qpos"]
                qvel[:, start + 1 : stop + 1] = rec["qvel"]
                jobs.append(pool.submit(fill, start, stop, rec))
            for job in jobs:
                job.result()
    # The last sample's poses: bring kinematics up to date at the final states.
    b.forward(stage=int(mujoco.mjtStage.mjSTAGE_POS))
    _fill_poses(site[:, -1], b.site_xpos[:, sites], b.site_xmat[:, sites])
    _fill_poses(body[:, -1], b.xpos[:, bodies], b.xmat[:, bodies])
    return Rollout(qpos=qpos, qvel=qvel, site_poses=site, body_poses=body)


def _as_index(ids: np.ndarray) -> slice | np.ndarray:
    """A slice for consecutive ids (a view, no copy), else the ids themselves."""
    if ids.size and np.array_equal(ids, np.arange(ids[0], ids[0] + ids.size)):
        return slice(int(ids[0]), int(ids[0]) + ids.size)
    return ids


def _fill_poses(out: FloatArray, xpos: FloatArray, xmat: FloatArray) -> None:
    """Write ``(..., 3)`` positions and ``(..., 9)`` rotations into ``out[..., 4, 4]``."""
    out[..., :3, :3] = xmat.reshape((*xmat.shape[:-1], 3, 3))
    out[..., :3, 3] = xpos
    out[..., 3, :3] = 0.0
    out[..., 3, 3] = 1.0


def _raise_on_warning(b: Any, sim: int, rec_time: FloatArray, t: FloatArray, dt: float) -> None:
    """Raise :class:`SimulationError` if simulation ``sim`` of the batch warned."""
    counts = b.warning[sim, :, 1]
    if not np.any(counts > 0):
        return
    model = b.model
    w = int(np.argmax(counts > 0))
    info = int(b.warning[sim, w, 0])
    # The batch stops a simulation at the step whose warning counters rose (MuJoCo has
    # reset it), so the recorded time stops advancing by one step there.
    times = np.concatenate([t[:1], rec_time])
    bad = np.nonzero(np.abs(np.diff(times) - dt) > 1e-6 * dt)[0]
    step = int(bad[0]) if bad.size else len(rec_time) - 1
    when = float(t[0] + step * dt)
    name = warning_names()[w]
    joint = ""
    if name in ("mjWARN_BADQACC", "mjWARN_BADQVEL", "mjWARN_BADQPOS") and 0 <= info < model.nv:
        jid = int(model.dof_jntid[info])
        if name == "mjWARN_BADQPOS":
            jid = int(np.searchsorted(model.jnt_qposadr, info, side="right") - 1)
        joint = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_JOINT, jid) or ""
    where = f" at joint {joint}" if joint else ""
    which = f" (trajectory {sim})" if b.nsim > 1 else ""
    raise SimulationError(
        f"MuJoCo {name} at t = {when:.6g} s{where}{which}: the simulation diverged; "
        "lower SimSettings.timestep or bandwidth, or check the commands",
        when,
        joint,
        name,
    )


def __getattr__(name: str) -> Any:
    # The closed-chain simulation lives in kinsim.linkage_sim (it builds on this module).
    if name in ("LinkageSimulation", "LinkageTrace"):
        from kinsim import linkage_sim

        return getattr(linkage_sim, name)
    raise AttributeError(f"module 'kinsim.sim' has no attribute {name!r}")
