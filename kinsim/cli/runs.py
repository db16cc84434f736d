"""``kinsim run`` and ``kinsim view``: scenarios run, recorded, compared; recordings shown."""

from __future__ import annotations

import argparse
import json
import math
import os
import signal
import socket
import subprocess
import sys
import tempfile
import time
import urllib.parse
from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

from kinsim.errors import UsageError
from kinsim.jobs.models import shared_models
from kinsim.jobs.parallel import default_jobs, early_pool, likely_jobs, prepare_on, run_all
from kinsim.model import jit
from kinsim.model.fields import probe
from kinsim.scenario.load import load_scenario, scenario_files
from kinsim.scenario.tables import with_solver

if TYPE_CHECKING:
    from kinsim.jobs.pool import WorkerPool
    from kinsim.scenario.result import ScenarioResult
    from kinsim.scenario.spec import Scenario

# MuJoCo, dm_control and Rerun (~0.75 s of imports) load where they are first needed:
# after `kinsim run -j N` has started its workers, which load them too meanwhile.


def cmd_run(args: argparse.Namespace) -> int:
    """Run scenarios; exit 1 when a verdict is not what its scenario expects.

    Every file, setting, output path and memory estimate is checked before the first
    physics step (:func:`kinsim.jobs.preflight.prepare`): a bad one costs no run and
    touches no log.
    """
    files = [_scenario_path(s) for s in args.scenarios] or scenario_files()
    if not files:
        raise UsageError("run: no scenario files given and none found in scenarios/")
    logs = None if args.no_record else Path(args.logs)
    # The scenarios here share their model files and compiled models (one per robot).
    with shared_models():
        if args.jobs:
            # The workers start now: their start-up (seconds) overlaps the scenarios'
            # loading and checks (~0.4 s and ~0.6 s of the built-in suite).
            with early_pool(args.jobs, len(files), args.spawn, logs) as pool:
                scenarios = _loaded(files, args.ik)
                return _checked_run(args, files, scenarios, logs, args.jobs, pool)
        # Many files are usually many short runs (the built-in suite): their workers start
        # now, as with -j, and are stopped should the runs prove long.
        guess = likely_jobs(len(files))
        with early_pool(guess, len(files), args.spawn, logs) as early:
            scenarios = _loaded(files, args.ik)
            steps = sum(round(sc.motion.duration / sc.sim.timestep) + 1 for sc in scenarios)
            jobs = default_jobs(steps, len(scenarios))
            if jobs == guess:
                return _checked_run(args, files, scenarios, logs, jobs, early)
            if early is not None:
                early.stop()
        # Where the runs ask for other workers, they start now: overlapping the checks.
        with early_pool(jobs, len(scenarios), args.spawn, logs) as pool:
            return _checked_run(args, files, scenarios, logs, jobs, pool)


def _loaded(files: list[Path], ik: str | None) -> list[Scenario]:
    """The scenarios of ``files``, each given the user's IK function ``ik`` (``--ik``)."""
    scenarios = [load_scenario(f) for f in files]
    return scenarios if ik is None else [with_solver(sc, ik) for sc in scenarios]


def _checked_run(
    args: argparse.Namespace,
    files: list[Path],
    scenarios: list[Scenario],
    logs: Path | None,
    jobs: int,
    pool: WorkerPool | None,
) -> int:
    from kinsim.cli.progress import RunProgress
    from kinsim.jobs.preflight import prepare
    from kinsim.jobs.run import baseline_differences, update_baseline

    prepared = (
        prepare(scenarios, logs) if pool is None else prepare_on(pool, scenarios, logs, args.ik)
    )
    if args.ik is not None:
        for sc in scenarios:
            if sc.motion.kind == "joint":  # it would run, the solver never called
                raise UsageError(
                    f"{sc.path}: --ik: a joint-space path (path.kind = 'joint') solves no IK; "
                    "run it without --ik"
                )
    if logs is not None:  # the recording layer (Rerun) loads only for a run that records
        from kinsim.recording.files import sweep_stale

        sweep_stale(logs)
    base_dir = Path(args.baselines) if args.baselines else _baseline_dir(files[0])
    keep = "baseline" if args.baseline or args.update_baseline else "none"
    viewer = False
    if args.spawn:
        from kinsim.recording.stream import viewer_on_port

        viewer = viewer_on_port(args.viewer_port)  # a program not a viewer: refused
    if args.spawn and logs is not None and not has_display() and not viewer:
        raise UsageError(
            "run --spawn: no display to open the Rerun viewer on (DISPLAY and WAYLAND_DISPLAY "
            f"are unset) and no viewer listening on port {args.viewer_port}; run without "
            "--spawn and look with `kinsim view logs/<scenario>.rrd --web`"
        )
    problems: list[str] = []
    with RunProgress(prepared) as bar:

        def finished(res: ScenarioResult) -> None:
            bar.finished(res)
            if args.update_baseline and res.data is not None:
                update_baseline(res, base_dir)
            elif args.baseline:
                problems.extend(str(d) for d in baseline_differences(res, base_dir))

        # A first run compiles kernels: said once on the progress line, out of its ETA.
        jit.notify(bar.compile_started, bar.compile_ended)
        try:
            results = run_all(
                prepared,
                logs,
                jobs=jobs,
                keep=keep,
                spawn=args.spawn,
                viewer_port=args.viewer_port,
                workspace=args.workspace,
                ik=args.ik,
                report=bar.report,
                done=finished,
                pool=pool,
            )
        finally:
            jit.notify()
    if args.json:
        out: dict[str, Any] = {"results": [r.as_dict() for r in results]}
        if args.baseline:
            out["baseline_differences"] = problems
        print(json.dumps(out, indent=2))
    else:
        print(summary_table(results))
        for r in results:
            for line in (*r.notes, *r.reasons, *r.workspace):
                print(f"{r.name}: {line}")
        for line in problems:
            print(f"baseline: {line}")
        if args.baseline and not problems:
            print(f"baseline: all {len(results)} runs match {base_dir}")
        print(outcome_line(results, len(problems), jit.seconds()))
    ok = all(r.ok for r in results) and not problems
    return 0 if ok else 1


