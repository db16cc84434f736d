"""The MuJoCo side of a serial arm: its model, readouts, consistency and ``kinsim check``.

Consistency of a run: every DH frame site ``frame0`` ... ``frameN`` against
:meth:`~kinsim.model.chain.SerialChain.fk_all` and the ``tool`` site against
:meth:`~kinsim.model.chain.SerialChain.fk` of the *simulated* joints (should be ~1e-15).

``kinsim check`` sets random in-limit configurations (and random joint velocities) in the
model and compares, configuration by configuration, the site poses as above,
:meth:`~kinsim.model.chain.SerialChain.jacobian` with MuJoCo's site Jacobian (``mj_jac``
at the tool site on its body, exactly what ``mj_jacSite`` computes, on a thread pool
through :mod:`mujoco.batch`), and the tool twist ``J(q) qdot`` with MuJoCo's own site
velocity (``framelinvel`` / ``frameangvel`` sensors), which MuJoCo derives from its body
velocities ``cvel``, not from the Jacobian. All figures are maxima over the samples.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from kinsim.ik.robot import Robot
from kinsim.model.pose_kernels import worst_errors
from kinsim.model.transforms import FloatArray, homogeneous, pose_error
from kinsim.physics.engine import batch, compile_model, mujoco
from kinsim.physics.rig import CheckResult, Consistency, Runner, SimTrace
from kinsim.physics.serial_dress import PEDESTAL_RADIUS, floor_height, link_radius, stand
from kinsim.physics.serial_model import robot_model, robot_xml, scene_xml
from kinsim.physics.settings import SERIAL_SETTINGS, SimSettings
from kinsim.physics.world import levers
from kinsim.physics.xml import Built, to_xml

CHECK_BLOCK = 20_000
"""Configurations compared at once by ``kinsim check``."""
TOLERANCE = 1e-9
"""Pass bound of every ``kinsim check`` figure of a serial arm [m, rad, m/s, rad/s]."""

_LABELS = {
    "position_error": "max position error [m]",
    "rotation_error": "max rotation error [rad]",
    "jacobian_error": "max Jacobian error [m/rad, 1]",
    "twist_error": "max twist error [m/s, rad/s]",
}


@dataclass(frozen=True)
class SerialRig:
    """The MuJoCo side of a :class:`~kinsim.ik.robot.Robot`."""

    mechanism: Robot
    check_samples: int = 10_000
    """Samples of ``kinsim check`` by default (random configurations)."""
    max_check_samples: int = 10_000_000
    """Most samples ``kinsim check`` takes (configurations, in blocks)."""

    @property
    def default_settings(self) -> SimSettings:
        """1 ms step, 20 Hz servos, gravity on."""
        return SERIAL_SETTINGS

    def build(self, settings: SimSettings) -> Built:
        """The arm's MJCF (:func:`kinsim.physics.serial_model.robot_model`)."""
        return robot_model(self.mechanism, settings)

    def retime(self, model: Any, timestep: float) -> None:
        """Nothing: an arm's model takes nothing from its timestep but ``opt.timestep``."""

    def model_xml(self) -> str:
        """The committed model text."""
        return robot_xml(self.mechanism)

    def scene_xml(self) -> str:
        """The committed scene text."""
        return scene_xml(self.mechanism)

    def recorded(self, model: Any) -> tuple[list[str], list[str]]:
        """The DH frame sites and the tool; the base and link bodies."""
        dof = self.mechanism.dof
        sites = [f"frame{k}" for k in range(dof + 1)] + ["tool"]
        return sites, ["base"] + [f"link{k}" for k in range(1, dof + 1)]

    def states(self, model: Any, count: int, seed: int) -> FloatArray:
        """Home and ``count`` random configurations within the limits."""
        robot = self.mechanism
        qadr, _ = joint_addresses(model, robot.joint_names)
        out = np.tile(model.qpos0, (count + 1, 1))
        out[0] = model.key_qpos[0]
        out[1:, qadr] = robot.random_q(count, np.random.default_rng(seed))
        return out

    def initial_state(
        self, model: Any, commands: FloatArray, velocities: FloatArray, start: FloatArray | None
    ) -> tuple[FloatArray, FloatArray]:
        """On the commands, at the commanded velocities."""
        qadr, vadr = joint_addresses(model, self.mechanism.joint_names)
        qpos = np.tile(model.qpos0, (commands.shape[0], 1))
        qpos[:, qadr] = commands
        qvel = np.zeros((commands.shape[0], model.nv))
        qvel[:, vadr] = velocities
        return qpos, qvel

    def output(self, trace: SimTrace) -> FloatArray:
        """The tool site."""
        return trace.tool_poses

    def config(self, trace: SimTrace) -> FloatArray:
        """The simulated joints."""
        return trace.qpos

    def consistency(self, trace: SimTrace) -> Consistency:
        """Frame and tool sites against FK of the simulated joints."""
        robot = self.mechanism
        # Sites frame0..frameN, then the tool: the largest errors of each sample, one pass.
        worst = worst_errors(trace.site_poses, robot.fk_all(trace.qpos), robot.fk(trace.qpos))
        return Consistency(position=worst.position, rotation=worst.rotation)

    def levers(self) -> FloatArray | None:
        """The arm's joint levers: the link offsets beyond each joint, a slide's stroke
        included, plus the link radius (:func:`kinsim.physics.world.levers`)."""
        mod = self.mechanism.table.to_modified()
        rows = mod.rows
        reach = [
            abs(r.d) + (max(abs(r.lower), abs(r.upper)) if r.is_prismatic else 0.0) for r in rows
        ]
        offsets = [
            abs(rows[j + 1].a) + reach[j + 1] + (reach[j] if rows[j].is_prismatic else 0.0)
            for j in range(len(rows) - 1)
        ]
        offsets.append(float(np.linalg.norm(mod.tool.translation)))
        return levers(
            np.array(offsets), self.mechanism.prismatic, 2.0 * link_radius(self.mechanism)
        )

    def floor(self) -> float:
        """Frame 0's height less its :func:`~kinsim.physics.serial_dress.stand`'s (on a
        pedestal or on its own base)."""
        return floor_height(self.mechanism)

    def pedestal(self) -> tuple[FloatArray, float] | None:
        """From the floor up to frame 0, unless the arm stands on its own base."""
        robot = self.mechanism
        if stand(robot).own_base:
            return None
        base = robot.table.to_modified().base.matrix[:3, 3]
        axis = np.array([(base[0], base[1], self.floor()), base])
        return axis, PEDESTAL_RADIUS * link_radius(robot)

    def check(self, sim: Runner, samples: int, seed: int) -> CheckResult:
        """Analytic FK, Jacobian and twist against MuJoCo at random configurations."""
        start = time.perf_counter()
        robot = self.mechanism
        rng = np.random.default_rng(seed)
        model = check_model(robot)
        worst = dict.fromkeys(_LABELS, 0.0)
        # In blocks: memory stays bounded whatever the sample count.
        for lo in range(0, samples, CHECK_BLOCK):
            n = min(CHECK_BLOCK, samples - lo)
            q = robot.random_q(n, rng)
            qd = rng.uniform(-1.0, 1.0, size=q.shape)
            poses, jac_mj, twist_mj = mujoco_kinematics(robot, q, qd, model)
            jac = robot.jacobian(q)
            twist = np.einsum("nij,nj->ni", jac, qd)
            ef = pose_error(poses[:, :-1], robot.fk_all(q))
            et = pose_error(poses[:, -1], robot.fk(q))
            block = {
                "position_error": max(ef.position.max(), et.position.max()),
                "rotation_error": max(ef.rotation.max(), et.rotation.max()),
                "jacobian_error": np.abs(jac - jac_mj).max(),
                "twist_error": np.abs(twist - twist_mj).max(),
            }
            for key, value in block.items():
                # A non-finite figure stays: a later finite block must not hide it.
                if math.isfinite(worst[key]):
                    v = float(value)
                    worst[key] = v if not math.isfinite(v) else max(worst[key], v)
        figures = worst
        return CheckResult(
            robot=robot.name,
            samples=samples,
            method="random configurations, MuJoCo vs analytic",
            figures=figures,
            labels=_LABELS,
            judged=tuple(figures),
            tolerance=TOLERANCE,
            seconds=time.perf_counter() - start,
        )


