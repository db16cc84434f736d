"""The ``kinsim`` command line: list | fk | ik | build | check | run | view.

Every user mistake ends as one line on stderr and exit status 2; no traceback.
"""

from __future__ import annotations

import argparse
import json
import math
import os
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


def _fmt(v: float, digits: int = 9) -> str:
    # Rounding then adding 0.0 turns -0.0 into 0.0: "-0.000000000" would read as a sign.
    return f"{round(float(v), digits) + 0.0: .{digits}f}"


def _fmt_matrix(m: np.ndarray) -> str:
    return "\n".join("  [" + "  ".join(_fmt(v) for v in row) + "]" for row in m)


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
    print("  position [m]      : " + "  ".join(_fmt(v) for v in pose["position"]))
    print(f"  roll-pitch-yaw [{unit}]: " + "  ".join(_fmt(v, 6) for v in pose["rpy"]))
    print("  quaternion (wxyz) : " + "  ".join(_fmt(v) for v in pose["quat_wxyz"]))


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
    from kinsim.linkages import FiveBar, builtin_linkage_names, load_linkage

    for name in builtin_linkage_names():
        lk = load_linkage(name)
        rows.append(
            {
                "name": name,
                # Mobility of the closed chain: the five-bar's end point, the body's pose.
                "dof": 2 if isinstance(lk, FiveBar) else 3,
                "joint_types": "closed",
                "convention": "linkage",
                "description": lk.description,
            }
        )
    rows.sort(key=lambda row: str(row["name"]))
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


# -- ik ----------------------------------------------------------------------------------


def _add_ik(p: argparse.ArgumentParser) -> None:
    _robot_arg(p)
    target = p.add_mutually_exclusive_group(required=True)
    target.add_argument(
        "--pose",
        help="target x,y,z,roll,pitch,yaw: metres, fixed-axis X-Y-Z angles (rad; deg with --deg)",
    )
    target.add_argument(
        "--matrix", help="target world_T_tool as 16 comma-separated numbers, row-major"
    )
    p.add_argument("--q-ref", help="reference joint values: solutions nearest to it come first")
    p.add_argument(
        "--deg", action="store_true", help="angles in degrees (pose, --q-ref, printed joints)"
    )
    p.add_argument("--all", action="store_true", help="also list solutions outside the limits")
    p.add_argument("--json", action="store_true", help="print JSON")


def _ik_target(args: argparse.Namespace) -> np.ndarray:
    from kinsim.transforms import pose_from_xyz_rpy

    if args.pose is not None:
        v = parse_numbers(args.pose, "--pose", 6)
        rpy = np.radians(v[3:]) if args.deg else np.array(v[3:])
        return pose_from_xyz_rpy(np.array(v[:3]), rpy)
    m = np.array(parse_numbers(args.matrix, "--matrix", 16)).reshape(4, 4)
    r = m[:3, :3]
    if not np.allclose(m[3], [0.0, 0.0, 0.0, 1.0]) or not np.allclose(
        r.T @ r, np.eye(3), atol=1e-9
    ):
        raise UsageError(
            "--matrix: expected a homogeneous transform (orthonormal rotation, last row 0,0,0,1)"
        )
    if np.linalg.det(r) < 0:
        raise UsageError("--matrix: expected a proper rotation (determinant +1), got a reflection")
    return m


