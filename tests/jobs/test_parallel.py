"""kinsim run on every core: the same tables, verdicts and recordings as a serial run."""

from __future__ import annotations

import io
import json
import multiprocessing as mp
from pathlib import Path

import numpy as np
import pytest
from circle_scenario import puma_circle

from kinsim.cli import main
from kinsim.cli.progress import RunProgress
from kinsim.jobs import parallel
from kinsim.jobs.parallel import (
    AUTO_PARALLEL_STEPS,
    SHORT_RUN_STEPS,
    SHORT_RUNS,
    default_jobs,
    workers,
)
from kinsim.jobs.preflight import prepare
from kinsim.recording.read import read_recording
from kinsim.scenario.load import load_scenario

ROOT = Path(__file__).resolve().parents[2]
NAMES = ("puma_leaves_workspace", "fivebar_figure_eight", "panda_line", "puma_obstacle")
FILES = [str(ROOT / "scenarios" / f"{n}.toml") for n in NAMES]


def run_json(
    capsys: pytest.CaptureFixture[str], *argv: str, files: list[str] = FILES
) -> dict[str, object]:
    """``kinsim run`` of ``files`` as JSON, without its times and paths, and its exit code."""
    code = main(["run", *files, "--json", *argv])
    out = json.loads(capsys.readouterr().out)
    for r in out["results"]:  # type: ignore[attr-defined]
        for key in ("wall_time_s", "record_time_s", "recording"):
            r.pop(key)
    out["code"] = code
    return out


