"""A first run honest and fast: kinsim ik interpreted where kinsim is the program, the
compile said once and kept out of wall times, and the run's last line a verdict."""

from __future__ import annotations

import io
import json
import os
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

import kinsim
from kinsim.cli.progress import RunProgress
from kinsim.cli.runs import outcome_line
from kinsim.jobs import run as run_job
from kinsim.jobs.preflight import prepare
from kinsim.model import jit
from kinsim.model.transforms import pose_error, pose_from_xyz_rpy
from kinsim.scenario.load import load_scenario
from kinsim.scenario.result import ScenarioResult
from kinsim.scenario.verdict import Verdict

ROOT = Path(__file__).resolve().parents[2]
POSE = (0.35, 0.15, 0.3, 0.3, 1.2, -0.4)

# As the `kinsim` program: run kinsim.__main__, then say how the IK kernels ran.
AS_PROGRAM = """
import runpy, sys
sys.argv = ["kinsim", *sys.argv[1:]]
try:
    runpy.run_module("kinsim", run_name="__main__", alter_sys=True)
except SystemExit as exc:
    code = exc.code
numba = "numba" in sys.modules
from kinsim.ik.closed_form import six_dof
print("KERNEL", type(six_dof.solve_sorted).__name__, code, "numba" if numba else "-")
"""


def _as_program(*argv: str) -> tuple[dict[str, object], str]:
    env = {**os.environ, "MUJOCO_GL": "egl"}
    done = subprocess.run(
        [sys.executable, "-c", AS_PROGRAM, *argv],
        capture_output=True,
        text=True,
        env=env,
        cwd=ROOT,
        timeout=120,
        check=False,
    )
    body, _, tail = done.stdout.rpartition("KERNEL ")
    return json.loads(body), tail.strip()


@pytest.mark.slow
@pytest.mark.parametrize("robot", ["puma560", "stanford", "ur5e", "panda"])
def test_kinsim_ik_as_the_program_interprets_the_kernels_with_the_same_answers(
    robot: str,
) -> None:
    pose = ",".join(map(str, POSE))
    out, kernel = _as_program("ik", robot, "--pose", pose, "--all", "--json")
    assert kernel.split()[:2] == ["Interpreted", "0" if out["reachable"] else "1"]
    # numba never loads: closed forms interpreted, the Panda's seeds in numpy.
    assert kernel.split()[2] == "-"
    # The same solutions as this process's compiled kernels, and each one reaches the
    # target by the numpy FK (an independent check of the interpreted code).
    arm = kinsim.load_robot(robot)
    target = pose_from_xyz_rpy(np.array(POSE[:3]), np.array(POSE[3:]))
    sol = arm.ik(target, q_ref=arm.home_config() if arm.dof > 6 else None)  # as kinsim ik
    rows = out["solutions"]
    assert isinstance(rows, list)
    q = np.array([r["q"] for r in rows]).reshape(-1, arm.dof)
    np.testing.assert_array_equal(q, sol.all_q)
    assert [r["branch"] for r in rows] == list(sol.all_branches)
    if len(q):
        err = pose_error(arm.fk(q), target)
        assert err.position.max() < 1e-9
        assert err.rotation.max() < 1e-9


@pytest.mark.slow
def test_kinsim_ik_of_a_redundant_arm_as_the_program_compiles_nothing(tmp_path: Path) -> None:
    # The Panda's seeds run in numpy (kinsim.ik.numeric.lm_numpy) and the rest of its
    # kernels interpreted: on an empty cache nothing compiles and nothing is written.
    cache = tmp_path / "numba"
    env = {**os.environ, "MUJOCO_GL": "egl", "NUMBA_CACHE_DIR": str(cache)}
    pose = "0.5,0.1,0.4,3.14159,0,0"
    done = subprocess.run(
        [sys.executable, "-m", "kinsim", "ik", "panda", "--pose", pose, "--json", "--list"],
        capture_output=True,
        text=True,
        env=env,
        cwd=ROOT,
        timeout=120,
        check=False,
    )
    assert "Traceback" not in done.stderr
    assert done.returncode == 0, done.stderr
    assert not cache.exists() or not any(cache.rglob("*"))
    rows = json.loads(done.stdout)["solutions"]
    arm = kinsim.load_robot("panda")
    target = pose_from_xyz_rpy(np.array([0.5, 0.1, 0.4]), np.array([3.14159, 0.0, 0.0]))
    sol = arm.ik(target, q_ref=arm.home_config())  # compiled here: the same solutions
    np.testing.assert_array_equal(np.array([r["q"] for r in rows]), sol.q)
    err = pose_error(arm.fk(np.array([r["q"] for r in rows])), target)
    assert len(rows) > 0
    assert err.position.max() < 1e-9
    assert err.rotation.max() < 1e-9


