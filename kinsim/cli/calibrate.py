"""``kinsim calibrate``: a robot's table from measured tool poses, a plan of what to
measure, or the proof by simulation. Parsing and printing only."""

from __future__ import annotations

import argparse
import json
import math
import re
from pathlib import Path
from typing import Any

from kinsim.calibration.identify import calibrate
from kinsim.calibration.measurements import csv_text, read_measurements, write_text_atomically
from kinsim.calibration.report import report_lines
from kinsim.calibration.result import Calibration
from kinsim.errors import UsageError
from kinsim.ik.robot import Robot, load_robot
from kinsim.model.fields import probe
from kinsim.model.model_text import model_text

_QUANTITY = re.compile(r"^\s*([-+0-9.eE]+)\s*(mm|m|um|deg|rad)\s*$")
_LENGTHS = {"m": 1.0, "mm": 1e-3, "um": 1e-6}
_ANGLES = {"deg": math.pi / 180.0, "rad": 1.0}


def quantities(text: str, option: str) -> tuple[float | None, float | None]:
    """``0.5mm,0.1deg`` as (length [m], angle [rad]); either may be absent (None).

    Raises:
        UsageError: not a comma-separated list of a length and an angle with units.
    """
    length: float | None = None
    angle: float | None = None
    for part in text.split(","):
        m = _QUANTITY.match(part)
        value = None
        if m:
            try:
                value = float(m.group(1))
            except ValueError:
                value = None
        if m is None or value is None or not math.isfinite(value) or value < 0:
            raise UsageError(
                f"{option}: expected non-negative numbers with units, e.g. 0.5mm,0.1deg "
                f"(mm, m, um, deg, rad), got {text!r}"
            )
        unit = m.group(2)
        if unit in _LENGTHS:
            if length is not None:
                raise UsageError(f"{option}: expected one length, got two in {text!r}")
            length = value * _LENGTHS[unit]
        else:
            if angle is not None:
                raise UsageError(f"{option}: expected one angle, got two in {text!r}")
            angle = value * _ANGLES[unit]
    if (length is not None and length > 1.0) or (angle is not None and angle > 1.0):
        raise UsageError(f"{option}: expected at most 1 m and 1 rad, got {text!r}")
    return length, angle


def _output(path_text: str, option: str) -> Path:
    path = Path(path_text)
    parent = path.parent if str(path.parent) else Path(".")
    if not probe(parent, "is_dir"):
        raise UsageError(f"{option}: {parent} is not a folder")
    if probe(path) and not probe(path, "is_file"):
        raise UsageError(f"{option}: {path} exists and is not a regular file")
    return path


def _write(path: Path, text: str, option: str) -> None:
    try:
        write_text_atomically(path, text)
    except OSError as exc:
        raise UsageError(f"{option}: cannot write {path} ({exc.strerror or exc})") from None


def _model_text(cal: Calibration, source: str) -> str:
    comments = [
        f"{cal.table.name}: {cal.robot} calibrated by kinsim calibrate from {source}",
        f"({cal.measurements} measurements; position residual RMS "
        f"{cal.before.position_rms * 1e3:.4f} mm before, {cal.after.position_rms * 1e3:.4f} "
        "mm after)",
    ]
    return model_text(cal.table, comments=comments)


def _record(args: argparse.Namespace, robot: Robot, cal: Calibration, lines: list[str]) -> None:
    if not args.rrd:
        return
    # Imported here: Rerun loads only when a recording is asked for.
    from kinsim.recording.calibration import write_calibration

    write_calibration(robot, cal, lines, _output(args.rrd, "--rrd"))


def _finish(
    args: argparse.Namespace,
    robot: Robot,
    cal: Calibration,
    source: str,
    lines: list[str],
    extra: dict[str, Any],
) -> int:
    out = _output(args.output, "--output") if args.output else None
    text = _model_text(cal, source)
    _record(args, robot, cal, lines)
    if out is not None:
        _write(out, text, "--output")
        lines.append(f"  wrote {out}")
    else:
        lines.append("  no model written (-o MODEL.toml writes the calibrated table)")
    if args.rrd:
        lines.append(f"  wrote {args.rrd}")
    if args.json:
        doc = {**cal.as_dict(), **extra, "model": None if out is None else str(out)}
        doc["recording"] = args.rrd or None
        print(json.dumps(doc, indent=2))
    else:
        print("\n".join(lines))
    return 0


