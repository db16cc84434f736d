"""Analytic kinematics against MuJoCo: the consistency check behind ``kinsim check``.

:func:`consistency` sets random in-limit configurations (and random joint velocities) in
the generated MuJoCo model and compares, configuration by configuration:

* every DH frame site ``frame0`` ... ``frameN`` with :meth:`Robot.fk_all`, and the ``tool``
  site with :meth:`Robot.fk` (position [m] and rotation angle [rad]);
* :meth:`Robot.jacobian` with MuJoCo's site Jacobian (``mj_jac`` at the tool site's
  world position on its body, exactly what ``mj_jacSite`` computes; run on a thread pool
  through :mod:`mujoco.batch`);
* the tool twist ``J(q) qdot`` with MuJoCo's own site velocity (``framelinvel`` /
  ``frameangvel`` sensors, world frame), which MuJoCo derives from its body velocities
  ``cvel``, not from the Jacobian.

All figures are maxima over the samples; the verdict is against ``tolerance`` (1e-9).
"""

from __future__ import annotations

import time
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from kinsim._mujoco import mujoco
from kinsim.mjcf import robot_model, to_xml
from kinsim.robot import Robot
from kinsim.transforms import FloatArray, homogeneous, pose_error

__all__ = ["CheckResult", "consistency"]

TOLERANCE = 1e-9


@dataclass(frozen=True)
class CheckResult:
    """Maximum disagreement between the analytic robot and its MuJoCo model.

    Attributes:
        robot: Robot name.
        samples: Number of random configurations.
        position_error: Largest site position error, frames and tool [m].
        rotation_error: Largest site rotation error, frames and tool [rad].
        jacobian_error: Largest element-wise Jacobian difference [m/rad, rad/rad, ...].
        twist_error: Largest element-wise tool twist difference [m/s, rad/s].
        tolerance: The bound every figure must meet.
        seconds: Wall time of the check [s].
    """

    robot: str
    samples: int
    position_error: float
    rotation_error: float
    jacobian_error: float
    twist_error: float
    tolerance: float
    seconds: float

    @property
    def passed(self) -> bool:
        """Every figure within the tolerance."""
        return (
            max(self.position_error, self.rotation_error, self.jacobian_error, self.twist_error)
            <= self.tolerance
        )

    def to_dict(self) -> dict[str, Any]:
        """Plain dictionary, for JSON."""
        out = asdict(self)
        out["passed"] = self.passed
        return out


def _check_model(robot: Robot) -> Any:
    """The robot's model with site-velocity sensors at the tool, contacts off."""
    root = robot_model(robot)
    root.sensor.add("framelinvel", name="tool_linvel", objtype="site", objname="tool")
    root.sensor.add("frameangvel", name="tool_angvel", objtype="site", objname="tool")
    model = mujoco.MjModel.from_xml_string(to_xml(root))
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
        model: A model from :func:`_check_model` (built when omitted).

    Returns:
        ``(N, dof + 2, 4, 4)`` poses of ``frame0..frameN, tool``; ``(N, 6, dof)`` Jacobian;
        ``(N, 6)`` twist ``[v; w]``, all in the world frame.
    """
    from mujoco import batch

    m = model if model is not None else _check_model(robot)
    n = q.shape[0]
    names = [f"frame{k}" for k in range(robot.dof + 1)] + ["tool"]
    sites = np.array([mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, s) for s in names])
    qadr = np.array([m.jnt_qposadr[m.joint(j).id] for j in robot.joint_names])
    vadr = np.array([m.jnt_dofadr[m.joint(j).id] for j in robot.joint_names])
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


def consistency(
    robot: Robot, samples: int = 10_000, seed: int = 0, tolerance: float = TOLERANCE
) -> CheckResult:
    """Compare analytic FK, Jacobian and twist with MuJoCo at random configurations.

    Args:
        robot: The robot.
        samples: Number of random in-limit configurations.
        seed: Seed of ``np.random.default_rng``.
        tolerance: Pass bound of every figure.

    Returns:
        The maximum errors and the verdict.
    """
    start = time.perf_counter()
    rng = np.random.default_rng(seed)
    q = robot.random_q(samples, rng)
    qd = rng.uniform(-1.0, 1.0, size=q.shape)
    poses, jac_mj, twist_mj = mujoco_kinematics(robot, q, qd)
    frames = robot.fk_all(q)
    tool = robot.fk(q)
    jac = robot.jacobian(q)
    twist = np.einsum("nij,nj->ni", jac, qd)
    ef = pose_error(poses[:, :-1], frames)
    et = pose_error(poses[:, -1], tool)
    return CheckResult(
        robot=robot.name,
        samples=samples,
        position_error=float(max(ef.position.max(), et.position.max())),
        rotation_error=float(max(ef.rotation.max(), et.rotation.max())),
        jacobian_error=float(np.abs(jac - jac_mj).max()),
        twist_error=float(np.abs(twist - twist_mj).max()),
        tolerance=tolerance,
        seconds=time.perf_counter() - start,
    )
