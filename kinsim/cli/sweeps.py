"""``kinsim sweep``: a sweep file's variants run, tabled, summarised and recorded."""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

from tqdm import tqdm

from kinsim.jobs.sweep import FIGURE_KINDS, FIGURES, SweepRun, run_sweep
from kinsim.jobs.sweep_file import load_sweep


def cmd_sweep(args: argparse.Namespace) -> int:
    """Run a sweep; exit 1 when a variant's verdict is not what its scenario expects."""
    sweep = load_sweep(args.sweep)
    out = Path(args.out) if args.out else Path(args.logs) / "sweeps" / sweep.name
    bar = tqdm(
        desc=f"kinsim sweep {sweep.name}",
        unit="variant",
        disable=None,
        file=sys.stderr,
        leave=False,
    )

    def progress(done: int, total: int) -> None:
        bar.total = total
        bar.n = done
        bar.refresh()

    try:
        run = run_sweep(
            sweep,
            out,
            jobs=args.jobs,
            ray_address=args.ray,
            restart=args.restart,
            progress=progress,
        )
    finally:
        bar.close()
    if args.json:
        print(json.dumps(json.loads((out / "summary.json").read_text()), indent=2))
    else:
        print(summary_text(run))
    return 0 if all(r["ok"] for r in run.rows) else 1


def summary_text(run: SweepRun) -> str:
    """What a sweep did, and the range of each figure over its variants, in the sweep
    file's units (its ``length_unit`` and ``angle_unit``; the table keeps SI)."""
    rows, sweep = run.rows, run.sweep
    verdicts: dict[str, int] = {}
    for r in rows:
        verdicts[r["verdict"]] = verdicts.get(r["verdict"], 0) + 1
    rate = run.ran / run.seconds if run.seconds > 0 else math.nan
    angle, length = sweep.scenario_units
    scenario_fields = [p.field for p in sweep.parameters if not sweep.unit_of(p.field)[0]]
    lines = [
        f"sweep {sweep.name}: {len(rows)} variants of {sweep.scenario_path} "
        f"({run.ran} run now, {run.resumed} resumed; {run.seconds:.1f} s, {rate:.1f} variants/s)",
        "  verdicts: " + ", ".join(f"{k} {v}" for k, v in sorted(verdicts.items())),
    ]
    if scenario_fields:
        lines.append(
            f"  {', '.join(scenario_fields)}: in the scenario file's units "
            f"(length_unit = {length!r}, angle_unit = {angle!r})"
        )
    lines.append(f"  {'figure':<18} {'unit':<4} {'min':>12} {'max':>12}  worst variant")
    for fig in FIGURES:
        vals = [(r[fig], r) for r in rows if math.isfinite(r[fig])]
        if not vals:
            continue
        unit, factor = sweep.unit_of(fig, FIGURE_KINDS[fig])
        lo = min(v for v, _ in vals) / factor
        hi, worst = max(vals, key=lambda x: x[0])
        params = ", ".join(
            f"{p.field} = {sweep.shown(p.field, worst[p.field])}" for p in sweep.parameters
        )
        span = f"{lo:>12.4g} {hi / factor:>12.4g}"
        lines.append(f"  {fig:<18} {unit:<4} {span}  #{worst['variant']} ({params})")
    lines.append(f"  table: {run.out / 'variants.parquet'} (and variants.csv; SI units: m, rad, s)")
    lines.append(f"  recording: {run.out / 'sweep.rrd'}")
    return "\n".join(lines)