def _plan(args: argparse.Namespace, robot: Robot) -> int:
    from kinsim.calibration.plan import plan

    if args.measurements or args.simulate:
        raise UsageError("--plan: give no measurements file and no --simulate with it")
    out = _output(args.output, "--output") if args.output else None
    result = plan(robot, args.plan, seed=args.seed, orientation=args.orientation)
    comments = [
        f"kinsim calibrate {robot.name} --plan {args.plan} --seed {args.seed}: joint readings "
        "to take, then add the measured x, y, z" + (", qw, qx, qy, qz" if args.orientation else ""),
        f"observability O1 {result.observability:.6g} m ({result.parameters} identifiable "
        f"parameters; {args.plan} random configurations: {result.random_observability:.6g} m)",
    ]
    text = csv_text(robot, result.q, comments=comments)
    summary = {
        "robot": robot.name,
        "configurations": args.plan,
        "parameters": result.parameters,
        "observability_O1": result.observability,
        "random_observability_O1": result.random_observability,
        "pool": result.pool,
        "clear": result.clear,
        "exchanges": result.exchanges,
        "csv": None if out is None else str(out),
    }
    if out is None:
        if args.json:
            print(json.dumps({**summary, "text": text}, indent=2))
        else:
            print(text, end="")
        return 0
    _write(out, text, "--output")
    if args.json:
        print(json.dumps(summary, indent=2))
    else:
        print(
            f"{robot.name}: {args.plan} configurations to measure, clear of collisions "
            f"({result.clear} of {result.pool} drawn), observability O1 "
            f"{result.observability:.4g} m ({result.random_observability:.4g} for random ones)"
        )
        print(f"  wrote {out}")
    return 0


def _simulate(args: argparse.Namespace, robot: Robot) -> int:
    from kinsim.jobs.calibrate import default_scenario, proof_lines, prove
    from kinsim.scenario.load import load_scenario

    if args.measurements:
        raise UsageError("--simulate: give no measurements file with it")
    length, angle = quantities(args.errors, "--errors")
    noise, rotation_noise = quantities(args.noise, "--noise")
    if noise is None or noise <= 0.0:
        raise UsageError(f"--noise: expected a positive length, e.g. 0.05mm, got {args.noise!r}")
    scenario = None
    if args.scenario != "none":
        if args.scenario:
            path = Path(args.scenario)
            if not path.suffix:
                path = Path("scenarios") / f"{args.scenario}.toml"
            scenario = load_scenario(path)
        else:
            scenario = default_scenario(robot)
    proof = prove(
        robot,
        args.simulate,
        length or 0.0,
        angle or 0.0,
        noise,
        seed=args.seed,
        scenario=scenario,
        name=args.name,
        rotation_noise=rotation_noise,
    )
    cal = proof.calibration
    if args.csv:
        meas = proof.measurements
        comments = [
            f"kinsim calibrate {robot.name} --simulate {args.simulate}: MuJoCo measurements"
        ]
        _write(
            _output(args.csv, "--csv"),
            csv_text(robot, meas.q, meas.position, meas.orientation, comments),
            "--csv",
        )
    lines = report_lines(cal, "simulated") + proof_lines(proof)
    extra = {
        "simulation": {
            "perturbed": [cal.space.names[k] for k in proof.truth.perturbed],
            "noise_mm": noise * 1e3,
            "validation": proof.validation,
            "nominal_error_mm": [v * 1e3 for v in proof.nominal_error],
            "calibrated_error_mm": [v * 1e3 for v in proof.calibrated_error],
            "within_3_sigma": proof.within,
            "compared": proof.compared,
            "scenario": proof.scenario or None,
            "runs": [
                {
                    "table": r.table,
                    "max_task_mm": None if math.isnan(r.max_task) else r.max_task * 1e3,
                    "max_tracking_mm": r.max_tracking * 1e3,
                    "passed": r.passed,
                }
                for r in proof.runs
            ],
        }
    }
    return _finish(args, robot, cal, "a simulation", lines, extra)


def cmd_calibrate(args: argparse.Namespace) -> int:
    """Calibrate from a measurements file, plan measurements, or prove by simulation."""
    robot = load_robot(args.robot)
    if args.plan is not None:
        return _plan(args, robot)
    if args.simulate is not None:
        return _simulate(args, robot)
    if not args.measurements:
        raise UsageError("calibrate: give a measurements file (CSV), --plan N or --simulate N")
    meas = read_measurements(args.measurements, robot)
    cal = calibrate(robot, meas, name=args.name, hayati=not args.no_hayati)
    lines = report_lines(cal, args.measurements)
    return _finish(args, robot, cal, args.measurements, lines, {})
