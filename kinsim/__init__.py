"""kinsim: a simulation-validated kinematics testbed.

A robot is written once, as a Denavit-Hartenberg table; kinsim derives its forward
kinematics, Jacobian, inverse kinematics and a MuJoCo model, and checks that they agree.

The package is layered along the data flow, each layer importing only from those below
it: :mod:`kinsim.model` -> :mod:`kinsim.ik` -> :mod:`kinsim.workspace` -> :mod:`kinsim.physics` ->
:mod:`kinsim.scenario` -> :mod:`kinsim.recording` -> :mod:`kinsim.jobs` ->
:mod:`kinsim.cli`. Importing kinsim does no work: no file is read, nothing is compiled,
and every name below is imported from its layer when it is first used (PEP 562).

Subpackages and modules:

- ``model``: what a mechanism is: DH tables, chains, transforms, linkages, model files
- ``ik``: every solution of a target, verified by FK
- ``workspace``: maps of what a mechanism reaches
- ``physics``: MuJoCo: models of every mechanism, one simulation harness, checks
- ``calibration``: the DH table a robot really has, from measured tool poses
- ``scenario``: what a run is, and running it
- ``recording``: Rerun recordings of runs, read back, and baselines
- ``jobs``: runs as a user starts them: one run, many, sweeps, grading, workspace maps
- ``cli``: the ``kinsim`` command line: parsing and printing only
- ``errors``: every exception kinsim raises, in one place
- ``version``: the kinsim version
- ``cache``: the user cache folder (compiled kernels, default workspace maps)
- ``testing``: the pytest plugin: regression tests against physics in a user's own suite
- ``__main__``: ``python -m kinsim``
"""

from __future__ import annotations

import os
import sys
from importlib import import_module
from typing import TYPE_CHECKING, Any

from kinsim.cache import cache_folder as _cache_folder
from kinsim.version import __version__

# numba's parallel kernels run on OpenMP, whose idle threads spin by default. On 2 cores
# that made every parallel kernel call cost ~7.8 ms whatever its size (a trivial prange
# over 100 numbers: 7.8 ms spinning, 8 us passive), and in a run, where MuJoCo steps on
# one thread while IK and the rates launch kernels on the other, the spinning took the
# cores from the physics. Set here, before any kernel module can load OpenMP, so that the
# Python API, the CLI, tests and the workers of -j and sweeps all wait passively; read
# once, when OpenMP loads; a user's own value is kept.
os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")
# numba caches compiled kernels next to their sources by default: read-only in a wheel's
# site-packages (every process would compile again). A user cache folder instead (one
# sub-folder per source folder, so checkouts never share entries); a user's own value kept.
os.environ.setdefault("NUMBA_CACHE_DIR", str(_cache_folder("numba")))
# numba reads that variable once, when it is imported: imported before kinsim (a user's
# script, a notebook), it would cache kinsim's kernels next to their sources all the same.
# Its setting is read again as each kernel is made, after this.
if "numba" in sys.modules and not getattr(sys.modules["numba"].config, "CACHE_DIR", ""):
    sys.modules["numba"].config.CACHE_DIR = os.environ["NUMBA_CACHE_DIR"]

# Public name -> the module that defines it, imported on first use.
_LAZY = {
    "Convention": "kinsim.model.dh",
    "DHRow": "kinsim.model.dh",
    "DHTable": "kinsim.model.dh",
    "Frame": "kinsim.model.dh",
    "JointType": "kinsim.model.dh",
    "KinsimError": "kinsim.errors",
    "ModelFileError": "kinsim.errors",
    "ParameterError": "kinsim.errors",
    "ScenarioError": "kinsim.errors",
    "ShapeError": "kinsim.errors",
    "SimulationError": "kinsim.errors",
    "TargetError": "kinsim.errors",
    "UnknownRobotError": "kinsim.errors",
    "UnreachableError": "kinsim.errors",
    "PoseError": "kinsim.model.transforms",
    "pose_error": "kinsim.model.transforms",
    "pose": "kinsim.model.transforms",
    "rotx": "kinsim.model.transforms",
    "roty": "kinsim.model.transforms",
    "rotz": "kinsim.model.transforms",
    "rpy2r": "kinsim.model.transforms",
    "rpy2tr": "kinsim.model.transforms",
    "tr2rpy": "kinsim.model.transforms",
    "transl": "kinsim.model.transforms",
    "trinv": "kinsim.model.transforms",
    "trotx": "kinsim.model.transforms",
    "troty": "kinsim.model.transforms",
    "trotz": "kinsim.model.transforms",
    "builtin_robot_names": "kinsim.model.catalog",
    "builtin_linkage_names": "kinsim.model.catalog",
    "load_linkage": "kinsim.model.catalog",
    "load_model_file": "kinsim.model.modelfile",
    "Mechanism": "kinsim.model.mechanism",
    "FiveBar": "kinsim.model.fivebar",
    "fivebar_forward": "kinsim.model.fivebar",
    "fivebar_ik": "kinsim.model.fivebar",
    "Leg": "kinsim.model.quadruped",
    "Quadruped": "kinsim.model.quadruped",
    "quadruped_ik": "kinsim.model.quadruped",
    "IKBatch": "kinsim.ik.solution",
    "IKResult": "kinsim.ik.solution",
    "IKSolution": "kinsim.ik.solution",
    "Robot": "kinsim.ik.robot",
    "load_robot": "kinsim.ik.robot",
    "load_mechanism": "kinsim.ik.robot",
    "Obstacle": "kinsim.physics.settings",
    "SimSettings": "kinsim.physics.settings",
    "Simulation": "kinsim.physics.harness",
    "Scenario": "kinsim.scenario.spec",
    "load_scenario": "kinsim.scenario.load",
    "RunData": "kinsim.scenario.result",
    "ScenarioResult": "kinsim.scenario.result",
    "read_recording": "kinsim.recording.read",
    "write_recording": "kinsim.recording.write",
    "compare_to_baseline": "kinsim.recording.baseline",
    "run_scenario": "kinsim.jobs.run",
    "WorkspaceMap": "kinsim.workspace.map",
    "workspace_map": "kinsim.workspace.build",
    "Calibration": "kinsim.calibration.result",
    "Measurements": "kinsim.calibration.measurements",
    "MeasurementError": "kinsim.errors",
    "calibrate": "kinsim.calibration.identify",
    "read_measurements": "kinsim.calibration.measurements",
    "AxisLine": "kinsim.model.from_axes",
    "dh_from_axes": "kinsim.model.from_axes",
    "import_robot": "kinsim.physics.importer",
    "load_description_robot": "kinsim.physics.importer",
    "write_import": "kinsim.physics.importer",
    "export_urdf": "kinsim.physics.urdf_export",
    "grade": "kinsim.jobs.grade",
}

