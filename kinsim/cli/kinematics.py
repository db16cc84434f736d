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
from kinsim.cli.one_pose import load_mechanism, load_robot
from kinsim.errors import KinsimError, UsageError
from kinsim.model.bounds import MAX_LENGTH, MAX_TWIST
from kinsim.model.catalog import builtin_models, found_models
from kinsim.model.transforms import pose_error, pose_from_xyz_rpy, rigid_problem


def cmd_list(args: argparse.Namespace) -> int:
    """Every model a name finds (:func:`kinsim.model.catalog.found_models`): the built-in
    ones, then the user's own of ``./models`` and ``$KINSIM_MODELS``, each with where it
    was found; a model file that does not load is listed with its error, not skipped."""
    builtin = builtin_models()
    rows = []
    for name, path in found_models().items():
        row: dict[str, Any] = {"name": name, "source": "built-in" if name in builtin else str(path)}
        try:
            mech = load_mechanism(path)
        except KinsimError as exc:
            row.update(kind="?", dof=0, joint_types="?", convention="?", description="")
            row["error"] = str(exc)
        else:
            row.update(
                kind=mech.kind,
                dof=mech.mobility,
                joint_types=mech.joint_types,
                convention=mech.convention,
                description=mech.description,
            )
        rows.append(row)
    if args.json:
        print(json.dumps(rows, indent=2))
        return 0
    print(f"{'robot':<12} {'dof':>3}  {'joints':<8} {'convention':<10} description")
    for row in rows:
        text = row["description"]
        if "error" in row:  # its file is named once, in brackets, as for every user's model
            text = f"does not load: {row['error'].removeprefix(row['source'] + ': ')}"
        if row["source"] != "built-in":
            text = f"{text} [{row['source']}]"
        print(
            f"{row['name']:<12} {row['dof']:>3}  {row['joint_types']:<8} "
            f"{row['convention']:<10} {text}"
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


POSE_NUMBERS = 6
"""A pose fixes six numbers: an arm of more joints has a family of solutions for each."""


def cmd_ik(args: argparse.Namespace) -> int:
    robot = load_robot(args.robot)
    target = _ik_target(args)
    redundant = robot.dof > POSE_NUMBERS
    q_ref = joint_values(robot, args.q_ref, args.deg, "--q-ref") if args.q_ref else None
    if redundant and q_ref is None:
        q_ref = robot.home_config()
    sol = robot.ik(target, q_ref=q_ref)
    q = sol.all_q if args.all else sol.q
    labels = sol.all_branches if args.all else sol.branches
    within = sol.within_limits if args.all else np.ones(len(sol.q), dtype=bool)
    if q_ref is not None and args.all:
        # Within the limits first, then nearest to the reference (as sol.q is ordered).
        order = np.lexsort((np.linalg.norm(q - q_ref, axis=-1), ~within))
        q, within = q[order], within[order]
        labels = tuple(labels[i] for i in order)
    if redundant and not (args.list or args.all):
        q, labels, within = q[:1], labels[:1], within[:1]
    err = pose_error(robot.fk(q), target) if len(q) else None
    dist = np.linalg.norm(q - q_ref, axis=-1) if q_ref is not None and len(q) else None
    shown = shown_joints(robot, q, args.deg)
    rows = [
        {
            "branch": labels[i],
            "q": shown[i].tolist(),
            "within_limits": bool(within[i]),
            "position_error": float(err.position[i]) if err is not None else 0.0,
            "rotation_error": float(err.rotation[i]) if err is not None else 0.0,
            **({"distance_to_q_ref": float(dist[i])} if dist is not None else {}),
        }
        for i in range(len(q))
    ]
    outside = int((~sol.within_limits).sum())
    units = joint_units(robot, args.deg)
    if args.json:
        print(
            json.dumps(
                {
                    "robot": robot.name,
                    "method": sol.method,
                    "reachable": sol.reachable,
                    "singular": sol.singular,
                    "redundant": redundant,
                    "found": len(sol.q),
                    "reason": sol.reason,
                    "angle_unit": "deg" if args.deg else "rad",
                    "length_unit": "m",
                    "units": {
                        "q": units,
                        "position_error": "m",
                        "rotation_error": "rad",
                        "distance_to_q_ref": "rad and m, Euclidean over the joints",
                        "target": "m (4x4 homogeneous, world_T_tool)",
                    },
                    "q_ref": None
                    if q_ref is None
                    else shown_joints(robot, q_ref, args.deg).tolist(),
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
        if redundant:
            ref_name = "--q-ref" if args.q_ref else "home (--q-ref to change)"
            listed = args.list or args.all
            print(
                f"{robot.name} is redundant ({robot.dof} joints, 6 pose numbers): a family of "
                + (
                    f"solutions; every one found, nearest to {ref_name} first"
                    if listed
                    else f"solutions; shown: the one nearest to {ref_name} of {len(sol.q)} "
                    "found (--list shows them)"
                )
            )
        width = max(8, *(len(r["branch"]) for r in rows))
        heads = [f"{n} [{u}]" for n, u in zip(robot.joint_names, units, strict=True)]
        col = max(12, *(len(h) + 1 for h in heads))
        names = "".join(f"{h:>{col}}" for h in heads)
        head = f"{'branch':<{width}}{names}  {'limits':<7}"
        head += f" {'pos err [m]':>11} {'rot err [rad]':>13}"
        if dist is not None:
            head += f" {'|q-q_ref| [rad,m]':>17}"
        print(head)
        for r in rows:
            vals = "".join(f"{round(v, 6) + 0.0:{col}.6f}" for v in r["q"])
            ok = "ok" if r["within_limits"] else "OUTSIDE"
            line = (
                f"{r['branch']:<{width}}{vals}  {ok:<7} "
                f"{r['position_error']:11.1e} {r['rotation_error']:13.1e}"
            )
            if dist is not None:
                line += f" {r['distance_to_q_ref']:17.4g}"
            print(line)
    if not sol.reachable:
        hint = " (see --all)" if outside and not args.all else ""
        print(f"{robot.name}: target unreachable: {sol.reason}{hint}")
        return 1
    return 0
