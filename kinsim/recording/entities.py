"""The layout of a kinsim recording: entity paths, the timeline, quaternion order.

Entity paths (no leading slash; the timeline is ``sim_time``, a duration in seconds):

- ``world``: static view coordinates (right-handed, z up)
- ``world/bodies/<body>``: ``Transform3D`` world_T_body over time (stored as float32)
- ``world/bodies/<body>/geoms/<i>``: static geometry in the body frame (world: ``world/geoms/<i>``)
- ``world/target``: ``Points3D``, one target per time (target paths only)
- ``world/tool_cmd``: ``Points3D``, the output of the joint commands [m]
- ``world/tool_sim``: ``Points3D``, the simulated output (tool site, end point, body) [m]
- ``world/paths/{target,tool_cmd,tool_sim}``: static ``LineStrips3D`` of the whole paths
- ``world/markers/<event kind>``: static ``Points3D`` where each event happened (labelled)
- ``joints/q_cmd``: ``Scalars`` (T, n): commanded joint values [rad | m]
- ``joints/q_sim``: ``Scalars`` (T, n): simulated joint values [rad | m]
- ``errors/<name>``: ``Scalars`` (T,): consistency [m], tracking [m], tracking_rot [rad], task [m],
  task_rot [rad]
- ``singularity/manipulability``: ``Scalars`` (T,): the mechanism's singularity measure
- ``events/branch_switch``: ``TextLog`` at the times the IK branch switched
- ``events/unreachable``: ``TextLog`` at the times of unreachable samples
- ``meta/run``: static JSON: scenario, robot, kinsim version, names, mode
- ``meta/scenario``: static text: the scenario's TOML source
- ``meta/summary``: static JSON: the reported figures (max errors, verdict, ...)

For a person (full recordings only; not read back by kinsim, see :mod:`.layout`):

- ``world/bodies/<body>/label``: static ``Points3D`` naming the frame at its z axis' tip
- ``world/unreachable/<i>``: static ``LineStrips3D``, the target path of unreachable stretch i
- ``plots/position_error/{tracking,task}``: ``Scalars`` [mm]
- ``plots/rotation_error/tracking_rot``, ``.../task_rot``: ``Scalars`` [deg]
- ``plots/consistency/consistency``: ``Scalars``, log10 of the consistency [m]
- ``plots/events/<event kind>``: ``Scalars`` 0 at each event's time (markers on the time axes)
- ``plots/unreachable/<i>``: ``Scalars`` 0 from the start to the end of stretch i
- ``motion/{speed,acc,jerk}``: ``Scalars`` (T, 2): the tool's speed [m/s], acceleration
  [m/s^2] and jerk [m/s^3], commanded and simulated (columns; serial robots)
- ``meta/report``: static Markdown: the verdict and the summary in the run table's units

Rerun's quaternions are ``xyzw``, kinsim's ``wxyz``: :func:`to_rerun_quat` and
:func:`from_rerun_quat` are the only reordering in kinsim.
"""

from __future__ import annotations

import math
import os
import uuid
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt
import rerun as rr

from kinsim.model.transforms import FloatArray

APP_ID = "kinsim"
TIMELINE = "sim_time"

WORLD = "world"
BODIES = "world/bodies"
WORLD_GEOMS = "world/geoms"
TARGET = "world/target"
TOOL_CMD = "world/tool_cmd"
TOOL_SIM = "world/tool_sim"
PATHS = "world/paths"
PATH_NAMES = ("target", "tool_cmd", "tool_sim")
MARKERS = "world/markers"
Q_CMD = "joints/q_cmd"
Q_SIM = "joints/q_sim"
PLOT_JOINTS = {"rad": "plots/joints_rad", "m": "plots/joints_m"}
"""A plot per joint unit, for an arm that mixes revolute and prismatic joints (the SI
series under ``joints/`` hold every joint)."""
ERRORS = "errors"
ERROR_NAMES = ("consistency", "tracking", "tracking_rot", "task", "task_rot")
MANIPULABILITY = "singularity/manipulability"
EVENTS = "events"
META_RUN = "meta/run"
META_SCENARIO = "meta/scenario"
META_SUMMARY = "meta/summary"
META_REPORT = "meta/report"
META_VERDICT = "meta/verdict"
UNREACHABLE_PATHS = "world/unreachable"
PLOT_POSITION = "plots/position_error"
PLOT_ROTATION = "plots/rotation_error"
PLOT_CONSISTENCY = "plots/consistency"
PLOT_CLEARANCE = "plots/clearance"
PLOT_TORQUE = "plots/torque"
PLOT_EVENTS = "plots/events"
PLOT_UNREACHABLE = "plots/unreachable"
MOTION = "motion"
MOTION_KINDS = ("speed", "acc", "jerk")

TEMP_SUFFIX = ".kinsim-tmp"
"""Suffix of the temporary file an output is written to before it replaces the old one."""


def temp_path(path: Path) -> Path:
    """A fresh temporary file name next to ``path`` (same folder, so ``os.replace`` is
    atomic); the process id in it lets a later run sweep what a killed one left."""
    return path.parent / f".{path.name}.{os.getpid()}.{uuid.uuid4().hex}{TEMP_SUFFIX}"


BASELINE_MAX_SAMPLES = 400
"""A baseline keeps at most this many time samples of each series."""


def error_entity(name: str) -> str:
    """Entity path of one error series, e.g. ``errors/tracking``."""
    return f"{ERRORS}/{name}"


def event_entity(kind: str) -> str:
    """Entity path of one event kind, e.g. ``events/unreachable``."""
    return f"{EVENTS}/{kind}"


def body_entity(body: str) -> str:
    """Entity path of a body's world pose, e.g. ``world/bodies/link3``."""
    return f"{BODIES}/{rr.escape_entity_path_part(body)}"


def baseline_indices(n_samples: int, max_samples: int = BASELINE_MAX_SAMPLES) -> npt.NDArray[Any]:
    """Sample indices a baseline keeps: every k-th sample plus the last one."""
    if n_samples == 0:
        return np.zeros(0, dtype=np.intp)
    stride = max(1, math.ceil(n_samples / max_samples))
    return np.unique(np.r_[np.arange(0, n_samples, stride), n_samples - 1])


def to_rerun_quat(quat_wxyz: FloatArray) -> FloatArray:
    """kinsim's ``wxyz`` quaternions to Rerun's ``xyzw``; the only reordering in kinsim."""
    return np.ascontiguousarray(np.roll(quat_wxyz, -1, axis=-1))


def from_rerun_quat(quat_xyzw: FloatArray) -> FloatArray:
    """Rerun's ``xyzw`` quaternions back to kinsim's ``wxyz`` (inverse of :func:`to_rerun_quat`)."""
    return np.roll(quat_xyzw, 1, axis=-1)
