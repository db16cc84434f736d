"""``kinsim.testing``, the pytest plugin: the README's example test file runs in a fresh
pytest session (pytester) and passes; a wrong function fails with the check that caught
it; the plugin is registered by its entry point and loads no MuJoCo."""

from __future__ import annotations

import importlib
import importlib.metadata
import re
import subprocess
import sys
from pathlib import Path

import pytest
from circle_scenario import puma_circle

pytest_plugins = ["pytester"]


REPO = Path(__file__).resolve().parents[1]
USER = REPO / "tests" / "data" / "user"
README = (REPO / "docs" / "grading.md").read_text()  # the plugin's example

KINEMATICS = (
    (USER / "lecture_fk.py").read_text()
    + '''

def ik(robot, target, q_ref):
    """kinsim's own IK, nearest the reference (a stand-in for the user's)."""
    sol = robot.ik(target, q_ref=q_ref)
    return sol.q[0] if sol.reachable else None
'''
)
SIM = "[sim]\ntimestep = 0.004\n"
CIRCLE = puma_circle(1.0, 0.02, tables=SIM)


@pytest.fixture(autouse=True)
def _loaded_before_pytester() -> None:
    """pytester restores sys.modules after each inner run: a C extension (numpy, MuJoCo)
    first imported inside one would be dropped and cannot be loaded again, so load kinsim's
    heavy layers out here first. The same for numba's registrations of its polynomial
    types, imported on the first load of a cached kernel: imported again in the next inner
    run they raise "duplicate registration" (this file alone failed so; the suite passed)."""
    importlib.import_module("kinsim.jobs.grade")
    importlib.import_module("kinsim.jobs.run")
    from numba.core.registry import cpu_target

    cpu_target.target_context.refresh()


def readme_example() -> str:
    """The README's example test file (the Python block that imports kinsim.testing)."""
    blocks = re.findall(r"```python\n(.*?)```", README, flags=re.S)
    return next(b for b in blocks if "from kinsim.testing import" in b)