def joint_addresses(model: Any, joints: tuple[str, ...]) -> tuple[np.ndarray, np.ndarray]:
    """qpos and qvel addresses of named joints of a compiled model."""
    qadr = np.array([model.jnt_qposadr[model.joint(j).id] for j in joints])
    vadr = np.array([model.jnt_dofadr[model.joint(j).id] for j in joints])
    return qadr, vadr


def check_model(robot: Robot) -> Any:
    """The robot's model with site-velocity sensors at the tool, contacts off."""
    root = robot_model(robot).root
    root.sensor.add("framelinvel", name="tool_linvel", objtype="site", objname="tool")
    root.sensor.add("frameangvel", name="tool_angvel", objtype="site", objname="tool")
    model = compile_model(to_xml(root), robot.name)
    model.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_CONTACT)
    return model


def mujoco_kinematics(
    robot: Robot, q: FloatArray, qd: FloatArray, model: Any | None = None
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """MuJoCo's site poses, tool Jacobian and tool twist for configurations and rates.

    Args:
        robot: The robot.
        q: ``(N, dof)`` joint positions.
        qd: ``(N, dof)`` joint velocities.
        model: A model from :func:`check_model` (built when omitted).

    Returns:
        ``(N, dof + 2, 4, 4)`` poses of ``frame0..frameN, tool``; ``(N, 6, dof)`` Jacobian;
        ``(N, 6)`` twist ``[v; w]``, all in the world frame.
    """
    m = model if model is not None else check_model(robot)
    n = q.shape[0]
    names = [f"frame{k}" for k in range(robot.dof + 1)] + ["tool"]
    sites = np.array([mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, s) for s in names])
    qadr, vadr = joint_addresses(m, robot.joint_names)
    b = batch.Batch(m, nsim=n, nthread=0)
    xpos, xmat, sens = b.bind("site_xpos"), b.bind("site_xmat"), b.bind("sensordata")
    b.bind("qpos")[:, qadr] = q
    b.bind("qvel")[:, vadr] = qd
    b.forward(stage=int(mujoco.mjtStage.mjSTAGE_VEL))
    poses = homogeneous(xmat[:, sites].reshape(n, len(names), 3, 3), xpos[:, sites])
    tool = sites[-1]
    jacp, jacr = b.jac(np.full(n, m.site_bodyid[tool]), xpos[:, tool])
    jac = np.concatenate([jacp[:, :, vadr], jacr[:, :, vadr]], axis=1)
    lin = m.sensor("tool_linvel").adr[0]
    ang = m.sensor("tool_angvel").adr[0]
    twist = np.concatenate([sens[:, lin : lin + 3], sens[:, ang : ang + 3]], axis=1)
    return poses, jac, twist
