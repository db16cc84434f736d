"""The arguments of ``kinsim calibrate`` (light: the parser imports nothing heavy)."""

from __future__ import annotations

import argparse

from kinsim.cli.arg_types import int_in, robot_arg
from kinsim.model.bounds import MAX_SEED

MAX_MEASUREMENTS = 100_000
"""Most configurations ``--plan`` and ``--simulate`` take."""


def add_calibrate(p: argparse.ArgumentParser) -> None:
    """Arguments of ``kinsim calibrate``."""
    robot_arg(p)
    p.add_argument(
        "measurements",
        nargs="?",
        help="CSV: q1..qn,x,y,z[,qw,qx,qy,qz] a row, units in a header comment: "
        '# angle_unit = "deg", length_unit = "mm"',
    )
    p.add_argument(
        "-o",
        "--output",
        help="write the calibrated model .toml here (with --plan: the CSV of joint readings)",
    )
    p.add_argument("--name", help="the calibrated model's name (default: <robot>_calibrated)")
    p.add_argument("--json", action="store_true", help="print JSON")
    p.add_argument("--rrd", help="write a Rerun recording of the residuals and the report")
    p.add_argument(
        "--no-hayati",
        action="store_true",
        help="plain DH for nearly parallel axes (no Hayati beta)",
    )
    p.add_argument(
        "--plan",
        type=int_in(1, MAX_MEASUREMENTS),
        metavar="N",
        help="plan N configurations to measure (within the limits, clear of collisions, "
        "maximising observability) and print or write (-o) them as CSV",
    )
    p.add_argument(
        "--orientation",
        action="store_true",
        help="with --plan: plan for pose measurements (position only by default)",
    )
    p.add_argument(
        "--simulate",
        type=int_in(1, MAX_MEASUREMENTS),
        metavar="N",
        help="prove by simulation: a true robot with random errors measured in MuJoCo at N "
        "planned configurations, calibrated, validated, a scenario re-run with each table",
    )
    p.add_argument(
        "--errors",
        default="0.5mm,0.1deg",
        help="with --simulate: standard deviation of the true robot's length and angle "
        "errors (default 0.5mm,0.1deg)",
    )
    p.add_argument(
        "--noise",
        default="0.05mm",
        help="with --simulate: standard deviation of each measured coordinate (default "
        "0.05mm); with an angle too (0.05mm,0.01deg) the orientation is measured as well",
    )
    p.add_argument(
        "--scenario",
        default="",
        help="with --simulate: the scenario to re-run (name or file; default: the robot's "
        "first built-in one; none: no run)",
    )
    p.add_argument("--csv", help="with --simulate: write the simulated measurements here")
    p.add_argument("--seed", type=int_in(0, MAX_SEED), default=0, help="random seed")