@pytest.mark.slow
def test_parallel_run_equals_serial_run(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    serial = run_json(capsys, "-j", "1", "--logs", str(tmp_path / "a"), "--baseline")
    parallel = run_json(capsys, "-j", "2", "--logs", str(tmp_path / "b"), "--baseline")
    assert serial == parallel
    assert serial["code"] == 0
    assert serial["baseline_differences"] == []
    for name in NAMES:
        a = read_recording(tmp_path / "a" / f"{name}.rrd")
        b = read_recording(tmp_path / "b" / f"{name}.rrd")
        assert a.summary == b.summary
        assert a.series.keys() == b.series.keys()
        for entity in a.series:
            np.testing.assert_array_equal(a[entity].values, b[entity].values, err_msg=entity)


def test_parallel_is_the_default_for_long_batches_and_many_short_runs(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    monkeypatch.setattr(parallel, "cores", lambda: 8)
    assert default_jobs(AUTO_PARALLEL_STEPS - 1, 8) == 1
    assert default_jobs(AUTO_PARALLEL_STEPS, 8) == 4  # one run a pair of cores
    assert default_jobs(AUTO_PARALLEL_STEPS, 3) == 3
    assert default_jobs(10**9, 1) == 1
    monkeypatch.setattr(parallel, "cores", lambda: 2)
    assert default_jobs(10**9, 8) == 1  # a run keeps both busy already
    monkeypatch.setattr(parallel, "cores", lambda: 3)
    assert default_jobs(10**9, 8) == 1
    # Many short runs: one a core, from SHORT_RUNS runs of SHORT_RUN_STEPS steps or fewer.
    monkeypatch.setattr(parallel, "cores", lambda: 2)
    assert default_jobs(74_268, 18) == 2  # the built-in suite
    assert default_jobs(SHORT_RUN_STEPS * SHORT_RUNS, SHORT_RUNS) == 2
    assert default_jobs(SHORT_RUN_STEPS * SHORT_RUNS + 1, SHORT_RUNS) == 1
    assert default_jobs(3 * 1_000, SHORT_RUNS - 1) == 1  # too few to overlap
    assert default_jobs(3 * 20_001, 3) == 1  # three 20 s circles: one process is faster
    assert default_jobs(1_000 * 5_000, 1_000) == 2  # many, however many steps in all
    monkeypatch.setattr(parallel, "cores", lambda: 8)
    assert default_jobs(74_268, 18) == 4  # a process for every SHORT_RUNS runs
    assert default_jobs(5 * 1_000, 5) == 2  # two at least
    assert default_jobs(100 * 1_000, 100) == 8  # one a core at most
    monkeypatch.setattr(parallel, "cores", lambda: 1)
    assert default_jobs(74_268, 18) == 1


class Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_progress_shows_steps_rate_and_simulated_time() -> None:
    prepared = prepare([load_scenario(f) for f in FILES[:2]], None)
    term = Terminal()
    with RunProgress(prepared, stream=term) as bar:
        bar.report(NAMES[0], 1500, 3001)
        bar.bar.refresh()
        shown = term.getvalue()
    assert "kinsim run 0/2" in shown
    assert f"{NAMES[0]} 1.5/3.0 s" in shown
    assert "step" in shown
    quiet = io.StringIO()
    with RunProgress(prepared, stream=quiet) as bar:
        bar.report(NAMES[0], 1500, 3001)
    assert quiet.getvalue() == ""  # not a terminal: silent


def test_a_check_that_fails_after_the_workers_started_stops_them(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    """``-j 2`` starts its workers before the scenarios are checked (their start-up
    overlaps the checks); a check that fails then is one line, exit 2, no recording, and
    no worker left running."""
    good = tmp_path / "good.toml"
    good.write_text(puma_circle(1.0, 0.05, name="good"))
    bad = tmp_path / "bad.toml"
    sim = '[sim]\ntimestep = 0.01\nbandwidth = 2000\nintegrator = "Euler"\n'
    bad.write_text(puma_circle(1.0, 0.05, name="bad", tables=sim))
    logs = tmp_path / "logs"
    code = main(["run", str(good), str(bad), "-j", "2", "--logs", str(logs)])
    err = capsys.readouterr().err
    assert code == 2
    assert err.count("\n") == 1
    assert "bad.toml: sim.bandwidth: the servos would diverge" in err
    assert not logs.exists() or not any(logs.iterdir())
    assert mp.active_children() == []


def test_j_n_is_this_process_and_n_minus_1_workers() -> None:
    """``-j 2`` starts one worker: the parent runs scenarios too (a worker's start-up is
    ~2.5 s of CPU, most of a suite's runs on 2 cores)."""
    assert workers(1, 4) == 0
    assert workers(2, 1) == 0  # one run: here
    assert workers(2, 4) == 1
    assert workers(8, 3) == 2  # no more processes than runs
    assert workers(4, 4, spawn=True) == 0  # a live viewer: one run at a time, here


def test_a_worker_is_given_work_only_once_it_has_started() -> None:
    """A worker still starting (seconds) is handed nothing this process could do itself
    meanwhile; once its ``ready`` future is done it takes its share."""
    from concurrent.futures import Future

    def run(ready: list[Future[None]], start_at: int | None) -> tuple[list[int], list[int]]:
        here, there = [], []

        def do_here(i: int) -> int:
            here.append(i)
            if i == start_at:
                ready[0].set_result(None)  # the worker has started meanwhile
            return i

        def do_there(i: int) -> Future[int]:
            there.append(i)
            done: Future[int] = Future()
            done.set_result(i)
            return done

        out = parallel._share(range(5), 1, do_here, do_there, ready=ready)
        assert sorted(out) == list(range(5))
        assert all(out[i].result() == i for i in range(5))
        return here, there

    assert run([Future()], None) == ([0, 1, 2, 3, 4], [])  # it never started
    assert run([Future()], 1) == ([0, 1], [2, 3, 4])  # started during item 1
    started: Future[None] = Future()
    started.set_result(None)
    assert run([started], None) == ([], [0, 1, 2, 3, 4])  # started before: it took all
    # Without readiness futures, every worker is handed its first item at once.
    assert run([], None) == ([], [0, 1, 2, 3, 4])


def test_the_longest_runs_go_first_by_their_real_cost() -> None:
    """A run of a redundant arm solved at 37 values of its redundant joint costs several
    times its steps (every branch at every value), so it is handed out before runs with
    more steps; one that expects to leave the workspace counts its map only where the map
    must be built."""
    from kinsim.jobs.preflight import BRANCH_COST, MAP_COST_STEPS, Prepared

    scenarios = ROOT / "scenarios"
    red = Prepared(load_scenario(scenarios / "panda_redundant_obstacle.toml"), None)
    line = Prepared(load_scenario(scenarios / "panda_line.toml"), None)
    tour = Prepared(load_scenario(scenarios / "puma_branch_tour.toml"), None)
    assert red.steps == line.steps == 3001
    assert tour.steps == 8001
    assert line.cost == 3001
    assert len(red.scenario.mechanism.branch_labels) == 37 * 8
    assert red.cost == pytest.approx(3001 * (1 + BRANCH_COST * (37 - 1) * 8))
    assert tour.cost == 8001  # eight branches: a step a step
    assert red.cost > 3 * tour.cost > 3 * tour.steps - 1
    assert 10 * tour.steps < MAP_COST_STEPS


@pytest.mark.slow
def test_a_run_that_leaves_the_workspace_counts_its_map_until_it_is_kept(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    from kinsim.jobs.preflight import MAP_COST_STEPS, Prepared
    from kinsim.workspace.build import default_map

    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))  # no map kept yet
    leaves = Prepared(load_scenario(ROOT / "scenarios" / "puma_leaves_workspace.toml"), None)
    assert leaves.cost == leaves.steps + MAP_COST_STEPS
    default_map(leaves.scenario.mechanism)  # built and kept on disk
    assert leaves.cost == leaves.steps
    again = Prepared(load_scenario(ROOT / "scenarios" / "puma_leaves_workspace.toml"), None)
    assert again.scenario.mechanism is not leaves.scenario.mechanism
    assert again.cost == again.steps  # read from disk, not built


def test_a_file_that_fails_to_load_after_the_workers_started_stops_them(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    """With ``-j`` given, the workers start before the files are read (their start-up
    overlaps the loading); a bad file then is still one line, exit 2, no worker left."""
    good = tmp_path / "good.toml"
    good.write_text(puma_circle(1.0, 0.05, name="good"))
    bad = tmp_path / "bad.toml"
    bad.write_text(puma_circle(1.0, 0.05, name="bad").replace('kind = "circle"', 'kind = "spiral"'))
    logs = tmp_path / "logs"
    code = main(["run", str(good), str(bad), "-j", "2", "--logs", str(logs)])
    err = capsys.readouterr().err
    assert code == 2
    assert err.count("\n") == 1
    assert f"{bad}: path.kind" in err, err
    assert not logs.exists() or not any(logs.iterdir())
    assert mp.active_children() == []


def test_a_worker_still_starting_when_the_batch_ends_is_ended_not_waited_for() -> None:
    """A short batch done here before its worker has warmed up (importing MuJoCo, numba
    and the kernels: a second or more) ends that worker at once: the process does not
    wait for a start-up whose worker would get nothing."""
    with parallel.early_pool(2, 4) as pool:
        assert pool is not None
        (started,) = pool.ready
        assert not started.done()  # spawned a moment ago
    assert mp.active_children() == []
    assert started.done()
    assert started.cancelled() or started.exception() is not None  # cut, not finished


def test_without_j_many_files_start_workers_early_and_long_runs_stop_them(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Without ``-j``, 4 files or more are taken for many short runs: their workers start
    before the files are read (as with ``-j``). Runs that prove long (here: more steps a
    run than SHORT_RUN_STEPS, lowered for the test) run in this process alone, the early
    workers stopped, none left; the results are those of ``-j 1``."""
    monkeypatch.setattr(parallel, "cores", lambda: 2)
    started: list[int] = []
    real = parallel.WorkerPool.warm_up

    def warm_up(self: parallel.WorkerPool) -> None:
        started.append(self.jobs)
        real(self)

    monkeypatch.setattr(parallel.WorkerPool, "warm_up", warm_up)
    files = []
    for k in range(SHORT_RUNS):
        path = tmp_path / f"c{k}.toml"
        path.write_text(puma_circle(1.0, 0.05 - 0.005 * k, name=f"c{k}"))
        files.append(str(path))

    serial = run_json(capsys, "--no-record", "-j", "1", files=files)
    assert serial["code"] == 0
    monkeypatch.setattr(parallel, "SHORT_RUN_STEPS", 500)  # each run has 1,001 steps
    assert run_json(capsys, "--no-record", files=files) == serial
    assert started == [1]  # one early worker (this process is the other), then stopped
    assert mp.active_children() == []
    started.clear()
    monkeypatch.setattr(parallel, "SHORT_RUN_STEPS", 10_000)  # short again: kept and used
    assert run_json(capsys, "--no-record", files=files) == serial
    assert started == [1]
    assert mp.active_children() == []
