"""A validated scenario: what moves, along which path, judged how. SI units throughout.

A scenario says which mechanism moves along which path, how IK picks among its solutions,
how the physics is set up, what tolerances apply and what outcome is expected. Files are
read by :mod:`kinsim.scenario.load`, one parser per TOML table
(:mod:`kinsim.scenario.tables`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from kinsim.model.mechanism import Mechanism
from kinsim.model.transforms import FloatArray
from kinsim.physics.settings import Obstacle, SimSettings
from kinsim.scenario.trajectory import TimeScaling

PATH_KINDS = ("joint", "line", "circle", "poses", "branch_tour", "lissajous", "self_motion")
IK_POLICIES = ("continuous", "branch", "collision_free")
EXPECTATIONS = ("pass", "unreachable", "collision", "torque")
MAX_SAMPLES = 20_000_000
"""A run has at most this many time samples (one physics step each; 5.5 h at 1 kHz). A run
is taken in pieces, so its memory does not grow with them; its time does."""
RECORD_ERRORS = ("max", "full")
"""``record.errors``: the largest value of each recorded interval, or every step."""


@dataclass(frozen=True)
class PathSpec:
    """The path, in SI units. Fields not used by ``kind`` keep their defaults."""

    kind: str
    duration: float
    """[s]"""
    time_scaling: TimeScaling = TimeScaling.QUINTIC
    orientation: str = "fixed"
    """``fixed`` (hold the first pose's orientation) or ``interpolate`` (slerp)."""
    waypoints: tuple[tuple[float, ...], ...] = ()
    """Joint waypoints (``joint``) [rad | m]."""
    poses: tuple[tuple[tuple[float, ...], ...], ...] = ()
    """4x4 waypoint poses (``line``: start and end; ``poses``; ``branch_tour``: one)."""
    branches: int = 0
    """``branch_tour``: the number of IK solutions of its pose, found at loading."""
    center: tuple[float, ...] = ()
    """Circle centre [m]; lissajous centre (point [m] or body pose [m, m, rad])."""
    radius: float = 0.0
    normal: tuple[float, float, float] = (0.0, 0.0, 1.0)
    turns: float = 1.0
    start_angle: float = 0.0
    sweep: tuple[float, ...] = ()
    """``self_motion``: the redundant joint's first and last value [rad | m]."""
    amplitude: tuple[float, ...] = ()
    frequency: tuple[float, ...] = ()
    phase: tuple[float, ...] = ()

    def pose_array(self) -> FloatArray:
        """The waypoint poses as an ``(m, 4, 4)`` array."""
        return np.asarray(self.poses, dtype=float).reshape(-1, 4, 4)


@dataclass(frozen=True)
class Tolerances:
    """What a passing run must keep to."""

    consistency: float = 1e-9
    """Simulated site vs FK of the simulated qpos [m]."""
    tracking: float = 1e-3
    """Simulated tool vs FK of the commands, after ``settle`` [m]."""
    tracking_rot: float = math.radians(0.5)
    """Rotation part of tracking, after ``settle`` [rad]."""
    task: float = 1e-3
    """Simulated tool vs the Cartesian target, after ``settle`` [m]."""
    task_rot: float = math.radians(0.5)
    """Rotation part of the task error, after ``settle`` [rad] (a tool pose's target: an
    IK answer that reaches the point with the wrong orientation fails here)."""
    settle: float = 0.2
    """Start-up time excluded from tracking and task verdicts [s]."""
    clearance: float = 0.0
    """Smallest distance the robot keeps from the floor, its pedestal, the obstacles and
    itself, at every sample [m]; 0: touching passes, any penetration fails."""


@dataclass(frozen=True)
class RecordSettings:
    """What a run's recording keeps (the ``[record]`` table).

    Body poses, tool and target points and joint series are recorded at ``rate`` (every
    ``stride`` steps, and the last one); errors either at every step (``"full"``) or, for
    each interval between two recorded samples, at the step where each error is largest
    (``"max"``): decimation never hides a worst case.
    """

    rate: float = 50.0
    """[Hz] sampling rate of poses, points and joints (at or above the step rate: every step)."""
    errors: str = "max"
    """``"max"`` or ``"full"``."""

    def stride(self, timestep: float) -> int:
        """Steps between two recorded samples at ``timestep`` [s]."""
        return max(1, round(1.0 / (self.rate * timestep)))


@dataclass(frozen=True)
class Scenario:
    """A validated scenario, SI units throughout."""

    name: str
    path: Path
    """The scenario file."""
    source: str
    """The file's text (recorded as metadata)."""
    robot: str
    """Built-in model name, or a resolved model file path."""
    motion: PathSpec
    mechanism: Mechanism = field(repr=False, compare=False)
    """The loaded mechanism (a :class:`~kinsim.ik.robot.Robot`, a five-bar, ...)."""
    description: str = ""
    expect: str = "pass"
    ik_policy: str = "continuous"
    ik_branch: str = ""
    ik_solver: str = ""
    """A user's IK function (``module:function``, ``file.py:function``), or ``""``: then
    ``mechanism`` is a :class:`~kinsim.ik.user_solvers.user.UserIK` that calls it."""
    q_start: tuple[float, ...] | None = None
    sim: SimSettings = field(default_factory=SimSettings)
    """Physics settings (the mechanism's defaults where the file gives none)."""
    tolerances: Tolerances = field(default_factory=Tolerances)
    obstacles: tuple[Obstacle, ...] = ()
    record: RecordSettings = field(default_factory=RecordSettings)
    rate_limits: tuple[tuple[float, ...], ...] | None = None
    """``(dof, 3)`` joint speed, acceleration and jerk limits the commands must keep to
    [SI]; ``inf`` where a kind is not judged; None: none judged (``[limits]``)."""
    plant: Mechanism | None = field(default=None, repr=False, compare=False)
    """The mechanism MuJoCo simulates when it is not the one IK plans for (a robot with
    a perturbed DH table, in a tolerance study); None: the same."""

    @property
    def simulated(self) -> Mechanism:
        """The mechanism MuJoCo simulates: :attr:`plant`, else :attr:`mechanism`."""
        return self.mechanism if self.plant is None else self.plant

    @property
    def linkage(self) -> bool:
        """True when the mechanism is a closed chain (five-bar, quadruped)."""
        return self.mechanism.convention == "linkage"
