"""The ``kinsim`` argument parser: every sub-command's arguments, and nothing heavy.

Handlers live in :mod:`kinsim.cli.kinematics`, :mod:`kinsim.cli.models`,
:mod:`kinsim.cli.runs` and :mod:`kinsim.cli.workspace`; :func:`kinsim.cli.main` imports only
the one a command needs, so that ``kinsim fk`` loads no MuJoCo, dm_control or Rerun.
"""

from __future__ import annotations

import argparse
from collections.abc import Callable, Sequence
from typing import NoReturn

from kinsim.cli.arg_types import int_in, robot_arg
from kinsim.cli.parser_calibrate import add_calibrate
from kinsim.cli.parser_open import add_export, add_grade, add_import
from kinsim.model.bounds import (
    MAX_CHECK_SAMPLES,
    MAX_JOBS,
    MAX_ORIENTATIONS,
    MAX_SEED,
    MAX_WORKSPACE_SAMPLES,
)
from kinsim.version import __version__


class Parser(argparse.ArgumentParser):
    """An argument parser whose mistakes are one line: ``kinsim fk: error: ...``, exit 2."""

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{self.prog}: error: {' '.join(message.split())}\n")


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
    jobs_arg(p, "scenarios run at once, one process each (default: one per core)")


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