def outcome_line(results: list[ScenarioResult], differences: int, compile_s: float) -> str:
    """The last line of ``kinsim run``: whether every run went as its scenario expects
    (and matched its baseline), and the kernels' compile time where this process had one
    (it is in no run's wall time)."""
    n = len(results)
    off = [r.name for r in results if not r.ok]
    noun = "scenario" if n == 1 else "scenarios"
    line = (
        f"{n} {noun}: all as expected"
        if not off
        else (f"{len(off)} of {n} not as expected: {', '.join(off)}")
    )
    if differences:
        line += f"; {differences} baseline difference{'s' if differences != 1 else ''}"
    if compile_s >= 0.05:
        line += f" (kinsim's kernels compiled first: {compile_s:.1f} s, not in the wall times)"
    return line


def _scenario_path(text: str) -> Path:
    """A scenario file given on the command line: a path, or a built-in scenario's name."""
    path = Path(text)
    if path.suffix != ".toml" and not probe(path):
        builtin = {f.stem: f for f in scenario_files()}
        if text in builtin:
            return builtin[text]
        raise UsageError(
            f"{text}: expected a scenario .toml file or a built-in scenario's name "
            f"({', '.join(sorted(builtin))})"
        )
    return path


def _baseline_dir(first: Path) -> Path:
    return first.resolve().parent / "baselines"


def cmd_view(args: argparse.Namespace) -> int:
    """Open a recording in the Rerun viewer, serve it to a browser (``--web``), or print
    its summary in the run table's units (``--summary``)."""
    from kinsim.recording.layout import summary_figures
    from kinsim.recording.read import read_recording, recording_kind
    from kinsim.recording.write import viewer_executable

    # Reading first turns a missing or foreign file into one line, before any window opens.
    kind, meta = recording_kind(args.recording)
    if kind != "run" and args.summary:  # a workspace map or a sweep: kinsim's too
        print(f"kinsim {kind} recording: {args.recording}")
        items = meta.items() if isinstance(meta, dict) else [("meta", meta)]
        for name, value in items:
            print(f"  {name:<28} {json.dumps(value, default=str)[:200]}")
        return 0
    rec = read_recording(args.recording) if kind == "run" else None
    if args.summary and rec is not None:
        print(
            f"{rec.scenario} ({rec.robot}, kinsim {rec.kinsim_version}"
            f"{', baseline' if rec.baseline else ''}): {args.recording}"
        )
        for name, text in summary_figures(rec.summary):
            print(f"  {name:<28} {text}")
        for event in rec.events:
            print(f"  t = {event.time:.6g} s  {event.kind}: {event.text}")
        return 0
    if args.web:
        return _serve_web(Path(args.recording), args.web_port, args.grpc_port)
    if not has_display():
        raise UsageError(
            "view: no display to open the Rerun viewer on (DISPLAY and WAYLAND_DISPLAY are "
            f"unset); serve it to a browser with `kinsim view {args.recording} --web`"
        )
    return subprocess.call([viewer_executable(), str(args.recording)])


def has_display(env: Mapping[str, str] | None = None) -> bool:
    """Whether a native window can open: on Linux (and other X11/Wayland systems) only
    with ``DISPLAY`` or ``WAYLAND_DISPLAY`` set; macOS and Windows always have one."""
    env = os.environ if env is None else env
    if sys.platform in ("darwin", "win32"):
        return True
    return bool(env.get("DISPLAY") or env.get("WAYLAND_DISPLAY"))


_READY_S = 30.0  # [s] the most a starting web viewer may take to answer


