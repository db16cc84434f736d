"""What the physics layer needs of each kind of mechanism: its :class:`Rig`.

A rig is the MuJoCo side of a :class:`~kinsim.model.mechanism.Mechanism`: it builds the
model (MJCF), sets the initial state from the first commands, reads the mechanism's
output and configuration back from a :class:`SimTrace`, measures consistency (MuJoCo
against the analytic model of the same state), says where its scene's floor and pedestal
are, and runs ``kinsim check``. The harness
(:mod:`kinsim.physics.harness`), the checks and ``kinsim build`` go through this protocol
only; :func:`kinsim.physics.rigs.rig_for` picks the rig of a mechanism's ``kind``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any, Protocol

import numpy as np
from numpy.typing import ArrayLike

from kinsim.model.mechanism import Mechanism
from kinsim.model.transforms import FloatArray
from kinsim.physics.settings import SimSettings
from kinsim.physics.xml import Built


@dataclass(frozen=True)
class SimTrace:
    """What a simulation run recorded, one row per command sample.

    Every pose belongs to the ``qpos`` of the same row.

    Attributes:
        time: ``(T,)`` simulation time [s].
        qpos: ``(T, njoint)`` every joint's position, in ``joint_names`` order [rad, m].
        qvel: ``(T, njoint)`` every joint's velocity [rad/s, m/s].
        actuated: ``(T, nact)`` the driven joints' positions, in ``actuated_names`` order.
        ctrl: ``(T, nact)`` the actuator commands [rad, m].
        qfrc_feedforward: ``(T, nact)`` the applied feed-forward [N m, N].
        site_poses: ``(T, nsite, 4, 4)`` ``world_T_site`` of ``site_names``.
        body_poses: ``(T, nbody, 4, 4)`` ``world_T_body`` of ``body_names``.
        torque: ``(T, nact)`` the torque each driven joint's motor applies (servo,
            feed-forward and gravity, after its limit) [N m, N]; None where not recorded.
        torque_needed: ``(T, nact)`` what the motor is asked for, before its limit.
    """

    time: FloatArray
    qpos: FloatArray
    qvel: FloatArray
    actuated: FloatArray
    ctrl: FloatArray
    qfrc_feedforward: FloatArray
    site_poses: FloatArray
    body_poses: FloatArray
    joint_names: tuple[str, ...] = ()
    actuated_names: tuple[str, ...] = ()
    site_names: tuple[str, ...] = ()
    body_names: tuple[str, ...] = ()
    torque: FloatArray | None = None
    torque_needed: FloatArray | None = None

    def site(self, name: str) -> FloatArray:
        """``(T, 4, 4)`` ``world_T_site`` of one site."""
        return self.site_poses[:, self.site_names.index(name)]

    @property
    def tool_poses(self) -> FloatArray:
        """``(T, 4, 4)`` ``world_T_tool`` (serial arms)."""
        return self.site("tool")


@dataclass(frozen=True)
class CheckResult:
    """MuJoCo against the analytic model at many samples: the largest disagreements.

    Attributes:
        robot: Model name.
        samples: Number of random samples.
        method: What was compared, in words.
        figures: Figure name -> largest value over the samples.
        labels: Figure name -> what it is, with its unit (as printed).
        judged: The figures the verdict looks at (the others are for information).
        tolerance: The bound every judged figure must meet.
        seconds: Wall time of the check [s].
    """

    robot: str
    samples: int
    method: str
    figures: Mapping[str, float]
    labels: Mapping[str, str]
    judged: tuple[str, ...]
    tolerance: float
    seconds: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "figures", MappingProxyType(dict(self.figures)))
        object.__setattr__(self, "labels", MappingProxyType(dict(self.labels)))

    @property
    def passed(self) -> bool:
        """Every judged figure finite and within the tolerance (a NaN never passes)."""
        values = [self.figures[k] for k in self.judged]
        return bool(values) and all(math.isfinite(v) and v <= self.tolerance for v in values)

    def to_dict(self) -> dict[str, Any]:
        """Plain dictionary, for JSON: the figures by name, the verdict and its bound."""
        return {
            "robot": self.robot,
            "samples": self.samples,
            "method": self.method,
            **{k: float(v) for k, v in self.figures.items()},
            "judged": list(self.judged),
            "tolerance": self.tolerance,
            "seconds": self.seconds,
            "passed": self.passed,
            "units": {**{k: _unit(v) for k, v in self.labels.items()}, "seconds": "s"},
        }


def _unit(label: str) -> str:
    """The unit a figure's label states in brackets (``"max position error [m]"`` -> m)."""
    start, end = label.rfind("["), label.rfind("]")
    return label[start + 1 : end] if 0 <= start < end else ""