def _cmd_ik(args: argparse.Namespace) -> int:
    from kinsim.robot import load_robot
    from kinsim.transforms import pose_error

    robot = load_robot(args.robot)
    target = _ik_target(args)
    q_ref = joint_values(robot, args.q_ref, args.deg, "--q-ref") if args.q_ref else None
    sol = robot.ik(target, q_ref=q_ref)
    q = sol.all_q if args.all else sol.q
    labels = sol.all_branches if args.all else sol.branches
    within = sol.within_limits if args.all else np.ones(len(sol.q), dtype=bool)
    err = pose_error(robot.fk(q), target) if len(q) else None
    shown = np.where(robot.prismatic, q, np.degrees(q)) if args.deg else q
    rows = [
        {
            "branch": labels[i],
            "q": shown[i].tolist(),
            "within_limits": bool(within[i]),
            "position_error": float(err.position[i]) if err is not None else 0.0,
            "rotation_error": float(err.rotation[i]) if err is not None else 0.0,
        }
        for i in range(len(q))
    ]
    outside = int((~sol.within_limits).sum())
    if args.json:
        print(
            json.dumps(
                {
                    "robot": robot.name,
                    "method": sol.method,
                    "reachable": sol.reachable,
                    "singular": sol.singular,
                    "angle_unit": "deg" if args.deg else "rad",
                    "target": target.tolist(),
                    "solutions": rows,
                },
                indent=2,
            )
        )
        return 0 if sol.reachable else 1
    if rows:
        unit = "deg" if args.deg else "rad"
        print(
            f"{robot.name}: {sol.method}, {len(sol.q)} solution(s) within the limits"
            + (f", {outside} outside" if outside else "")
            + (" -- singular pose: a representative set" if sol.singular else "")
            + f"  (revolute {unit}, prismatic m)"
        )
        width = max(8, *(len(r["branch"]) for r in rows))
        names = "".join(f"{n:>12}" for n in robot.joint_names)
        head = f"{'branch':<{width}}{names}  {'limits':<7}"
        print(f"{head} {'pos err [m]':>11} {'rot err [rad]':>13}")
        for r in rows:
            vals = "".join(f"{round(v, 6) + 0.0:12.6f}" for v in r["q"])
            ok = "ok" if r["within_limits"] else "OUTSIDE"
            print(
                f"{r['branch']:<{width}}{vals}  {ok:<7} "
                f"{r['position_error']:11.1e} {r['rotation_error']:13.1e}"
            )
    if not sol.reachable:
        hint = f"; {outside} solution(s) outside the joint limits (see --all)" if outside else ""
        if args.all and outside:
            hint = f"; {outside} solution(s) outside the joint limits, listed above"
        print(f"{robot.name}: target unreachable: no solution within the joint limits{hint}")
        return 1
    return 0


# -- view --------------------------------------------------------------------------------


def _add_view(p: argparse.ArgumentParser) -> None:
    p.add_argument("recording", help="a Rerun recording, e.g. logs/<scenario>.rrd")
    p.add_argument(
        "--summary", action="store_true", help="print the recorded summary instead of viewing"
    )


def _cmd_view(args: argparse.Namespace) -> int:
    import subprocess

    from kinsim.record import viewer_executable
    from kinsim.replay import read_recording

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


# -- build / check (MJCF generation and the MuJoCo consistency check) --------------------


def _add_build(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "robots", nargs="*", metavar="ROBOT", help="built-in robots or linkages (default: all)"
    )
    p.add_argument(
        "--check",
        action="store_true",
        help="write nothing; fail (exit 1) naming every committed file that differs",
    )


def _cmd_build(args: argparse.Namespace) -> int:
    from kinsim.dh import builtin_robot_names
    from kinsim.linkages import builtin_linkage_names
    from kinsim.mjcf import BuildCheckError, build

    known = builtin_robot_names() + builtin_linkage_names()
    for name in args.robots:
        if name not in known:
            raise UsageError(f"{name}: not a built-in robot; expected one of {', '.join(known)}")
    try:
        results = build(args.robots or None, check=args.check)
    except BuildCheckError as exc:
        print(f"kinsim: build --check: {exc}", file=sys.stderr)
        return 1
    for r in results:
        state = ("up to date" if not r.changed else "written") if not args.check else "ok"
        print(f"{r.path}: {state}")
    return 0


def _add_check(p: argparse.ArgumentParser) -> None:
    _robot_arg(p)
    p.add_argument(
        "--samples",
        type=int,
        default=None,
        help="random configurations (default 10000; 64 settled runs for a linkage)",
    )
    p.add_argument("--seed", type=int, default=0, help="random seed")
    p.add_argument("--json", action="store_true", help="print JSON")


def _cmd_check(args: argparse.Namespace) -> int:
    from kinsim.compare import consistency
    from kinsim.linkages import builtin_linkage_names
    from kinsim.robot import load_robot

    if args.samples is not None and args.samples < 1:
        raise UsageError(f"--samples: expected a positive integer, got {args.samples}")
    if args.robot in builtin_linkage_names() or args.robot.endswith("linkage.toml"):
        return _check_linkage(args)
    samples = 10_000 if args.samples is None else args.samples
    result = consistency(load_robot(args.robot), samples=samples, seed=args.seed)
    if args.json:
        print(json.dumps(result.to_dict(), indent=2))
    else:
        verdict = "PASS" if result.passed else "FAIL"
        print(f"{result.robot}: {result.samples} random configurations, MuJoCo vs analytic")
        print(f"  max position error [m]      : {result.position_error:.3e}")
        print(f"  max rotation error [rad]    : {result.rotation_error:.3e}")
        print(f"  max Jacobian error          : {result.jacobian_error:.3e}")
        print(f"  max twist error [m/s, rad/s]: {result.twist_error:.3e}")
        print(f"  verdict (<= {result.tolerance:g}): {verdict}  ({result.seconds:.3f} s)")
    return 0 if result.passed else 1


