"""Bring your own IK: ``[ik] solver`` and ``kinsim run --ik`` run a user's function in
physics and grade it like the built-in policies (failures, limits, flips, accuracy, speed)."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest
from circle_scenario import puma_circle

from kinsim.cli import main
from kinsim.errors import ScenarioError
from kinsim.ik.user_solvers.user import UserIK
from kinsim.scenario.load import load_scenario
from kinsim.scenario.plan import plan
from kinsim.scenario.tables import with_solver
from kinsim.scenario.trajectory import sample_times

USER = Path(__file__).resolve().parents[1] / "data" / "user"


def circle(ik: str, robot: str = "puma560") -> str:
    """The PUMA circle's text with ``ik`` as its ``[ik]`` table, on ``robot``."""
    return puma_circle(1.0, 0.02, robot=robot, tables=f"[ik]\n{ik}\n[sim]\ntimestep = 0.004\n")


def scenario(tmp_path: Path, ik: str, robot: str = "puma560", name: str = "byo") -> Path:
    shutil.copy(USER / "mistakes.py", tmp_path / "mistakes.py")
    path = tmp_path / f"{name}.toml"
    path.write_text(circle(ik, robot))
    return path


def run_json(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, dict]:  # type: ignore[type-arg]
    code = main(["run", *argv, "--no-record", "--json"])
    out, err = capsys.readouterr()
    assert err == "", err
    return code, json.loads(out)["results"][0]


@pytest.mark.slow
def test_a_good_solver_runs_and_is_reported(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = scenario(tmp_path, 'solver = "mistakes.py:ik_kinsim"')  # beside the scenario file
    sc = load_scenario(path)
    assert isinstance(sc.mechanism, UserIK)
    assert sc.ik_solver == "mistakes.py:ik_kinsim"
    code, result = run_json(capsys, str(path))
    assert code == 0
    assert result["verdict"] == "pass"
    note = result["notes"][0]
    assert note.startswith("IK by mistakes.py:ik_kinsim: 251 calls, 0 failures, 0 outside")
    assert "0 branch flips" in note
    assert "us median" in note


@pytest.mark.slow
def test_a_solver_nearest_the_reference_plans_what_kinsim_plans(tmp_path: Path) -> None:
    # kinsim's continuous policy follows the closed-form branch nearest the previous
    # command; a solver returning kinsim's solution nearest q_ref must give the same plan.
    builtin = load_scenario(scenario(tmp_path, 'policy = "continuous"', name="own"))
    mine = with_solver(builtin, str(tmp_path / "mistakes.py:ik_kinsim"))
    time = sample_times(builtin.motion.duration, builtin.sim.timestep)
    np.testing.assert_allclose(plan(mine, time).commands, plan(builtin, time).commands, atol=1e-12)


@pytest.mark.slow
@pytest.mark.parametrize(
    ("function", "fragment"),
    [
        ("ik_always_zero", "251 calls, 0 failures"),
        ("ik_wrapped_out", "251 outside the joint limits"),
        ("ik_wrong_length", "returned garbage: returned shape (2,), expected (6,)"),
        ("ik_degrees", "outside the joint limits"),
    ],
)
def test_bad_solvers_fail_the_run_and_say_why(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], function: str, fragment: str
) -> None:
    path = scenario(tmp_path, 'policy = "continuous"')
    code, result = run_json(capsys, str(path), "--ik", str(tmp_path / f"mistakes.py:{function}"))
    assert code == 1
    assert result["verdict"] != "pass"
    assert any(fragment in n for n in result["notes"]), result["notes"]


@pytest.mark.slow
def test_text_output_prints_the_solver_report(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = scenario(tmp_path, 'solver = "mistakes.py:ik_kinsim"')
    assert main(["run", str(path), "--no-record"]) == 0
    out = capsys.readouterr().out
    assert "byo: IK by mistakes.py:ik_kinsim: 251 calls, 0 failures" in out


@pytest.mark.parametrize(
    ("ik", "robot", "field", "fragment"),
    [
        (
            'solver = "mistakes.py:ik_kinsim"\npolicy = "branch"\nbranch = "left/up/noflip"',
            "puma560",
            "ik.solver",
            "use policy = 'continuous'",
        ),
        ('solver = "nowhere.py:ik"', "puma560", "ik.solver", "no such Python file"),
        ('solver = "ik"', "puma560", "ik.solver", "expected module:function"),
        ("solver = 3", "puma560", "ik.solver", "expected a string"),
        ("timeout = 1.0", "puma560", "ik.timeout", "only allowed with ik.solver"),
        (
            'solver = "mistakes.py:ik_kinsim"\ntimeout = 1e9',
            "puma560",
            "ik.timeout",
            "expected a number in",
        ),
    ],
)
def test_solver_fields_are_checked_at_loading(
    tmp_path: Path, ik: str, robot: str, field: str, fragment: str
) -> None:
    with pytest.raises(ScenarioError, match=fragment) as info:
        load_scenario(scenario(tmp_path, ik, robot))
    assert info.value.field == field


@pytest.mark.slow
def test_a_solver_that_does_not_import_costs_no_run(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    good = scenario(tmp_path, 'policy = "continuous"', name="first")
    shutil.copy(USER / "broken_import.py", tmp_path / "broken_import.py")
    bad = tmp_path / "second.toml"
    bad.write_text(circle('solver = "broken_import.py:ik"'))
    logs = tmp_path / "logs"
    assert main(["run", str(good), str(bad), "--logs", str(logs)]) == 2
    out, err = capsys.readouterr()
    assert out == ""
    assert "second.toml: ik.solver: broken_import.py:ik: cannot load the function: " in err
    assert "RuntimeError: this module cannot be imported" in err
    assert not list(logs.glob("*.rrd"))


def test_run_ik_needs_a_serial_robot(capsys: pytest.CaptureFixture[str]) -> None:
    repo = Path(__file__).resolve().parents[2]
    argv = ["run", str(repo / "scenarios" / "fivebar_figure_eight.toml"), "--no-record"]
    assert main([*argv, "--ik", str(USER / "mistakes.py:ik_kinsim")]) == 2
    err = capsys.readouterr().err
    assert "--ik: a user's IK solver needs a serial robot" in err
