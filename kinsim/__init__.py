"""kinsim: a simulation-validated kinematics testbed.

A robot is written once, as a Denavit-Hartenberg table; kinsim derives its forward
kinematics, Jacobian, inverse kinematics and a MuJoCo model, and checks that they agree.

Importing kinsim does no work: no file is read, nothing is compiled, and MuJoCo, dm_control
and Rerun are imported only when a name that needs them is first used (PEP 562).
"""

from __future__ import annotations

from importlib import import_module
from typing import TYPE_CHECKING, Any

from kinsim.dh import (
    Convention,
    DHRow,
    DHTable,
    Frame,
    JointType,
    builtin_robot_names,
    load_model_file,
)
from kinsim.errors import (
    KinsimError,
    ModelFileError,
    ScenarioError,
    ShapeError,
    SimulationError,
    UnknownRobotError,
    UnreachableError,
)
from kinsim.robot import Robot, load_robot
from kinsim.transforms import PoseError, pose_error

__version__ = "0.1.0"

# Names whose modules import MuJoCo, dm_control, Rerun or the IK solvers: loaded on first use.
_LAZY = {
    "IKBatch": "kinsim.ik",
    "IKSolution": "kinsim.ik",
    "TargetError": "kinsim.ik",
    "Leg": "kinsim.linkages",
    "builtin_linkage_names": "kinsim.linkages",
    "fivebar_forward": "kinsim.linkages",
    "fivebar_ik": "kinsim.linkages",
    "quadruped_ik": "kinsim.linkages",
    "FiveBar": "kinsim.linkages",
    "Quadruped": "kinsim.linkages",
    "load_linkage": "kinsim.linkages",
    "Obstacle": "kinsim.sim",
    "SimSettings": "kinsim.mjcf",
    "Simulation": "kinsim.sim",
    "RunData": "kinsim.record",
    "read_recording": "kinsim.replay",
    "write_recording": "kinsim.record",
    "compare_to_baseline": "kinsim.baseline",
    "Scenario": "kinsim.scenario",
    "load_scenario": "kinsim.scenario",
    "ScenarioResult": "kinsim.runner",
    "run_scenario": "kinsim.runner",
}

if TYPE_CHECKING:
    from kinsim.baseline import compare_to_baseline
    from kinsim.ik import IKBatch, IKSolution, TargetError
    from kinsim.linkages import (
        FiveBar,
        Leg,
        Quadruped,
        builtin_linkage_names,
        fivebar_forward,
        fivebar_ik,
        load_linkage,
        quadruped_ik,
    )
    from kinsim.mjcf import SimSettings
    from kinsim.record import RunData, write_recording
    from kinsim.replay import read_recording
    from kinsim.runner import ScenarioResult, run_scenario
    from kinsim.scenario import Scenario, load_scenario
    from kinsim.sim import Obstacle, Simulation


def __getattr__(name: str) -> Any:
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module 'kinsim' has no attribute {name!r}")
    value = getattr(import_module(module), name)
    globals()[name] = value
    return value


__all__ = [
    "Convention",
    "DHRow",
    "DHTable",
    "FiveBar",
    "Frame",
    "IKBatch",
    "IKSolution",
    "JointType",
    "KinsimError",
    "Leg",
    "ModelFileError",
    "Obstacle",
    "PoseError",
    "Quadruped",
    "Robot",
    "RunData",
    "Scenario",
    "ScenarioError",
    "ScenarioResult",
    "ShapeError",
    "SimSettings",
    "Simulation",
    "SimulationError",
    "TargetError",
    "UnknownRobotError",
    "UnreachableError",
    "__version__",
    "builtin_linkage_names",
    "builtin_robot_names",
    "compare_to_baseline",
    "fivebar_forward",
    "fivebar_ik",
    "load_linkage",
    "load_model_file",
    "load_robot",
    "load_scenario",
    "pose_error",
    "quadruped_ik",
    "read_recording",
    "run_scenario",
    "write_recording",
]
