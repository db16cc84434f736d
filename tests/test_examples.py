"""Every script in examples/ runs as a newcomer runs it (``python examples/NAME.py``, from
another folder) and exits 0 with its key line: the examples the docs point to keep working.

Each script checks its own answer against an independent reference (the lecture's link
matrices, FK of every IK branch, the scenario's expected verdict, a mistake the grade must
name) and exits 1 when it does not hold, so these tests fail when kinsim does.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"

# Measured warm on the 2-core project machine (2026-12-23, load ~1.2, `pytest
# tests/test_examples.py --durations=5`): puma_fk 0.4 s, ik_branches 1.1 s, grade_my_ik
# 2.3 s, scenario_from_python 2.3 s (6.1 s alone from a shell on a busier minute). A cold
# numba cache adds the kernels' compile (tens of seconds; issue 23 measured a cold
# `kinsim ik` at 30 s and a cold run at 35 s), and a loaded machine stretches both: 300 s
# is ~50x the slowest warm figure and ~8x a cold one.
TIMEOUT = 300.0

CASES = [
    pytest.param("puma_fk.py", "PUMA FK matches the lecture", id="puma_fk"),
    pytest.param(
        "ik_branches.py",
        "all eight branches verified by FK",
        id="ik_branches",
        marks=pytest.mark.slow,
    ),
    pytest.param(
        "scenario_from_python.py",
        "verdict: pass (expected pass)",
        id="scenario_from_python",
        marks=pytest.mark.slow,
    ),
    pytest.param(
        "grade_my_ik.py",
        "grade: my_ik passes, the mistake is caught and named",
        id="grade_my_ik",
        marks=pytest.mark.slow,
    ),
]


@pytest.mark.parametrize(("script", "key_line"), CASES)
def test_example_runs_and_says_so(script: str, key_line: str, tmp_path: Path) -> None:
    done = subprocess.run(
        [sys.executable, str(EXAMPLES / script)],
        cwd=tmp_path,  # not the checkout: an example must not depend on the folder it runs in
        capture_output=True,
        text=True,
        timeout=TIMEOUT,
        check=False,
    )
    assert done.returncode == 0, f"{script} exited {done.returncode}:\n{done.stdout}{done.stderr}"
    assert key_line in done.stdout.splitlines(), done.stdout
    assert not list(tmp_path.iterdir()), f"{script} wrote {sorted(tmp_path.iterdir())}"
