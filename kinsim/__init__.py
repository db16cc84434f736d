"""kinsim: a simulation-validated kinematics testbed.

A robot is written once, as a Denavit-Hartenberg table; kinsim derives its forward
kinematics, Jacobian, inverse kinematics and a MuJoCo model, and checks that they agree.
Importing kinsim does no work: no file is read and nothing is compiled until asked.
"""

from kinsim.dh import Convention, DHRow, DHTable, Frame, JointType, load_model_file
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

__version__ = "0.1.0"

__all__ = [
    "Convention",
    "DHRow",
    "DHTable",
    "Frame",
    "JointType",
    "KinsimError",
    "ModelFileError",
    "Robot",
    "ScenarioError",
    "ShapeError",
    "SimulationError",
    "UnknownRobotError",
    "UnreachableError",
    "__version__",
    "load_model_file",
    "load_robot",
]
