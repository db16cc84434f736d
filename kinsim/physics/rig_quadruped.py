"""The MuJoCo side of the planar quadruped: model, readouts, consistency, ``kinsim check``.

Consistency of a run: the larger of MuJoCo's loop gaps (each foot site to its ground point)
and the distance between the fixed feet and the feet the solver reaches from the simulated
body pose and leg angles (forward, in the plane).

``kinsim check``: random body poses near home, commanded through
:func:`~kinsim.model.quadruped.quadruped_ik` along a smooth path; after settling, the
simulated leg angles are compared with the IK of the simulated body pose, and the hip
sites with the IK's hip points.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from kinsim.errors import SimulationError
from kinsim.model.mechanism import planar_coordinates, planar_poses
from kinsim.model.planar import unit
from kinsim.model.quadruped import BRANCHES, Quadruped, quadruped_ik
from kinsim.model.transforms import FloatArray
from kinsim.physics.linkage_model import quadruped_model
from kinsim.physics.rig import CheckResult, Consistency, Runner, SimTrace
from kinsim.physics.rig_linkage import (
    JUDGED,
    LABELS,
    LOOP_TOLERANCE,
    LinkageRig,
    check_time,
    final_states,
    loop_gap,
    task_xy,
    wrap,
)
from kinsim.physics.settings import SimSettings
from kinsim.physics.xml import Built

_LOOPS = (("rear_foot", "rear_ground"), ("front_foot", "front_ground"))
_BODY = ("x_B", "y_B", "phi_B")
_CHECK_SPREAD = np.array([0.04, 0.03, math.radians(8.0)])


@dataclass(frozen=True)
class QuadrupedRig(LinkageRig[Quadruped]):
    """The MuJoCo side of a :class:`~kinsim.model.quadruped.Quadruped`."""

    def build(self, settings: SimSettings) -> Built:
        """The quadruped's MJCF (:func:`kinsim.physics.linkage_model.quadruped_model`)."""
        return quadruped_model(self.mechanism, settings)

    def initial_state(
        self, model: Any, commands: FloatArray, velocities: FloatArray, start: FloatArray | None
    ) -> tuple[FloatArray, FloatArray]:
        """The body at the first target (default: home), the legs at the first commands."""
        n = commands.shape[0]
        if start is None:
            body = np.tile(np.array(self.mechanism.home), (n, 1))
        else:
            body = np.stack(planar_coordinates(np.asarray(start, dtype=float)), axis=-1)
        if not np.all(np.isfinite(body)):
            raise SimulationError("quadruped: the first body pose is not finite", 0.0)
        return np.concatenate([body, commands], axis=1), np.zeros((n, model.nv))

    def output(self, trace: SimTrace) -> FloatArray:
        """The simulated body pose (the torso's planar joints)."""
        body = self._body(trace)
        return planar_poses(body[:, :2], body[:, 2])

    def config(self, trace: SimTrace) -> FloatArray:
        """The simulated leg angles."""
        return trace.actuated

    def consistency(self, trace: SimTrace) -> Consistency:
        """Loop gaps, and the feet reached from the simulated state against the fixed feet."""
        qd = self.mechanism
        feet = _feet(qd, self._body(trace), trace.actuated)
        fixed = np.array([qd.rear.foot, qd.front.foot])
        solver = np.linalg.norm(feet - fixed, axis=-1).max(axis=1)
        return Consistency(np.maximum(loop_gap(trace, _LOOPS), solver))

    def check(self, sim: Runner, samples: int, seed: int) -> CheckResult:
        """Settled runs to random body poses near home against the IK of the settled body."""
        start = time.perf_counter()
        qd = self.mechanism
        rng = np.random.default_rng(seed)
        t, ramp = check_time(sim.settings.timestep)
        home = np.array(qd.home)
        branch = f"{qd.rear.knee}/{qd.front.knee}"
        targets = home + rng.uniform(-1, 1, (samples, 3)) * _CHECK_SPREAD
        k = BRANCHES.index(branch)
        start_pose = planar_poses(home[:2], home[2])

        def block(lo: int, hi: int) -> tuple[FloatArray, FloatArray]:
            path = home + (targets[lo:hi] - home)[:, None, :] * ramp  # (B, T, 3)
            ik = quadruped_ik(qd, path.reshape(-1, 3))
            if not np.all(ik.valid[:, k]):
                raise SimulationError(
                    f"{qd.name}: a random body pose near home is unreachable", 0.0
                )
            cmd = ik.angles[:, k].reshape(hi - lo, t.size, 4)
            return cmd, np.repeat(start_pose[None], hi - lo, axis=0)

        traces = final_states(sim, t, samples, block)
        body = np.array([self._body(tr)[-1] for tr in traces])
        legs = np.array([tr.actuated[-1] for tr in traces])
        sol = quadruped_ik(qd, body)
        hips = np.array(
            [[task_xy(qd, tr.site(h)[-1]) for h in ("rear_hip", "front_hip")] for tr in traces]
        )
        figures = {
            "closure_error": max(float(loop_gap(tr, _LOOPS)[-1]) for tr in traces),
            "position_error": float(np.linalg.norm(hips - sol.hips, axis=-1).max()),
            "angle_error": float(np.abs(wrap(legs - sol.angles[:, k])).max()),
            "tracking_error": float(np.abs(body - targets).max()),
        }
        return CheckResult(
            robot=qd.name,
            samples=samples,
            method="settled runs to random targets, MuJoCo vs solver",
            figures=figures,
            labels=LABELS,
            judged=JUDGED,
            tolerance=LOOP_TOLERANCE,
            seconds=time.perf_counter() - start,
        )

    @staticmethod
    def _body(trace: SimTrace) -> FloatArray:
        idx = [trace.joint_names.index(j) for j in _BODY]
        return trace.qpos[:, idx]


def _feet(qd: Quadruped, body: FloatArray, legs: FloatArray) -> FloatArray:
    """Feet ``(T, 2, 2)`` reached from body poses and leg angles (forward, in the plane)."""
    out = np.empty((len(body), 2, 2))
    c, s = np.cos(body[:, 2]), np.sin(body[:, 2])
    for i, leg in enumerate((qd.rear, qd.front)):
        hx, hy = leg.hip
        hip = np.stack([body[:, 0] + c * hx - s * hy, body[:, 1] + s * hx + c * hy], -1)
        thigh = body[:, 2] + legs[:, 2 * i]
        shank = thigh + legs[:, 2 * i + 1]
        out[:, i] = hip + leg.thigh * unit(thigh) + leg.shank * unit(shank)
    return out
