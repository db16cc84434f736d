"""Run a scenario of a closed chain: the five-bar or the planar quadruped.

The stages are those of :mod:`kinsim.runner`, with the linkage's own solver in place of
serial IK and FK (:mod:`kinsim.linkages`) and :class:`kinsim.linkage_sim.LinkageSimulation`
in place of the serial simulation. The path is a Lissajous figure of the five-bar's end
point ``E`` (``[x, y]``) or of the quadruped's body pose (``[x_B, y_B, phi_B]``).

Errors per step, in the lecture's plane:

* **consistency** [m] — is the simulated loop the linkage of the solver? The largest of
  MuJoCo's loop gaps (``A`` to ``A_right``; each foot to its ground point) and the solver's
  prediction from the simulated joints (five-bar: ``E`` of the forward solution of the
  simulated cranks; quadruped: the feet reached from the simulated body pose and leg
  angles) against the simulated sites. The loop is closed by a soft equality constraint,
  so this is ~1e-7 m, not ~1e-15 m as for a serial chain: the scenarios say so in their
  tolerances.
* **tracking** [m, rad] — five-bar: simulated ``E`` against ``E`` of the forward solution of
  the commanded cranks; quadruped: the simulated body pose against the commanded one.
* **task** [m] — the simulated ``E`` (or body origin) against the target.

The singularity measure is ``|sin(t4 - t2)|`` for the five-bar (the couplers' transmission
at ``A``: 0 when they align) and ``|sin theta_2 sin theta_4|`` for the quadruped (0 when a
leg is straight).
"""

from __future__ import annotations

import time as _time
from pathlib import Path
from typing import Any

import numpy as np

from kinsim.linkages import (
    FiveBar,
    Quadruped,
    fivebar_forward,
    fivebar_ik,
    load_linkage,
    quadruped_ik,
)
from kinsim.paths import lissajous, sample_times
from kinsim.record import Event
from kinsim.runner import Measured, ScenarioResult, _follow, _settled_mask, conclude
from kinsim.scenario import Scenario
from kinsim.transforms import FloatArray


def _assembly_mode(fb: FiveBar, angles: FloatArray) -> FloatArray:
    """``+1`` where A lies to the left of B -> C, ``-1`` otherwise, for ``(..., 4)`` angles."""
    t = angles
    b = fb.l1 * np.stack([np.cos(t[..., 0]), np.sin(t[..., 0])], -1)
    c = np.array(fb.base_right) + fb.l3 * np.stack([np.cos(t[..., 2]), np.sin(t[..., 2])], -1)
    a = b + fb.l5 * np.stack([np.cos(t[..., 1]), np.sin(t[..., 1])], -1)
    bc, ba = c - b, a - b
    return np.sign(bc[..., 0] * ba[..., 1] - bc[..., 1] * ba[..., 0])


def run_linkage_scenario(
    scenario: Scenario, logs: Path | None = Path("logs"), *, spawn: bool = False
) -> ScenarioResult:
    """Run a five-bar or quadruped scenario end to end (see :mod:`kinsim.runner`)."""
    from kinsim.linkage_sim import LINKAGE_SETTINGS, LinkageSimulation
    from kinsim.mjcf import SimSettings
    from kinsim.record import geoms_from_model

    start = _time.perf_counter()
    linkage = load_linkage(scenario.robot)
    defaults = {k: getattr(LINKAGE_SETTINGS, k) for k in LINKAGE_SETTINGS.__dataclass_fields__}
    settings = SimSettings(**{**defaults, **scenario.sim})
    sim = LinkageSimulation(linkage, settings)
    m = scenario.motion
    time = sample_times(m.duration, settings.timestep)
    target = lissajous(
        time, m.duration, m.center, m.amplitude, m.frequency, m.phase, m.time_scaling
    )
    if isinstance(linkage, FiveBar):
        if target.shape[1] != 2:
            raise _dim_error(scenario, "a five-bar's path is its end point [x, y]")
        plan = _plan_fivebar(linkage, time, target)
    else:
        if target.shape[1] != 3:
            raise _dim_error(scenario, "a quadruped's path is its body pose [x, y, phi]")
        plan = _plan_quadruped(linkage, time, target)
    cmd, unreachable, events, labels = plan

    body0 = target[0] if isinstance(linkage, Quadruped) else None
    trace = sim.run(time, cmd, body0=body0)
    sites = {n: i for i, n in enumerate(trace.site_names)}

    if isinstance(linkage, FiveBar):
        e_sim = trace.end
        sim_angles = _fivebar_state(linkage, trace)
        predicted = _fivebar_end(linkage, trace.actuated)
        e_cmd = _fivebar_end(linkage, cmd)
        consistency = np.maximum(trace.closure, np.linalg.norm(predicted - e_sim, axis=1))
        tracking = np.linalg.norm(e_sim - e_cmd, axis=1)
        tracking_rot = np.zeros(len(time))
        task = np.linalg.norm(e_sim - target, axis=1)
        singularity = np.abs(np.sin(sim_angles[:, 3] - sim_angles[:, 1]))
        tool_site = "E"
        cmd_plane = np.c_[e_cmd, np.zeros(len(time))]
        target_plane = np.c_[target, np.zeros(len(time))]
    else:
        body = trace.end
        feet = _quadruped_feet(linkage, body, trace.actuated)
        fixed = np.array([linkage.rear.foot, linkage.front.foot])
        consistency = np.maximum(trace.closure, np.linalg.norm(feet - fixed, axis=-1).max(axis=1))
        tracking = np.linalg.norm(body[:, :2] - target[:, :2], axis=1)
        tracking_rot = np.abs(body[:, 2] - target[:, 2])
        task = tracking
        q = trace.actuated
        singularity = np.abs(np.sin(q[:, 1]) * np.sin(q[:, 3]))
        tool_site = "B"
        cmd_plane = np.c_[target[:, :2], np.zeros(len(time))]
        target_plane = cmd_plane

    # The lecture's plane into the world: the frame of the bodies' common parent.
    world_r, world_p = _plane_frame(sim)

    def to_world(points: FloatArray) -> FloatArray:
        return points @ world_r.T + world_p

    settled = _settled_mask(time, tuple(events), scenario.tolerances.settle)
    measured = Measured(
        consistency=consistency,
        tracking=tracking,
        tracking_rot=tracking_rot,
        task=np.where(unreachable, np.nan, task),
        judged=settled & ~unreachable,
        task_judged=settled & ~unreachable,
    )
    return conclude(
        scenario,
        linkage.name,
        time,
        measured,
        unreachable,
        tuple(events),
        (f"working mode {labels[0]}",) if labels else (),
        labels[0] if labels else "",
        {
            "joint_names": tuple(trace.actuated_names),
            "q_cmd": cmd,
            "q_sim": trace.actuated,
            "body_names": tuple(trace.body_names),
            "body_poses": trace.body_poses,
            "geoms": geoms_from_model(sim.model),
            "target_path": to_world(target_plane),
            "tool_cmd": to_world(cmd_plane),
            "tool_sim": trace.site_poses[:, sites[tool_site], :3, 3],
            "manipulability": singularity,
        },
        logs,
        spawn,
        start,
    )