class Runner(Protocol):
    """The part of :class:`kinsim.physics.harness.Simulation` a rig's check uses."""

    @property
    def model(self) -> Any:
        """The compiled ``mujoco.MjModel``."""

    @property
    def settings(self) -> SimSettings:
        """Its physics settings."""

    def run_many(
        self,
        time: ArrayLike,
        commands: ArrayLike,
        velocities: ArrayLike | None = None,
        start: ArrayLike | None = None,
    ) -> list[SimTrace]:
        """Simulate ``(B, T, nact)`` commands, one step per sample."""


@dataclass(frozen=True)
class Consistency:
    """Per-sample consistency: MuJoCo's state against the analytic model of that state.

    Attributes:
        position: ``(T,)`` largest position disagreement [m].
        rotation: ``(T,)`` largest rotation disagreement [rad], or None where the model
            has no orientation to compare.
    """

    position: FloatArray
    rotation: FloatArray | None = None


class Rig(Protocol):
    """The MuJoCo side of one mechanism (see the module docstring)."""

    @property
    def mechanism(self) -> Mechanism:
        """The mechanism."""

    @property
    def default_settings(self) -> SimSettings:
        """Physics settings when a scenario gives none."""

    @property
    def check_samples(self) -> int:
        """Samples of ``kinsim check`` when none are asked for."""

    @property
    def max_check_samples(self) -> int:
        """Most samples ``kinsim check`` takes (its time grows with them; memory does not)."""

    def build(self, settings: SimSettings) -> Built:
        """The MJCF root element and its servos."""

    def retime(self, model: Any, timestep: float) -> None:
        """Set on a compiled model what :meth:`build` derives from the timestep, beside
        ``opt.timestep`` (:meth:`kinsim.physics.harness.Simulation.with_settings`)."""

    def model_xml(self) -> str:
        """The committed ``models/<name>/<name>.xml`` text."""

    def scene_xml(self) -> str:
        """The committed ``models/<name>/scene.xml`` text."""

    def recorded(self, model: Any) -> tuple[list[str], list[str]]:
        """Site and body names a trace records, of the compiled model."""

    def states(self, model: Any, count: int, seed: int) -> FloatArray:
        """``(K, nq)`` states at which the servos' stability is checked (home first)."""

    def initial_state(
        self, model: Any, commands: FloatArray, velocities: FloatArray, start: FloatArray | None
    ) -> tuple[FloatArray, FloatArray]:
        """``(B, nq)`` qpos and ``(B, nv)`` qvel at the first commands ``(B, nact)`` and
        velocities; ``start`` ``(B, 4, 4)``: the first targets (where the mechanism's
        state is not fixed by its commands)."""

    def output(self, trace: SimTrace) -> FloatArray:
        """``(T, 4, 4)`` the simulated output, in the mechanism's task frame."""

    def config(self, trace: SimTrace) -> FloatArray:
        """``(T, m)`` the simulated configuration (what the mechanism's measures take)."""

    def consistency(self, trace: SimTrace) -> Consistency:
        """MuJoCo against the analytic model at every sample of a run."""

    def levers(self) -> FloatArray | None:
        """``(njoint,)`` how far a point of the mechanism may move per unit of each joint
        [m/rad, 1 for a slide] (:func:`kinsim.physics.world.levers`), for the world checks;
        None where the mechanism carries no collision geometry to judge (the linkages)."""

    def floor(self) -> float:
        """Height [m] of the floor of the mechanism's scene (world z)."""

    def pedestal(self) -> tuple[FloatArray, float] | None:
        """The column the mechanism stands on in its scene: ``(2, 3)`` its axis, from the
        floor up to frame 0 [m], and its radius [m]; None where there is none."""

    def check(self, sim: Runner, samples: int, seed: int) -> CheckResult:
        """``kinsim check``: MuJoCo against the analytic model at random samples."""


def world_points(mechanism: Mechanism, poses: FloatArray) -> FloatArray:
    """``(T, 3)`` world positions of task-frame poses ``(T, 4, 4)``."""
    frame = mechanism.task_frame
    p = np.asarray(poses, dtype=float)[..., :3, 3]
    return np.asarray(p @ frame[:3, :3].T + frame[:3, 3], dtype=float)


__all__ = ["CheckResult", "Consistency", "Rig", "Runner", "SimTrace", "world_points"]
