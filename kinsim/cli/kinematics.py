"""``kinsim list``, ``kinsim fk`` and ``kinsim ik``: the kinematics of one configuration."""

from __future__ import annotations

import argparse
import json
from typing import Any

import numpy as np

from kinsim.cli.args import (
    joint_units,
    joint_values,
    parse_numbers,
    pose_dict,
    print_pose,
    shown_joints,
    within,
)
from kinsim.errors import UsageError
from kinsim.ik.robot import load_mechanism, load_robot
from kinsim.model.bounds import MAX_LENGTH, MAX_TWIST
from kinsim.model.catalog import builtin_models
from kinsim.model.transforms import pose_error, pose_from_xyz_rpy, rigid_problem


def cmd_list(args: argparse.Namespace) -> int:
    rows = []
    for name in builtin_models():
        mech = load_mechanism(name)
        rows.append(
            {
                "name": name,
                "kind": mech.kind,
                "dof": mech.mobility,
                "joint_types": mech.joint_types,
                "convention": mech.convention,
                "description": mech.description,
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


def cmd_fk(args: argparse.Namespace) -> int:
    robot = load_robot(args.robot)
    q = joint_values(robot, args.q, args.deg)
    shown = shown_joints(robot, q, args.deg)
    result: dict[str, Any] = {
        "robot": robot.name,
        "q": shown.tolist(),
        "q_units": joint_units(robot, args.deg),
        "tool": pose_dict(robot.fk(q), args.deg),
    }
    if args.all_frames:
        result["frames"] = [pose_dict(t, args.deg) for t in robot.fk_all(q)]
    if args.json:
        print(json.dumps(result, indent=2))
        return 0
    units = result["q_units"]
    values = ", ".join(f"{v:.6g} {u}" for v, u in zip(shown, units, strict=True))
    print(f"{robot.name}: q = [{values}]")
    for k, pose in enumerate(result.get("frames", [])):
        print_pose(f"frame {k}", pose)
    print_pose("tool (world_T_tool)", result["tool"])
    return 0


def _ik_target(args: argparse.Namespace) -> np.ndarray:
    if args.pose is not None:
        v = parse_numbers(args.pose, "--pose", 6)
        within("--pose", v[:3], MAX_LENGTH, "m")
        rpy = np.radians(v[3:]) if args.deg else np.array(v[3:])
        within("--pose", rpy, MAX_TWIST, "rad")
        return pose_from_xyz_rpy(np.array(v[:3]), rpy)
    m = np.array(parse_numbers(args.matrix, "--matrix", 16)).reshape(4, 4)
    within("--matrix", m[:3, 3], MAX_LENGTH, "m")
    problem = rigid_problem(m[None])
    if problem is not None:
        raise UsageError(f"--matrix: {problem[1]} (16 numbers, row-major)")
    return m


def cmd_ik(args: argparse.Namespace) -> int:
    robot = load_robot(args.robot)
    target = _ik_target(args)
    q_ref = joint_values(robot, args.q_ref, args.deg, "--q-ref") if args.q_ref else None
    sol = robot.ik(target, q_ref=q_ref)
    q = sol.all_q if args.all else sol.q
    labels = sol.all_branches if args.all else sol.branches
    within = sol.within_limits if args.all else np.ones(len(sol.q), dtype=bool)
    err = pose_error(robot.fk(q), target) if len(q) else None
    shown = shown_joints(robot, q, args.deg)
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
                    "reason": sol.reason,
                    "angle_unit": "deg" if args.deg else "rad",
                    "length_unit": "m",
                    "units": {
                        "q": joint_units(robot, args.deg),
                        "position_error": "m",
                        "rotation_error": "rad",
                        "target": "m (4x4 homogeneous, world_T_tool)",
                    },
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
        hint = " (see --all)" if outside and not args.all else ""
        print(f"{robot.name}: target unreachable: {sol.reason}{hint}")
        return 1
    return 0