if TYPE_CHECKING:
    from kinsim.calibration.identify import calibrate
    from kinsim.calibration.measurements import Measurements, read_measurements
    from kinsim.calibration.result import Calibration
    from kinsim.errors import (
        KinsimError,
        MeasurementError,
        ModelFileError,
        ParameterError,
        ScenarioError,
        ShapeError,
        SimulationError,
        TargetError,
        UnknownRobotError,
        UnreachableError,
    )
    from kinsim.ik.robot import Robot, load_mechanism, load_robot
    from kinsim.ik.solution import IKBatch, IKResult, IKSolution
    from kinsim.jobs.grade import grade
    from kinsim.jobs.run import run_scenario
    from kinsim.model.catalog import builtin_linkage_names, builtin_robot_names, load_linkage
    from kinsim.model.dh import Convention, DHRow, DHTable, Frame, JointType
    from kinsim.model.fivebar import FiveBar, fivebar_forward, fivebar_ik
    from kinsim.model.from_axes import AxisLine, dh_from_axes
    from kinsim.model.mechanism import Mechanism
    from kinsim.model.modelfile import load_model_file
    from kinsim.model.quadruped import Leg, Quadruped, quadruped_ik
    from kinsim.model.transforms import (
        PoseError,
        pose,
        pose_error,
        rotx,
        roty,
        rotz,
        rpy2r,
        rpy2tr,
        tr2rpy,
        transl,
        trinv,
        trotx,
        troty,
        trotz,
    )
    from kinsim.physics.harness import Simulation
    from kinsim.physics.importer import import_robot, load_description_robot, write_import
    from kinsim.physics.settings import Obstacle, SimSettings
    from kinsim.physics.urdf_export import export_urdf
    from kinsim.recording.baseline import compare_to_baseline
    from kinsim.recording.read import read_recording
    from kinsim.recording.write import write_recording
    from kinsim.scenario.load import load_scenario
    from kinsim.scenario.result import RunData, ScenarioResult
    from kinsim.scenario.spec import Scenario
    from kinsim.workspace.build import workspace_map
    from kinsim.workspace.map import WorkspaceMap


def __getattr__(name: str) -> Any:
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module 'kinsim' has no attribute {name!r}")
    value = getattr(import_module(module), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(__all__)


__all__ = [
    "AxisLine",
    "Calibration",
    "Convention",
    "DHRow",
    "DHTable",
    "FiveBar",
    "Frame",
    "IKBatch",
    "IKResult",
    "IKSolution",
    "JointType",
    "KinsimError",
    "Leg",
    "MeasurementError",
    "Measurements",
    "Mechanism",
    "ModelFileError",
    "Obstacle",
    "ParameterError",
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
    "WorkspaceMap",
    "__version__",
    "builtin_linkage_names",
    "builtin_robot_names",
    "calibrate",
    "compare_to_baseline",
    "dh_from_axes",
    "export_urdf",
    "fivebar_forward",
    "fivebar_ik",
    "grade",
    "import_robot",
    "load_description_robot",
    "load_linkage",
    "load_mechanism",
    "load_model_file",
    "load_robot",
    "load_scenario",
    "pose",
    "pose_error",
    "quadruped_ik",
    "read_measurements",
    "read_recording",
    "rotx",
    "roty",
    "rotz",
    "rpy2r",
    "rpy2tr",
    "run_scenario",
    "tr2rpy",
    "transl",
    "trinv",
    "trotx",
    "troty",
    "trotz",
    "workspace_map",
    "write_import",
    "write_recording",
]
