"""The ``kinsim`` argument parser: every sub-command's arguments, and nothing heavy.

One grammar in one module (about 560 lines, past the ~500 guide on purpose): the
argument types every sub-command shares (bounded numbers, the robot), each sub-command's
arguments and the parser that holds them, so that the wording of ``--help`` and of a
mistake is the same everywhere and no part of the grammar imports another.

Handlers live in :mod:`kinsim.cli.kinematics`, :mod:`kinsim.cli.models`,
:mod:`kinsim.cli.runs` and :mod:`kinsim.cli.workspace`; :func:`kinsim.cli.main` imports only
the one a command needs, so that ``kinsim fk`` loads no MuJoCo, dm_control or Rerun.
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable, Sequence
from typing import NoReturn

from kinsim.model.bounds import (
    MAX_CHECK_SAMPLES,
    MAX_GRADE_SAMPLES,
    MAX_JOBS,
    MAX_ORIENTATIONS,
    MAX_SEED,
    MAX_WORKSPACE_SAMPLES,
    MIN_CERTIFICATE_SAMPLES,
    USER_CALL_TIMEOUT,
)
from kinsim.version import __version__


class Parser(argparse.ArgumentParser):
    """An argument parser whose mistakes are one line: ``kinsim fk: error: ...``, exit 2."""

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{self.prog}: error: {' '.join(message.split())}\n")


# Argument types shared by the sub-commands


def int_in(lo: int, hi: int) -> Callable[[str], int]:
    """An argparse type: an integer in ``[lo, hi]``."""

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}") from None
        if not lo <= value <= hi:
            raise argparse.ArgumentTypeError(f"expected an integer in [{lo}, {hi}], got {text!r}")
        return value

    return parse


def float_in(lo: float, hi: float, *, open_low: bool = False) -> Callable[[str], float]:
    """An argparse type: a finite number in ``[lo, hi]`` (``(lo, hi]`` with ``open_low``)."""

    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
        low_ok = value > lo if open_low else value >= lo
        if not (math.isfinite(value) and low_ok and value <= hi):
            bracket = "(" if open_low else "["
            raise argparse.ArgumentTypeError(
                f"expected a number in {bracket}{lo:g}, {hi:g}], got {text!r}"
            )
        return value

    return parse


def robot_arg(p: argparse.ArgumentParser) -> None:
    """The positional ROBOT argument."""
    p.add_argument(
        "robot",
        help="a model name (built-in, ./models/NAME/ or $KINSIM_MODELS; see `kinsim list`) "
        "or a model .toml path",
    )


# Each sub-command's arguments


def add_list(p: argparse.ArgumentParser) -> None:
    p.add_argument("--json", action="store_true", help="print JSON")


def add_fk(p: argparse.ArgumentParser) -> None:
    robot_arg(p)
    p.add_argument("--q", required=True, help="joint values, comma separated, base to tip")
    p.add_argument(
        "--deg", action="store_true", help="revolute values (and printed angles) in degrees"
    )
    p.add_argument("--all-frames", action="store_true", help="print every DH frame 0..n too")
    p.add_argument("--json", action="store_true", help="print JSON")


def add_ik(p: argparse.ArgumentParser) -> None:
    robot_arg(p)
    target = p.add_mutually_exclusive_group(required=True)
    target.add_argument(
        "--pose",
        help="target x,y,z,roll,pitch,yaw: metres, fixed-axis X-Y-Z angles (rad; deg with --deg)",
    )
    target.add_argument(
        "--matrix", help="target world_T_tool as 16 comma-separated numbers, row-major"
    )
    p.add_argument(
        "--q-ref",
        help="reference joint values: solutions nearest to it come first (a redundant arm: "
        "the one nearest to it is shown; default home)",
    )
    p.add_argument(
        "--deg", action="store_true", help="angles in degrees (pose, --q-ref, printed joints)"
    )
    p.add_argument("--all", action="store_true", help="also list solutions outside the limits")
    p.add_argument(
        "--list",
        action="store_true",
        help="a redundant arm (more than 6 joints): list every solution found, not only the "
        "one nearest --q-ref (default: home)",
    )
    p.add_argument("--json", action="store_true", help="print JSON")


def add_build(p: argparse.ArgumentParser) -> None:
    """Arguments of ``kinsim build``."""
    p.add_argument(
        "robots", nargs="*", metavar="ROBOT", help="built-in robots or linkages (default: all)"
    )
    p.add_argument(
        "--check",
        action="store_true",
        help="write nothing; fail (exit 1) naming every committed file that differs",
    )


def add_check(p: argparse.ArgumentParser) -> None:
    """Arguments of ``kinsim check``."""
    robot_arg(p)
    p.add_argument(
        "--samples",
        type=int_in(1, MAX_CHECK_SAMPLES),
        default=None,
        help="random configurations (default 10000; 64 settled runs for a linkage)",
    )
    p.add_argument("--seed", type=int_in(0, MAX_SEED), default=0, help="random seed")
    p.add_argument("--json", action="store_true", help="print JSON")


def add_run(p: argparse.ArgumentParser) -> None:
    """Arguments of ``kinsim run``."""
    p.add_argument(
        "scenarios",
        nargs="*",
        help="scenario .toml files or built-in scenario names, e.g. puma_circle "
        "(default: every file in scenarios/)",
    )
    p.add_argument("--json", action="store_true", help="print the results as JSON")
    p.add_argument("--logs", default="logs", help="folder for the .rrd recordings (default: logs)")
    p.add_argument("--no-record", action="store_true", help="write no recording")
    p.add_argument(
        "--spawn",
        action="store_true",
        help="stream each run to a live Rerun viewer while it runs (one listening on "
        "--viewer-port is used, else one is started)",
    )
    p.add_argument(
        "--viewer-port",
        type=int_in(1, 65535),
        default=9876,
        help="port of the live viewer of --spawn (default: 9876, Rerun's)",
    )
    p.add_argument(
        "--workspace",
        action="store_true",
        help="overlay the workspace cross-section through each path in its recording",
    )
    which = p.add_mutually_exclusive_group()
    which.add_argument(
        "--baseline",
        action="store_true",
        help="compare every run with its committed baseline (scenarios/baselines/<name>.rrd)",
    )
    which.add_argument(
        "--update-baseline", action="store_true", help="rewrite the committed baselines"
    )
    p.add_argument(
        "--baselines", default=None, help="baseline folder (default: scenarios/baselines)"
    )
    p.add_argument(
        "--ik",
        metavar="MODULE:FUNCTION",
        help="solve every path with your own IK function ik(robot, target, q_ref) -> q or "
        "None (module:function or path/to/file.py:function)",
    )
    jobs_arg(
        p,
        "scenarios run at once, one process each (default: for 4 runs or more of 10,000 "
        "steps or fewer on average, one a core, at most one for every 4 runs and two at "
        "least; else one a pair of cores from 400,000 steps; else one)",
    )


def jobs_arg(p: argparse.ArgumentParser, what: str) -> None:
    """The ``-j/--jobs N`` option."""
    p.add_argument("-j", "--jobs", type=int_in(1, MAX_JOBS), default=None, metavar="N", help=what)


def add_sweep(p: argparse.ArgumentParser) -> None:
    """Arguments of ``kinsim sweep``."""
    p.add_argument("sweep", help="a sweep .toml file (a base scenario and its parameters)")
    p.add_argument(
        "--logs", default="logs", help="results go to LOGS/sweeps/<name> (default: logs)"
    )
    p.add_argument(
        "--out", default=None, help="folder of the results (default: LOGS/sweeps/<name>)"
    )
    jobs_arg(p, "local worker processes (default: one per core)")
    p.add_argument(
        "--ray",
        nargs="?",
        const="",
        default=None,
        metavar="ADDRESS",
        help="run on Ray: a local instance, or the cluster at ADDRESS (pip install 'kinsim[ray]')",
    )
    p.add_argument(
        "--restart", action="store_true", help="discard the results already in the folder"
    )
    p.add_argument("--json", action="store_true", help="print the summary as JSON")


def add_workspace(p: argparse.ArgumentParser) -> None:
    """Arguments of ``kinsim workspace``."""
    robot_arg(p)
    p.add_argument(
        "--samples",
        type=int_in(1, MAX_WORKSPACE_SAMPLES),
        default=None,
        help="joint-space samples (default 4000000); for a linkage, IK evaluations: voxel "
        "centres times body angles (default 250000)",
    )
    p.add_argument("--seed", type=int_in(0, MAX_SEED), default=0, help="random seed")
    p.add_argument(
        "--voxel",
        default=None,
        help="voxel edge [m] (default: about 20 samples per voxel of the box)",
    )
    p.add_argument(
        "--plane",
        default=None,
        help="cross-section: x=V, y=V or z=V [m], or px,py,pz,nx,ny,nz (a point and a normal); "
        "default: a planar map's plane, else y through the base",
    )
    which = p.add_mutually_exclusive_group()
    which.add_argument(
        "--orientation",
        default=None,
        help="also map the voxels reachable with this tool orientation: roll,pitch,yaw "
        "(rad; deg with --deg); a quadruped's body angle",
    )
    which.add_argument(
        "--orientations",
        type=int_in(1, MAX_ORIENTATIONS),
        default=None,
        help="also map the dexterous workspace: reachable with every one of N orientations",
    )
    p.add_argument("--deg", action="store_true", help="--orientation in degrees")
    p.add_argument(
        "--color",
        choices=("branches", "manipulability", "orientations"),
        default=None,
        help="what the pictures are coloured by (default: orientations if asked for, else "
        "branches where counted, else manipulability)",
    )
    p.add_argument("--png", default=None, help="write the cross-section to this PNG file")
    p.add_argument("--rrd", default=None, help="write the map to this Rerun recording")
    p.add_argument("--json", action="store_true", help="print the summary as JSON")


def add_view(p: argparse.ArgumentParser) -> None:
    """Arguments of ``kinsim view``."""
    p.add_argument("recording", help="a Rerun recording, e.g. logs/<scenario>.rrd")
    p.add_argument(
        "--summary",
        action="store_true",
        help="print the recorded summary (in mm and deg, as the run table) instead of viewing",
    )
    p.add_argument(
        "--web",
        action="store_true",
        help="serve Rerun's web viewer for the recording (no display needed) and print its "
        "address; Ctrl-C stops it",
    )
    p.add_argument("--web-port", type=int, default=9090, help="HTTP port of --web (default: 9090)")
    p.add_argument(
        "--grpc-port",
        type=int,
        default=9877,
        help="port the --web viewer reads the recording from (default: 9877)",
    )


# (name, help, add-arguments function, handler module, handler function)
def add_import(p: argparse.ArgumentParser) -> None:
    """Arguments of ``kinsim import``."""
    p.add_argument("file", help="a URDF (.urdf) or MJCF (.xml) file")
    p.add_argument("--base", help="base link or body (default: the world, the file's root)")
    p.add_argument(
        "--tip",
        help="tip link, body or site (default: the end of the chain of joints; required "
        "where the tree branches)",
    )
    p.add_argument(
        "--convention",
        choices=["modified", "standard"],
        default="modified",
        help="DH convention of the table (default: modified)",
    )
    p.add_argument("--name", help="model name (default: the file's robot or model name)")
    p.add_argument(
        "--models",
        help="folder of models to write <name>/ into (default: ./models of the current "
        "folder, where a name finds it)",
    )
    p.add_argument("--force", action="store_true", help="replace a model of the same name")
    _certificate_args(p)


def _certificate_args(p: argparse.ArgumentParser) -> None:
    """``--samples``, ``--seed`` and ``--json`` of a command that proves a table."""
    p.add_argument(
        "--samples",
        type=int_in(MIN_CERTIFICATE_SAMPLES, MAX_CHECK_SAMPLES),
        default=MIN_CERTIFICATE_SAMPLES,
        help=f"random configurations of the certificate (default {MIN_CERTIFICATE_SAMPLES})",
    )
    p.add_argument("--seed", type=int_in(0, MAX_SEED), default=0, help="random seed")
    p.add_argument("--json", action="store_true", help="print JSON")


def add_export(p: argparse.ArgumentParser) -> None:
    """Arguments of ``kinsim export``."""
    robot_arg(p)
    p.add_argument("--urdf", action="store_true", help="write a URDF (the one format)")
    p.add_argument(
        "--output",
        "-o",
        help="file or folder to write (default: ./<robot>.urdf; a trailing / means a folder)",
    )
    p.add_argument(
        "--force", action="store_true", help="replace an existing file that is not a URDF"
    )
    _certificate_args(p)


def add_grade(p: argparse.ArgumentParser) -> None:
    """Arguments of ``kinsim grade``."""
    p.add_argument("kind", choices=["fk", "ik"], help="what the function computes")
    p.add_argument(
        "function",
        metavar="MODULE:FUNCTION",
        help="fk(robot, q) -> 4x4, or ik(robot, target, q_ref) -> q or None "
        "(module:function or path/to/file.py:function)",
    )
    p.add_argument(
        "--robot",
        required=True,
        help="a model name (built-in, ./models/NAME/ or $KINSIM_MODELS) or a model .toml path",
    )
    p.add_argument(
        "--samples",
        type=int_in(1, MAX_GRADE_SAMPLES),
        default=1000,
        help="random configurations or targets (default 1000), besides the hard cases",
    )
    p.add_argument("--seed", type=int_in(0, MAX_SEED), default=0, help="random seed")
    p.add_argument(
        "--tol",
        type=float_in(0.0, 1.0, open_low=True),
        default=None,
        help="accuracy in m and rad (default 1e-9 for fk, 1e-6 for ik)",
    )
    p.add_argument(
        "--min-solved",
        type=float_in(0.0, 1.0),
        default=None,
        help="share of reachable targets an IK function must solve (default 0.99)",
    )
    lo, hi = USER_CALL_TIMEOUT
    p.add_argument(
        "--timeout",
        type=float_in(lo, hi),
        default=2.0,
        help="time limit of one call [s] (default 2)",
    )
    p.add_argument("--json", action="store_true", help="print JSON")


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


COMMANDS: list[tuple[str, str, Callable[[argparse.ArgumentParser], None], str, str]] = [
    ("list", "list the built-in robots", add_list, "kinematics", "cmd_list"),
    ("fk", "forward kinematics of one configuration", add_fk, "kinematics", "cmd_fk"),
    ("ik", "inverse kinematics: every solution of a target pose", add_ik, "kinematics", "cmd_ik"),
    ("build", "regenerate the MuJoCo models (or --check them)", add_build, "models", "cmd_build"),
    ("check", "compare analytic kinematics with MuJoCo", add_check, "models", "cmd_check"),
    ("run", "run scenarios: IK, MuJoCo, comparison, Rerun recording", add_run, "runs", "cmd_run"),
    (
        "sweep",
        "run every variant of a sweep file (grid or random)",
        add_sweep,
        "sweeps",
        "cmd_sweep",
    ),
    ("view", "open a recording in the Rerun viewer", add_view, "runs", "cmd_view"),
    (
        "import",
        "a URDF or MJCF serial chain as a kinsim model, proven by MuJoCo",
        add_import,
        "describe",
        "cmd_import",
    ),
    ("export", "a kinsim model as a URDF, proven by MuJoCo", add_export, "describe", "cmd_export"),
    (
        "grade",
        "grade your own FK or IK function against kinsim's FK and MuJoCo",
        add_grade,
        "grade",
        "cmd_grade",
    ),
    (
        "workspace",
        "map where a robot reaches: volume, reach, IK branches, dexterity",
        add_workspace,
        "workspace",
        "cmd_workspace",
    ),
    (
        "calibrate",
        "identify a robot's table from measured tool poses; plan or simulate measurements",
        add_calibrate,
        "calibrate",
        "cmd_calibrate",
    ),
]


def build_parser() -> argparse.ArgumentParser:
    """The argument parser with every sub-command."""
    parser = Parser(prog="kinsim", description="Simulation-validated kinematics testbed.")
    parser.add_argument("--version", action="version", version=f"kinsim {__version__}")
    sub = parser.add_subparsers(
        dest="command", required=True, metavar="COMMAND", parser_class=Parser
    )
    for name, help_text, add, module, handler in COMMANDS:
        p = sub.add_parser(name, help=help_text, description=help_text)
        add(p)
        p.set_defaults(module=module, handler=handler)
    return parser


def _value_options(parser: argparse.ArgumentParser) -> set[str]:
    """Option strings, in the parser and its sub-commands, that take exactly one value."""
    found: set[str] = set()
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for sub in action.choices.values():
                found |= _value_options(sub)
        elif action.option_strings and action.nargs is None:
            found.update(action.option_strings)
    return found


def attach_negative_values(parser: argparse.ArgumentParser, argv: Sequence[str]) -> list[str]:
    """Rewrite ``--q -10,20,...`` as ``--q=-10,20,...``.

    argparse reads a value that starts with ``-`` and is not a plain number as an unknown
    option ("expected one argument"), so a joint vector whose first value is negative
    would need ``--q=``.
    """
    options = _value_options(parser)
    out: list[str] = []
    for token in argv:
        negative = len(token) > 1 and token[0] == "-" and token[1] in "0123456789."
        if negative and out and out[-1] in options:
            out[-1] = f"{out[-1]}={token}"
        else:
            out.append(token)
    return out
