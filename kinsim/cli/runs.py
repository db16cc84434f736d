"""``kinsim run`` and ``kinsim view``: scenarios run, recorded, compared; recordings shown."""

from __future__ import annotations

import argparse
import json
import math
import subprocess
import sys
from pathlib import Path
from typing import Any

from tqdm import tqdm

from kinsim.errors import UsageError
from kinsim.jobs.run import baseline_differences, run_scenario, update_baseline
from kinsim.recording.read import read_recording
from kinsim.recording.write import viewer_executable
from kinsim.scenario.load import load_scenario, scenario_files
from kinsim.scenario.result import ScenarioResult


def cmd_run(args: argparse.Namespace) -> int:
    """Run scenarios; exit 1 when a verdict is not what its scenario expects."""
    files = [Path(s) for s in args.scenarios] or scenario_files()
    if not files:
        raise UsageError("run: no scenario files given and none found in scenarios/")
    # Validate every file before running any, so a typo in the last one costs no time.
    scenarios = [load_scenario(f) for f in files]
    logs = None if args.no_record else Path(args.logs)
    if logs is not None:
        logs.mkdir(parents=True, exist_ok=True)
    base_dir = Path(args.baselines) if args.baselines else _baseline_dir(files[0])
    results = []
    problems: list[str] = []
    bar = tqdm(scenarios, desc="kinsim run", unit="scenario", disable=None, file=sys.stderr)
    for sc in bar:
        bar.set_postfix_str(sc.name)
        res = run_scenario(sc, logs, spawn=args.spawn)
        results.append(res)
        if args.update_baseline:
            update_baseline(res, base_dir)
        elif args.baseline:
            problems.extend(str(d) for d in baseline_differences(res, base_dir))
    bar.close()
    if args.json:
        out: dict[str, Any] = {"results": [r.as_dict() for r in results]}
        if args.baseline:
            out["baseline_differences"] = problems
        print(json.dumps(out, indent=2))
    else:
        print(summary_table(results))
        for r in results:
            for reason in r.reasons:
                print(f"{r.name}: {reason}")
        for line in problems:
            print(f"baseline: {line}")
        if args.baseline and not problems:
            print(f"baseline: all {len(results)} runs match {base_dir}")
    ok = all(r.ok for r in results) and not problems
    return 0 if ok else 1


def _baseline_dir(first: Path) -> Path:
    return first.resolve().parent / "baselines"


def cmd_view(args: argparse.Namespace) -> int:
    """Open a recording in the Rerun viewer, or print its summary."""
    # Reading first turns a missing or foreign file into one line, before any window opens.
    rec = read_recording(args.recording)
    if args.summary:
        print(
            f"{rec.scenario} ({rec.robot}, kinsim {rec.kinsim_version}"
            f"{', baseline' if rec.baseline else ''}): {args.recording}"
        )
        for key, value in rec.summary.items():
            print(f"  {key:<24} {value}")
        for event in rec.events:
            print(f"  t = {event.time:.6g} s  {event.kind}: {event.text}")
        return 0
    return subprocess.call([viewer_executable(), str(args.recording)])


def summary_table(results: list[ScenarioResult]) -> str:
    """The end-of-run table, one row per scenario."""
    head = (
        f"{'scenario':<24} {'robot':<11} {'steps':>6} {'consist[m]':>10} {'trk max':>8} "
        f"{'trk rms':>8} {'trk max':>8} {'trk rms':>8} {'task':>8} {'IK':>4} "
        f"{'verdict':<12} {'wall':>6}"
    )
    units = (
        f"{'':<24} {'':<11} {'':>6} {'':>10} {'[mm]':>8} {'[mm]':>8} {'[deg]':>8} {'[deg]':>8} "
        f"{'[mm]':>8} {'fail':>4} {'':<12} {'[s]':>6}"
    )
    lines = [head, units]
    for r in results:
        deg = 180.0 / math.pi
        task = "-" if math.isnan(r.max_task) else f"{r.max_task * 1e3:8.3f}"
        verdict = r.verdict if r.ok else f"{r.verdict}(!{r.expected})"
        lines.append(
            f"{r.name:<24} {r.robot:<11} {r.steps:>6} {r.max_consistency:>10.2e} "
            f"{r.max_tracking * 1e3:>8.3f} {r.rms_tracking * 1e3:>8.3f} "
            f"{r.max_tracking_rot * deg:>8.4f} {r.rms_tracking_rot * deg:>8.4f} {task:>8} "
            f"{r.ik_failures:>4} {verdict:<12} {r.wall_time:>6.2f}"
        )
    return "\n".join(lines)
