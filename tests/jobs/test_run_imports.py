"""A run that neither records nor keeps a baseline loads no recording layer: Rerun takes
~0.6 s of a process's start (``kinsim run --no-record``, a worker of ``-j`` or of a
sweep). A run that records loads it, and the recording is written."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
SCENARIO = ROOT / "scenarios" / "planar3r_elbow_up.toml"
RUN = """
import sys
from kinsim.cli import main
if __name__ == "__main__":
    code = main(sys.argv[1:])
    print(code, "rerun" in sys.modules)
"""
WORKER = """
import sys
from pathlib import Path
from kinsim.jobs.pool import WorkerPool, warm_worker
if __name__ == "__main__":
    pool = WorkerPool(1, logs=None if sys.argv[1] == "-" else Path(sys.argv[1]))
    try:
        pool.executor.submit(warm_worker).result()
        probe = "'rerun' in __import__('sys').modules"
        print(pool.executor.submit(eval, probe).result(), "rerun" in sys.modules)
    finally:
        pool.stop()
"""


def _last_line(tmp_path: Path, script: str, *args: str) -> str:
    path = tmp_path / "probe.py"
    path.write_text(script)
    env = {**os.environ, "MUJOCO_GL": "egl"}
    done = subprocess.run(
        [sys.executable, str(path), *args],
        capture_output=True,
        text=True,
        env=env,
        cwd=tmp_path,
        timeout=300,
    )
    assert done.returncode == 0, done.stderr[-2000:]
    return done.stdout.strip().splitlines()[-1]


def test_kinsim_run_no_record_loads_no_rerun(tmp_path: Path) -> None:
    assert _last_line(tmp_path, RUN, "run", "--no-record", str(SCENARIO)) == "0 False"


def test_kinsim_run_that_records_loads_it_and_writes(tmp_path: Path) -> None:
    logs = tmp_path / "logs"
    assert _last_line(tmp_path, RUN, "run", "--logs", str(logs), str(SCENARIO)) == "0 True"
    assert (logs / f"{SCENARIO.stem}.rrd").is_file()


@pytest.mark.slow
@pytest.mark.parametrize("records", [False, True])
def test_a_worker_loads_rerun_only_for_a_batch_that_records(tmp_path: Path, records: bool) -> None:
    logs = str(tmp_path / "logs") if records else "-"
    assert _last_line(tmp_path, WORKER, logs) == f"{records} False"