def _dim_error(scenario: Scenario, reason: str) -> Exception:
    from kinsim.errors import ScenarioError

    return ScenarioError(scenario.path, "path.center", reason)


def _plan_fivebar(
    fb: FiveBar, time: FloatArray, target: FloatArray
) -> tuple[FloatArray, np.ndarray, list[Event], list[str]]:
    """Crank commands ``(t1, t3)`` from the end-point path, in the home assembly mode."""
    sol = fivebar_ik(fb, target[:, 0], target[:, 1])
    # Only working modes in the assembly the model is built in can be driven there.
    mode = 1.0 if fb.home_mode == "+" else -1.0
    valid = sol.valid & (_assembly_mode(fb, sol.angles) == mode)
    ref = fb.home_angles()
    angles, unreachable, labels, events = _follow(
        time,
        sol.angles,
        valid,
        sol.modes,
        ref,
    )
    return angles[:, [0, 2]], unreachable, events, labels


def _plan_quadruped(
    qd: Quadruped, time: FloatArray, target: FloatArray
) -> tuple[FloatArray, np.ndarray, list[Event], list[str]]:
    """Hip and knee commands from the body-pose path, from the home knee branches."""
    sol = quadruped_ik(qd, target)
    ref = qd.home_angles()
    angles, unreachable, labels, events = _follow(
        time,
        sol.angles,
        sol.valid,
        sol.branches,
        ref,
    )
    return angles, unreachable, events, labels


def _fivebar_end(fb: FiveBar, cranks: FloatArray) -> FloatArray:
    """End point E ``(T, 2)`` of the forward solution of ``(t1, t3)`` in the home mode."""
    pose = fivebar_forward(fb, cranks[:, 0], cranks[:, 1])
    k = pose.modes.index(fb.home_mode)
    return np.where(pose.valid[:, k, None], pose.end[:, k], np.nan)


def _fivebar_state(fb: FiveBar, trace: Any) -> FloatArray:
    """Absolute link angles ``(T, 4)`` from the simulated hinges (O, B, D, C)."""
    names = trace.joint_names
    q = trace.qpos
    t1 = q[:, names.index("t1")]
    t3 = q[:, names.index("t3")]
    return np.stack([t1, t1 + q[:, names.index("b")], t3, t3 + q[:, names.index("c")]], -1)


def _quadruped_feet(qd: Quadruped, body: FloatArray, legs: FloatArray) -> FloatArray:
    """Feet ``(T, 2, 2)`` reached from body poses and leg angles (forward, in the plane)."""
    out = np.empty((len(body), 2, 2))
    c, s = np.cos(body[:, 2]), np.sin(body[:, 2])
    for i, leg in enumerate((qd.rear, qd.front)):
        hx, hy = leg.hip
        hip = np.stack([body[:, 0] + c * hx - s * hy, body[:, 1] + s * hx + c * hy], -1)
        thigh = body[:, 2] + legs[:, 2 * i]
        shank = thigh + legs[:, 2 * i + 1]
        out[:, i] = (
            hip
            + leg.thigh * np.stack([np.cos(thigh), np.sin(thigh)], -1)
            + leg.shank * np.stack([np.cos(shank), np.sin(shank)], -1)
        )
    return out


def _plane_frame(sim: Any) -> tuple[FloatArray, FloatArray]:
    """Rotation and origin of the lecture's plane in the world (the ``plane`` body, if any)."""
    from kinsim._mujoco import mujoco

    data = mujoco.MjData(sim.model)
    mujoco.mj_kinematics(sim.model, data)  # type: ignore[no-untyped-call]
    bid = mujoco.mj_name2id(sim.model, mujoco.mjtObj.mjOBJ_BODY, "plane")  # type: ignore[no-untyped-call]
    if bid < 0:
        return np.eye(3), np.zeros(3)
    return data.xmat[bid].reshape(3, 3).copy(), data.xpos[bid].copy()