def test_kernels_cache_in_the_user_cache_even_with_numba_imported_first(tmp_path: Path) -> None:
    """numba reads NUMBA_CACHE_DIR when it is imported: a script that imports numba before
    kinsim still caches kinsim's kernels in the user cache folder, not next to the
    sources (read-only in a wheel's site-packages)."""
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_CACHE_DIR"}
    env["XDG_CACHE_HOME"] = str(tmp_path)
    code = (
        "import numba, numpy as np, kinsim\n"
        "from kinsim.model import pose_kernels as k\n"
        "k.pose_errors(np.eye(4)[None], np.eye(4)[None])\n"
        "print(k._errors.stats.cache_path)\n"
    )
    done = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=120
    )
    assert done.returncode == 0, done.stderr
    assert Path(done.stdout.strip()).is_relative_to(tmp_path / "kinsim" / "numba")
    assert any((tmp_path / "kinsim" / "numba").rglob("*.nbi"))


def test_in_process_main_keeps_the_compiled_kernels(capsys: pytest.CaptureFixture[str]) -> None:
    from kinsim.cli import main
    from kinsim.ik.closed_form import six_dof

    assert main(["ik", "puma560", "--pose", ",".join(map(str, POSE))]) in (0, 1)
    capsys.readouterr()
    assert not isinstance(six_dof.solve_sorted, jit.Interpreted)
    assert not jit._interpret


def _result(name: str, verdict: str, expected: str) -> ScenarioResult:
    nan = float("nan")
    figures = Verdict(verdict, expected, (), nan, nan, nan, nan, nan, nan, nan, 0, 0)
    return ScenarioResult(name, "puma560", 10, figures)


def test_the_last_line_says_whether_all_went_as_expected() -> None:
    good = [_result(f"s{i}", "pass", "pass") for i in range(3)]
    assert outcome_line(good, 0, 0.0) == "3 scenarios: all as expected"
    assert outcome_line(good[:1], 0, 0.0) == "1 scenario: all as expected"
    bad = [*good, _result("x", "fail", "pass"), _result("y", "pass", "fail")]
    assert outcome_line(bad, 0, 0.0) == "2 of 5 not as expected: x, y"
    assert outcome_line(good, 2, 0.0) == "3 scenarios: all as expected; 2 baseline differences"
    line = outcome_line(good, 0, 12.34)
    assert line.startswith("3 scenarios: all as expected (")
    assert "12.3 s" in line


def test_a_compile_during_a_run_is_not_in_its_wall_time(monkeypatch: pytest.MonkeyPatch) -> None:
    scenario = load_scenario(ROOT / "scenarios" / "puma_circle.toml")

    def fake_stream_run(sc: object, sim: object, sinks: object, progress: object) -> ScenarioResult:
        jit._start()
        jit._end()  # a compile of (about) no time, then 2.5 s more of compile, faked:
        monkeypatch.setattr(jit, "_total", jit._total + 2.5)
        return replace(_result(scenario.name, "pass", "pass"), wall_time=4.0)

    monkeypatch.setattr(run_job, "stream_run", fake_stream_run)
    res = run_job.run_scenario(scenario, None, keep="none")
    assert res.wall_time == pytest.approx(1.5, abs=0.01)


class Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_the_progress_line_says_compiling_once_and_restarts_its_clock() -> None:
    prepared = prepare([load_scenario(ROOT / "scenarios" / "puma_circle.toml")], None)
    term = Terminal()
    with RunProgress(prepared, stream=term) as bar:
        bar.report("puma_circle", 100, 4001)
        start = bar.bar.start_t
        bar.compile_started(True)
        bar.compile_started(False)
        bar.bar.last_print_t -= 30.0  # the bar's last update was 30 s ago (a compile)
        bar.compile_ended(30.0)
        assert bar.bar.start_t == pytest.approx(start + 30.0, abs=1.0)
    assert term.getvalue().count(jit.NOTICE) == 1
    quiet = io.StringIO()
    with RunProgress(prepared, stream=quiet) as bar:
        bar.compile_started(True)
        bar.compile_ended(1.0)
    assert quiet.getvalue() == ""
