"""The ``kinsim`` command line: list | fk | ik | build | check | run | view.

Every user mistake ends as one line on stderr and exit status 2; no traceback.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from kinsim.errors import KinsimError

Handler = Callable[[argparse.Namespace], int]


class UsageError(KinsimError):
    """A command-line argument is malformed."""


def parse_numbers(text: str, what: str, count: int | None = None) -> list[float]:
    """Parse ``"1,2,3"`` into floats, naming the option in any error."""
    try:
        values = [float(v) for v in text.replace(" ", "").split(",") if v != ""]
    except ValueError:
        raise UsageError(f"{what}: expected comma-separated numbers, got {text!r}") from None
    if not all(math.isfinite(v) for v in values):
        raise UsageError(f"{what}: expected finite numbers, got {text!r}")
    if count is not None and len(values) != count:
        raise UsageError(f"{what}: expected {count} comma-separated numbers, got {len(values)}")
    return values


def _robot_arg(p: argparse.ArgumentParser) -> None:
    p.add_argument("robot", help="built-in robot name (see `kinsim list`) or a model .toml path")


def _fmt_matrix(m: np.ndarray) -> str:
    return "\n".join("  [" + "  ".join(f"{v: .9f}" for v in row) + "]" for row in m)


def _pose_dict(t: np.ndarray, deg: bool) -> dict[str, Any]:
    from kinsim.transforms import matrix_to_quat, matrix_to_rpy

    rpy = matrix_to_rpy(t[:3, :3])
    return {
        "matrix": t.tolist(),
        "position": t[:3, 3].tolist(),
        "rpy": (np.degrees(rpy) if deg else rpy).tolist(),
        "rpy_unit": "deg" if deg else "rad",
        "quat_wxyz": matrix_to_quat(t[:3, :3]).tolist(),
    }


def _print_pose(label: str, pose: dict[str, Any]) -> None:
    unit = pose["rpy_unit"]
    print(f"{label}:")
    print(_fmt_matrix(np.asarray(pose["matrix"])))
    print("  position [m]      : " + "  ".join(f"{v: .9f}" for v in pose["position"]))
    print(f"  roll-pitch-yaw [{unit}]: " + "  ".join(f"{v: .6f}" for v in pose["rpy"]))
    print("  quaternion (wxyz) : " + "  ".join(f"{v: .9f}" for v in pose["quat_wxyz"]))


def joint_values(robot: Any, text: str, deg: bool, what: str = "--q") -> np.ndarray:
    """Joint vector from the command line; ``deg`` converts revolute joints only."""
    q = np.array(parse_numbers(text, what, robot.dof))
    if deg:
        q = np.where(robot.prismatic, q, np.radians(q))
    return q


# -- list --------------------------------------------------------------------------------


def _add_list(p: argparse.ArgumentParser) -> None:
    p.add_argument("--json", action="store_true", help="print JSON")


def _cmd_list(args: argparse.Namespace) -> int:
    from kinsim.dh import builtin_robot_names
    from kinsim.robot import load_robot

    rows = []
    for name in builtin_robot_names():
        r = load_robot(name)
        rows.append(
            {
                "name": name,
                "dof": r.dof,
                "joint_types": r.joint_types,
                "convention": r.table.convention.value,
                "description": r.table.description,
            }
        )
    if args.json:
        print(json.dumps(rows, indent=2))
        return 0
    print(f"{'robot':<12} {'dof':>3}  {'joints':<8} {'convention':<10} description")
    for row in rows:
        print(
            f"{row['name']:<12} {row['dof']:>3}  {row['joint_types']:<8} "
            f"{row['convention']:<10} {row['description']}"
        )
    return 0


# -- fk ----------------------------------------------------------------------------------


def _add_fk(p: argparse.ArgumentParser) -> None:
    _robot_arg(p)
    p.add_argument("--q", required=True, help="joint values, comma separated, base to tip")
    p.add_argument(
        "--deg", action="store_true", help="revolute values (and printed angles) in degrees"
    )
    p.add_argument("--all-frames", action="store_true", help="print every DH frame 0..n too")
    p.add_argument("--json", action="store_true", help="print JSON")


def _cmd_fk(args: argparse.Namespace) -> int:
    from kinsim.robot import load_robot

    robot = load_robot(args.robot)
    q = joint_values(robot, args.q, args.deg)
    result: dict[str, Any] = {
        "robot": robot.name,
        "q": q.tolist(),
        "tool": _pose_dict(robot.fk(q), args.deg),
    }
    if args.all_frames:
        result["frames"] = [_pose_dict(t, args.deg) for t in robot.fk_all(q)]
    if args.json:
        print(json.dumps(result, indent=2))
        return 0
    print(f"{robot.name}: q = [{', '.join(f'{v:.6g}' for v in q)}] (SI: rad, m)")
    for k, pose in enumerate(result.get("frames", [])):
        _print_pose(f"frame {k}", pose)
    _print_pose("tool (world_T_tool)", result["tool"])
    return 0


# -- view --------------------------------------------------------------------------------


def _add_view(p: argparse.ArgumentParser) -> None:
    p.add_argument("recording", help="a Rerun recording, e.g. logs/<scenario>.rrd")
    p.add_argument(
        "--summary", action="store_true", help="print the recorded summary instead of viewing"
    )


def _rerun_viewer() -> list[str]:
    """The command that starts the Rerun viewer shipped with rerun-sdk."""
    import shutil
    from pathlib import Path

    try:
        import rerun_cli  # type: ignore[import-untyped]

        bundled = Path(rerun_cli.__file__).parent / "rerun"
        if bundled.is_file():
            return [str(bundled)]
    except ImportError:
        pass
    found = shutil.which("rerun")
    if found is None:
        raise UsageError("view: the Rerun viewer (`rerun`, from rerun-sdk) is not installed")
    return [found]


def _cmd_view(args: argparse.Namespace) -> int:
    import subprocess

    from kinsim.record import read_recording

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
    return subprocess.call([*_rerun_viewer(), str(args.recording)])


# -- registry ----------------------------------------------------------------------------

COMMANDS: list[tuple[str, str, Callable[[argparse.ArgumentParser], None], Handler]] = [
    ("list", "list the built-in robots", _add_list, _cmd_list),
    ("fk", "forward kinematics of one configuration", _add_fk, _cmd_fk),
    ("view", "open a recording in the Rerun viewer", _add_view, _cmd_view),
]


def build_parser() -> argparse.ArgumentParser:
    """The argument parser with every sub-command."""
    from kinsim import __version__

    parser = argparse.ArgumentParser(
        prog="kinsim", description="Simulation-validated kinematics testbed."
    )
    parser.add_argument("--version", action="version", version=f"kinsim {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for name, help_text, add, handler in COMMANDS:
        p = sub.add_parser(name, help=help_text, description=help_text)
        add(p)
        p.set_defaults(handler=handler)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the CLI; returns the exit status (0 ok, 1 check failed/unreachable, 2 bad input)."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.handler(args))
    except KinsimError as exc:
        print(f"kinsim: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("kinsim: interrupted", file=sys.stderr)
        return 130