def _serve_web(recording: Path, web_port: int, grpc_port: int) -> int:
    """Serve ``recording`` in Rerun's web viewer on 127.0.0.1 until Ctrl-C.

    The address printed asks for the WebGL renderer (``&renderer=webgl``): the default
    WebGPU one crashes on software rendering (headless Chromium, machines without a GPU),
    and WebGL works in every browser. The viewer runs in a process group of its own, ended
    whole on the way out (a ``rerun`` Python wrapper would leave its ``rerun_cli`` child).
    """
    from kinsim.recording.screenshot import end_group
    from kinsim.recording.write import viewer_executable

    for name, port in (("--web-port", web_port), ("--grpc-port", grpc_port)):
        if not 0 < port < 65536:
            raise UsageError(f"view {name}: expected a port number 1..65535, got {port}")
        # Something else answering there would pass for the viewer starting.
        if _listening(port):
            raise UsageError(f"view {name}: port {port} is in use; choose a free one")
    cmd = [
        viewer_executable(),
        str(recording),
        "--serve-web",
        "--bind",
        "127.0.0.1",
        "--web-viewer-port",
        str(web_port),
        "--port",
        str(grpc_port),
    ]
    with tempfile.TemporaryFile() as log:
        proc = subprocess.Popen(
            cmd, stdout=log, stderr=log, stdin=subprocess.DEVNULL, start_new_session=True
        )
        try:
            deadline = time.monotonic() + _READY_S
            while not _listening(web_port):
                if proc.poll() is not None or time.monotonic() > deadline:
                    log.seek(0)
                    lines = log.read().decode(errors="replace").strip().splitlines()
                    why = lines[-1] if lines else f"exit status {proc.returncode}"
                    raise UsageError(
                        f"view --web: the Rerun web viewer did not start on port {web_port} "
                        f"({why}); choose free ports with --web-port and --grpc-port"
                    )
                time.sleep(0.1)
            proxy = urllib.parse.quote(f"rerun+http://127.0.0.1:{grpc_port}/proxy", safe="")
            print(
                f"serving {recording} in Rerun's web viewer at "
                f"http://127.0.0.1:{web_port}/?url={proxy}&renderer=webgl (Ctrl-C to stop)",
                flush=True,
            )
            return 0 if proc.wait() in (0, -signal.SIGTERM) else 1
        except KeyboardInterrupt:
            return 0
        finally:
            end_group(proc)


def _listening(port: int) -> bool:
    try:
        with socket.create_connection(("127.0.0.1", port), timeout=0.5):
            return True
    except OSError:
        return False


def summary_table(results: list[ScenarioResult]) -> str:
    """The end-of-run table, one row per scenario: its figures, what the scenario expected
    and what happened ("-" where a figure was not measured)."""
    head = (
        f"{'scenario':<24} {'robot':<11} {'steps':>6} {'consist[m]':>10} {'trk max':>8} "
        f"{'trk rms':>8} {'trk max':>8} {'trk rms':>8} {'task':>8} {'IK':>4} "
        f"{'clear':>7} {'torque':>6} {'expected':<11} {'verdict':<11} {'wall':>6}"
    )
    units = (
        f"{'':<24} {'':<11} {'':>6} {'':>10} {'[mm]':>8} {'[mm]':>8} {'[deg]':>8} {'[deg]':>8} "
        f"{'[mm]':>8} {'fail':>4} {'[mm]':>7} {'[max]':>6} {'':<11} {'':<11} {'[s]':>6}"
    )
    lines = [head, units]
    mm, deg = 1e3, 180.0 / math.pi

    def num(value: float, scale: float, width: int, spec: str) -> str:
        return f"{'-':>{width}}" if math.isnan(value) else f"{value * scale:>{width}{spec}}"

    for r in results:
        verdict = r.verdict if r.ok else f"{r.verdict} (!)"
        lines.append(
            f"{r.name:<24} {r.robot:<11} {r.steps:>6} {num(r.max_consistency, 1.0, 10, '.2e')} "
            f"{num(r.max_tracking, mm, 8, '.3f')} {num(r.rms_tracking, mm, 8, '.3f')} "
            f"{num(r.max_tracking_rot, deg, 8, '.4f')} {num(r.rms_tracking_rot, deg, 8, '.4f')} "
            f"{num(r.max_task, mm, 8, '.3f')} {r.ik_failures:>4} "
            f"{num(_figure(r, 'min_clearance'), mm, 7, '.1f')} "
            f"{num(_figure(r, 'max_torque_ratio'), 1.0, 6, '.2f')} {r.expected:<11} "
            f"{verdict:<11} {r.wall_time:>6.2f}"
        )
    return "\n".join(lines)


def _figure(result: ScenarioResult, key: str) -> float:
    """A world or motor figure of a run, NaN where it was not judged (printed ``-``)."""
    value = result.physical.get(key, math.nan)
    return float(value) if isinstance(value, float | int) else math.nan