def _check_linkage(args: argparse.Namespace) -> int:
    from kinsim.linkage_sim import linkage_consistency
    from kinsim.linkages import load_linkage

    samples = 64 if args.samples is None else args.samples
    result = linkage_consistency(load_linkage(args.robot), samples=samples, seed=args.seed)
    if args.json:
        print(json.dumps(result.to_dict(), indent=2))
        return 0 if result.passed else 1
    verdict = "PASS" if result.passed else "FAIL"
    print(f"{result.robot}: {result.samples} settled runs to random targets, MuJoCo vs solver")
    print(f"  max loop gap [m]            : {result.closure_error:.3e}")
    print(f"  max position error [m]      : {result.position_error:.3e}")
    print(f"  max joint angle error [rad] : {result.angle_error:.3e}")
    print(f"  max tracking error          : {result.tracking_error:.3e} (not judged)")
    print(f"  verdict (<= {result.tolerance:g}): {verdict}  ({result.seconds:.3f} s)")
    return 0 if result.passed else 1


# -- run ---------------------------------------------------------------------------------


def _add_run(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "scenarios", nargs="*", help="scenario .toml files (default: every file in scenarios/)"
    )
    p.add_argument("--json", action="store_true", help="print the results as JSON")
    p.add_argument("--logs", default="logs", help="folder for the .rrd recordings (default: logs)")
    p.add_argument("--no-record", action="store_true", help="write no recording")
    p.add_argument("--spawn", action="store_true", help="stream to a live Rerun viewer too")
    p.add_argument(
        "--baseline",
        action="store_true",
        help="compare every run with its committed baseline (scenarios/baselines/<name>.rrd)",
    )
    p.add_argument("--update-baseline", action="store_true", help="rewrite the committed baselines")
    p.add_argument(
        "--baselines", default=None, help="baseline folder (default: scenarios/baselines)"
    )


def _cmd_run(args: argparse.Namespace) -> int:
    from pathlib import Path

    from kinsim.runner import run_scenario, summary_table
    from kinsim.scenario import load_scenario, scenario_files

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
    from tqdm import tqdm

    bar = tqdm(scenarios, desc="kinsim run", unit="scenario", disable=None, file=sys.stderr)
    for sc in bar:
        bar.set_postfix_str(sc.name)
        res = run_scenario(sc, logs, spawn=args.spawn)
        results.append(res)
        if args.update_baseline:
            from kinsim.baseline import compare_to_baseline
            from kinsim.record import write_recording

            target = base_dir / f"{sc.name}.rrd"
            # Rerun stamps row ids and times into every file: rewrite only what changed,
            # so that an unchanged baseline is not a new binary in the history.
            if not target.is_file() or compare_to_baseline(
                res.data, target, ignore_summary=_TIMING_KEYS
            ):
                base_dir.mkdir(parents=True, exist_ok=True)
                write_recording(res.data, target, baseline=True)
        elif args.baseline:
            from kinsim.baseline import compare_to_baseline

            diffs = compare_to_baseline(
                res.data, base_dir / f"{sc.name}.rrd", ignore_summary=_TIMING_KEYS
            )
            problems.extend(str(d) for d in diffs)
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


_TIMING_KEYS = ("wall_time", "record_time")


def _baseline_dir(first: Any) -> Any:
    return first.resolve().parent / "baselines"


# -- registry ----------------------------------------------------------------------------

COMMANDS: list[tuple[str, str, Callable[[argparse.ArgumentParser], None], Handler]] = [
    ("list", "list the built-in robots", _add_list, _cmd_list),
    ("fk", "forward kinematics of one configuration", _add_fk, _cmd_fk),
    ("ik", "inverse kinematics: every solution of a target pose", _add_ik, _cmd_ik),
    ("build", "regenerate the MuJoCo models (or --check them)", _add_build, _cmd_build),
    ("check", "compare analytic kinematics with MuJoCo", _add_check, _cmd_check),
    ("run", "run scenarios: IK, MuJoCo, comparison, Rerun recording", _add_run, _cmd_run),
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


def _attach_negative_values(parser: argparse.ArgumentParser, argv: Sequence[str]) -> list[str]:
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


def main(argv: Sequence[str] | None = None) -> int:
    """Run the CLI; returns the exit status (0 ok, 1 check failed/unreachable, 2 bad input)."""
    parser = build_parser()
    tokens = sys.argv[1:] if argv is None else argv
    args = parser.parse_args(_attach_negative_values(parser, tokens))
    try:
        return int(args.handler(args))
    except KinsimError as exc:
        print(f"kinsim: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("kinsim: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        # The reader went away (`kinsim fk ... | head`): stop quietly, as Unix tools do, and
        # keep the interpreter's final flush from raising again.
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 141
