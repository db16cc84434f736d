"""The MuJoCo side of the five-bar: its model, readouts, consistency and ``kinsim check``.

Consistency of a run (the loop is closed by a soft equality constraint, so this is ~1e-7
m, not ~1e-15 m as for a serial chain): the larger of MuJoCo's loop gap (``A`` to
``A_right``) and the distance between the simulated end point ``E`` and the solver's
forward solution of the simulated cranks.

``kinsim check``: random crank angles within 25 deg of home (home assembly mode); after
settling, the simulated passive angles and end point are compared with
:func:`~kinsim.model.fivebar.fivebar_forward` of the simulated crank angles.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from kinsim.errors import SimulationError
from kinsim.model.fivebar import FiveBar, fivebar_forward, fivebar_joint_angles
from kinsim.model.mechanism import planar_poses
from kinsim.model.transforms import FloatArray, pose_error
from kinsim.physics.linkage_model import fivebar_model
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

_LOOPS = (("A", "A_right"),)
_CHECK_SPREAD = math.radians(25.0)


@dataclass(frozen=True)
class FiveBarRig(LinkageRig[FiveBar]):
    """The MuJoCo side of a :class:`~kinsim.model.fivebar.FiveBar`."""

    def build(self, settings: SimSettings) -> Built:
        """The five-bar's MJCF (:func:`kinsim.physics.linkage_model.fivebar_model`)."""
        return fivebar_model(self.mechanism, settings)

    def initial_state(
        self, model: Any, commands: FloatArray, velocities: FloatArray, start: FloatArray | None
    ) -> tuple[FloatArray, FloatArray]:
        """Assembled at the first cranks, in the home assembly mode, at rest."""
        fb = self.mechanism
        pose = fivebar_forward(fb, commands[:, 0], commands[:, 1])
        k = pose.modes.index(fb.home_mode)
        if not np.all(pose.valid[:, k]):
            raise SimulationError("five-bar: the first command cannot be assembled", 0.0)
        qpos = np.asarray(fivebar_joint_angles(pose.angles[:, k])[:, :4], dtype=float)
        return qpos, np.zeros((commands.shape[0], model.nv))

    def output(self, trace: SimTrace) -> FloatArray:
        """The end point site ``E``."""
        return planar_poses(task_xy(self.mechanism, trace.site("E")))

    def config(self, trace: SimTrace) -> FloatArray:
        """Absolute link angles from the simulated hinges at O, B, D, C."""
        q = trace.qpos
        names = trace.joint_names
        t1, t3 = q[:, names.index("t1")], q[:, names.index("t3")]
        b, c = q[:, names.index("b")], q[:, names.index("c")]
        return np.stack([t1, t1 + b, t3, t3 + c], axis=-1)

    def consistency(self, trace: SimTrace) -> Consistency:
        """Loop gap and the solver's end point of the simulated cranks against ``E``."""
        predicted = self.mechanism.output(trace.actuated)
        solver = pose_error(self.output(trace), predicted).position
        return Consistency(np.maximum(loop_gap(trace, _LOOPS), solver))

    def check(self, sim: Runner, samples: int, seed: int) -> CheckResult:
        """Settled runs to random crank angles near home against the forward solution."""
        start = time.perf_counter()
        fb = self.mechanism
        rng = np.random.default_rng(seed)
        t, ramp = check_time(sim.settings.timestep)
        # The servos' setpoints come first; the feed-forward motors after them.
        home = np.asarray(sim.model.key_ctrl[0][: len(fb.actuated_names)], dtype=float)
        targets = np.empty((0, 2))
        while targets.shape[0] < samples:
            cand = home + rng.uniform(-1, 1, (samples, 2)) * _CHECK_SPREAD
            pose = fivebar_forward(fb, cand[:, 0], cand[:, 1])
            targets = np.vstack([targets, cand[pose.valid[:, 0]]])
        targets = targets[:samples]
        traces = final_states(
            sim,
            t,
            samples,
            lambda lo, hi: (home + (targets[lo:hi] - home)[:, None, :] * ramp, None),
        )
        final = np.array([self.config(tr)[-1] for tr in traces])
        sol = fivebar_forward(fb, final[:, 0], final[:, 2])
        k = sol.modes.index(fb.home_mode)
        end = np.array([task_xy(fb, tr.site("E")[-1]) for tr in traces])
        figures = {
            "closure_error": max(float(loop_gap(tr, _LOOPS)[-1]) for tr in traces),
            "position_error": float(np.linalg.norm(end - sol.end[:, k], axis=-1).max()),
            "angle_error": float(
                np.abs(wrap(final[:, [1, 3]] - sol.angles[:, k][:, [1, 3]])).max()
            ),
            "tracking_error": float(np.abs(wrap(final[:, [0, 2]] - targets)).max()),
        }
        return CheckResult(
            robot=fb.name,
            samples=samples,
            method="settled runs to random targets, MuJoCo vs solver",
            figures=figures,
            labels=LABELS,
            judged=JUDGED,
            tolerance=LOOP_TOLERANCE,
            seconds=time.perf_counter() - start,
        )
