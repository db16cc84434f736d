"""The curated public API (DESIGN.md) and "no work at import"."""

from __future__ import annotations

import json
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

import kinsim
from kinsim.model.catalog import models_root


@pytest.mark.slow
def test_all_is_sorted_unique_and_every_name_imports() -> None:
    assert list(kinsim.__all__) == sorted(set(kinsim.__all__))
    for name in kinsim.__all__:
        assert hasattr(kinsim, name), name
    namespace: dict[str, object] = {}
    exec("from kinsim import *", namespace)
    assert set(kinsim.__all__) <= set(namespace)


def test_version_is_a_string() -> None:
    assert isinstance(kinsim.__version__, str)
    assert kinsim.__version__.count(".") >= 1


def test_error_hierarchy() -> None:
    for name in (
        "ModelFileError",
        "ScenarioError",
        "ShapeError",
        "SimulationError",
        "UnknownRobotError",
        "UnreachableError",
    ):
        assert issubclass(getattr(kinsim, name), kinsim.KinsimError), name
    err = kinsim.ModelFileError("robot.toml", "joints[3].limits", "expected lower <= upper")
    assert str(err) == "robot.toml: joints[3].limits: expected lower <= upper"
    assert (err.path, err.field, err.reason) == (
        "robot.toml",
        "joints[3].limits",
        "expected lower <= upper",
    )


def test_design_api_contract() -> None:
    robot = kinsim.load_robot("puma560")
    assert isinstance(robot, kinsim.Robot)
    assert robot.dof == 6
    assert robot.joint_types == "RRRRRR"
    assert robot.limits.shape == (6, 2)
    assert robot.limits.dtype == np.float64
    with pytest.raises(ValueError, match="read-only"):
        robot.limits[0, 0] = 0.0
    q = np.zeros((3, 6))
    assert robot.fk(q).shape == (3, 4, 4)
    assert robot.fk_all(q).shape == (3, 7, 4, 4)
    assert robot.jacobian(q).shape == (3, 6, 6)
    assert callable(robot.ik)
    stanford = kinsim.load_robot("stanford")
    assert stanford.joint_types == "RRPRRR"
    assert stanford.prismatic.tolist() == [False, False, True, False, False, False]
    assert isinstance(stanford.table, kinsim.DHTable)
    assert all(isinstance(r, kinsim.DHRow) for r in stanford.table.rows)


def test_random_q_and_within_limits() -> None:
    robot = kinsim.load_robot("stanford")
    rng = np.random.default_rng(1)
    q = robot.random_q(5000, rng)
    assert q.shape == (5000, 6)
    assert robot.within_limits(q).all()
    np.testing.assert_array_equal(
        robot.random_q(7, np.random.default_rng(2)), robot.random_q(7, np.random.default_rng(2))
    )
    outside = q.copy()
    outside[:, 2] = robot.limits[2, 1] + 1e-3
    assert not robot.within_limits(outside).any()
    assert robot.within_limits(outside, tol=2e-3).all()
    assert robot.within_limits(q.reshape(50, 100, 6)).shape == (50, 100)


# Runs in a fresh interpreter (-B: no bytecode writes by Python itself). numpy is imported
# before the audit hook: it is a dependency and sets an OpenBLAS variable of its own.
_PROBE = textwrap.dedent(
    """
    import json, os, sys
    import numpy
    events = []
    def hook(event, args):
        if event == "open":
            events.append(["open", str(args[0]), str(args[1]), int(args[2] or 0)])
        elif event.split(".")[0] in ("socket", "subprocess", "shutil", "urllib", "http") or (
            event.startswith("os.") and event != "os.listdir"
        ):
            events.append([event, repr(args)[:200]])
        elif event == "os.listdir":
            events.append([event, str(args[0])])
    env_before = dict(os.environ)
    sys.addaudithook(hook)
    import kinsim
    print(json.dumps({
        "events": events,
        "env_changed": dict(os.environ) != env_before,
        "modules": sorted(sys.modules),
    }))
    """
)


def test_import_does_no_work() -> None:
    proc = subprocess.run(
        [sys.executable, "-B", "-c", _PROBE],
        capture_output=True,
        text=True,
        timeout=60,
        check=True,
    )
    report = json.loads(proc.stdout)
    models = str(models_root())
    opened = [e for e in report["events"] if e[0] == "open"]
    others = [e for e in report["events"] if e[0] not in ("open", "os.listdir")]
    assert others == [], "import kinsim did more than read its code"
    # Only Python source and bytecode is read, nothing is written, no model file is touched.
    assert all(e[1].endswith((".py", ".pyc")) for e in opened), [e[1] for e in opened]
    assert all(e[2] in ("r", "rb") for e in opened), opened
    assert not any(e[1].startswith(models) for e in report["events"])
    assert not report["env_changed"]
    heavy = ("mujoco", "dm_control", "rerun", "tqdm", "scipy")
    loaded = [m for m in report["modules"] if m.split(".")[0] in heavy]
    assert loaded == []
    assert "kinsim.ik" not in report["modules"]
    assert "kinsim._mujoco" not in report["modules"]


_HEAVY = ("mujoco", "dm_control", "rerun")
_LOAD_PROBE = textwrap.dedent(
    """
    import json, sys
    from pathlib import Path
    import kinsim
    for path in sorted(Path(sys.argv[1]).glob("*.toml")):
        kinsim.load_scenario(path)
    robot = kinsim.load_robot("puma560")
    robot.ik(robot.fk([0.1, 0.2, 0.3, 0.4, 0.5, 0.6]))
    kinsim.load_linkage("fivebar")
    print(json.dumps(sorted(sys.modules)))
    """
)


@pytest.mark.slow
def test_loading_scenarios_and_solving_ik_import_no_physics_or_recording() -> None:
    scenarios = Path(__file__).resolve().parents[1] / "scenarios"
    proc = subprocess.run(
        [sys.executable, "-c", _LOAD_PROBE, str(scenarios)],
        capture_output=True,
        text=True,
        timeout=120,
        check=True,
    )
    modules = json.loads(proc.stdout)
    assert [m for m in modules if m.split(".")[0] in _HEAVY] == []
    assert "kinsim.physics.harness" not in modules


def test_cli_fk_imports_no_physics_or_recording() -> None:
    probe = (
        "import sys, json, io, contextlib\n"
        "from kinsim.cli import main\n"
        "with contextlib.redirect_stdout(io.StringIO()):\n"
        "    main(['fk', 'puma560', '--q', '0,0,0,0,0,0'])\n"
        "print(json.dumps(sorted(sys.modules)))\n"
    )
    proc = subprocess.run(
        [sys.executable, "-c", probe], capture_output=True, text=True, timeout=120, check=True
    )
    modules = json.loads(proc.stdout)
    assert [m for m in modules if m.split(".")[0] in _HEAVY] == []