@pytest.mark.slow
def test_the_plugin_is_registered_and_its_import_is_light() -> None:
    points = importlib.metadata.entry_points(group="pytest11")
    assert any(p.value == "kinsim.testing" for p in points)
    code = (
        "import sys, kinsim.testing\n"
        "print(sorted(m for m in ('mujoco', 'dm_control', 'rerun', 'kinsim.physics') "
        "if m in sys.modules))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


@pytest.mark.slow
def test_the_readme_example_passes(pytester: pytest.Pytester) -> None:
    pytester.makepyfile(my_kinematics=KINEMATICS, test_my_arm=readme_example())
    (pytester.path / "circle.toml").write_text(CIRCLE)
    result = pytester.runpytest("-p", "no:cacheprovider")
    result.assert_outcomes(passed=4)


def test_a_wrong_fk_fails_with_the_check_that_caught_it(pytester: pytest.Pytester) -> None:
    pytester.makepyfile(
        my_kinematics=KINEMATICS,
        test_wrong="""
from kinsim.testing import assert_fk_matches
from my_kinematics import fk_degrees

def test_degrees(kinsim_robot):
    assert_fk_matches(fk_degrees, kinsim_robot, samples=20)
""",
    )
    result = pytester.runpytest("-p", "no:cacheprovider")
    result.assert_outcomes(failed=1)
    result.stdout.fnmatch_lines(
        [
            "*FAIL  20 random configurations against kinsim FK*",
            "*hint = it reads the joint values as degrees*",
        ]
    )


def test_the_robot_marker_and_ini_option_choose_the_robot(pytester: pytest.Pytester) -> None:
    pytester.makeini("[pytest]\nkinsim_robot = stanford\n")
    pytester.makepyfile(
        """
import pytest

def test_ini(kinsim_robot):
    assert kinsim_robot.name == "stanford"

@pytest.mark.kinsim_robot("ur5e")
def test_marker(kinsim_robot, kinsim_simulation):
    assert kinsim_robot.name == "ur5e"
    assert kinsim_simulation.mechanism is kinsim_robot
"""
    )
    result = pytester.runpytest("-p", "no:cacheprovider")
    result.assert_outcomes(passed=2)


def test_assert_tracks_reports_a_failed_verdict(pytester: pytest.Pytester) -> None:
    (pytester.path / "fast.toml").write_text(puma_circle(0.3, 0.2, tables=SIM))
    pytester.makepyfile(
        """
from kinsim.testing import assert_tracks

def test_fast():
    assert_tracks("fast.toml")
"""
    )
    result = pytester.runpytest("-p", "no:cacheprovider")
    result.assert_outcomes(failed=1)
    result.stdout.fnmatch_lines(["*fast: verdict *, expected pass*"])


HOSTILE = """
import os
import sys

import numpy as np
import pytest

from kinsim.testing import assert_fk_matches, assert_ik_valid


def fk_moves_q(robot, q):
    pose = robot.fk(q)
    q[:] = 0.0
    return pose


def ik_moves_the_target(robot, target, q_ref):
    # Would pass on the grader's own arrays: the target it is checked against is its answer's.
    zero = np.zeros(robot.dof)
    target[:] = robot.fk(zero)
    return zero


def ik_moves_q_ref(robot, target, q_ref):
    sol = robot.ik(target, q_ref=q_ref)
    q_ref += 1.0
    return sol.q[0] if sol.reachable else None


def fk_os_exit(robot, q):
    os._exit(0)


def fk_abort(robot, q):
    os.abort()


def fk_sys_exit(robot, q):
    sys.exit(0)


def ik_system_exit(robot, target, q_ref):
    raise SystemExit(3)


def ik_interrupts(robot, target, q_ref):
    raise KeyboardInterrupt


def ik_swallows_its_exit(robot, target, q_ref):
    try:
        os._exit(0)
    except BaseException:
        pass
    sol = robot.ik(target, q_ref=q_ref)
    return sol.q[0] if sol.reachable else None


@pytest.mark.parametrize("f", [fk_moves_q, fk_os_exit, fk_abort, fk_sys_exit])
def test_fk(f):
    assert_fk_matches(f, samples=10)


@pytest.mark.parametrize(
    "f", [ik_moves_the_target, ik_moves_q_ref, ik_system_exit, ik_interrupts, ik_swallows_its_exit]
)
def test_ik(f):
    assert_ik_valid(f, samples=10)
"""


def test_a_function_that_changes_its_inputs_or_exits_fails_named(
    pytester: pytest.Pytester,
) -> None:
    pytester.makepyfile(test_hostile=HOSTILE)
    result = pytester.runpytest("-p", "no:cacheprovider")
    result.assert_outcomes(failed=9)
    changed = "changed its argument {} in place on {} of {} calls (first: call 1)"
    stopped = "{} on call 1: a checked function must return, not end the process"
    result.stdout.fnmatch_lines_random(
        [
            f"E * fk_moves_q {changed.format('q', '*', '*')}*",
            f"E * ik_moves_the_target {changed.format('target', '*', '*')}*",
            f"E * ik_moves_q_ref {changed.format('q_ref', '*', '*')}*",
            f"E * fk_os_exit {stopped.format('called os._exit(0)')}*",
            f"E * fk_abort {stopped.format('called os.abort()')}*",
            f"E * fk_sys_exit {stopped.format('raised SystemExit(0)')}*",
            f"E * ik_system_exit {stopped.format('raised SystemExit(3)')}*",
            f"E * ik_interrupts {stopped.format('raised KeyboardInterrupt')}*",
            f"E * ik_swallows_its_exit {stopped.format('called os._exit(0)')}*",
        ]
    )


def test_a_guarded_function_gets_copies_and_the_process_keeps_its_exits() -> None:
    import os

    import numpy as np

    from kinsim.testing import assert_fk_matches

    seen: list[np.ndarray] = []

    def fk(robot: object, q: np.ndarray) -> np.ndarray:
        seen.append(q)
        return robot.fk(q)  # type: ignore[attr-defined]

    exit_before = os._exit
    assert_fk_matches(fk, "puma560", samples=10)
    assert os._exit is exit_before
    assert len({id(q) for q in seen}) == len(seen), "every call gets its own copy"
