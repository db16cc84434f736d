"""The answers of ``robot.ik`` on seeded random poses, saved or compared with a saved set:
a change that should only make IK faster keeps every solution, its order, its label and
every flag (``--save before.pkl`` on the old code, ``--compare before.pkl`` on the new).

Arms: the built-in PUMA 560, Stanford arm and UR5e, Robotics Toolbox's standard-DH PUMA,
and a general 6R arm; per arm ``--poses`` reachable poses (random configurations, wide
enough that some solutions fall outside the limits) with and without a reference, and a
fifth as many random poses (some out of reach). Solutions and labels must be equal bit
for bit; residuals within 1e-12 (they may come from another, equally exact FK).

Run: ``python benchmarks/ik_answers.py --save /tmp/before.pkl`` (then ``--compare``).
"""

from __future__ import annotations

import argparse
import math
import pickle
import sys
from dataclasses import fields
from pathlib import Path
from typing import Any

import numpy as np
from ik import rtb_puma_table  # this folder's IK benchmark: the same table

from kinsim.ik.robot import Robot, load_robot
from kinsim.ik.solution import IKSolution
from kinsim.model.dh import DHRow, DHTable, JointType

EXACT = ("q", "all_q", "branches", "all_branches", "within_limits", "reachable")
EXACT += ("singular", "method", "reason")
CLOSE = ("position_error", "rotation_error")


def general_6r() -> Robot:
    """A 6R arm of no special geometry (seeded)."""
    rng = np.random.default_rng(3)
    rows = tuple(
        DHRow(
            JointType.REVOLUTE,
            float(rng.uniform(-2.5, 2.5)),
            float(rng.uniform(0.05, 0.4)),
            float(rng.uniform(-0.3, 0.3)),
            float(rng.uniform(-1, 1)),
            -math.pi,
            math.pi,
        )
        for _ in range(6)
    )
    return Robot(DHTable("general", "modified", rows))


def arms(general: bool) -> dict[str, Robot]:
    """The arms compared, by name."""
    out = {
        "puma560": load_robot("puma560"),
        "stanford": load_robot("stanford"),
        "ur5e": load_robot("ur5e"),
        "rtb_puma560": rtb_puma_table(),
    }
    if general:
        out["general_6r"] = general_6r()
    return out


def poses(robot: Robot, n: int, seed: int) -> tuple[list[np.ndarray], list[np.ndarray | None]]:
    """``n`` reachable poses and ``n // 5`` random ones, half of them with a reference."""
    rng = np.random.default_rng(seed)
    q = rng.uniform(-4.0, 4.0, (n, robot.dof))
    if robot.prismatic.any():
        q[:, robot.prismatic] = rng.uniform(-0.5, 2.0, (n, int(robot.prismatic.sum())))
    targets = list(robot.fk(q))
    for _ in range(n // 5):
        a = rng.normal(size=4)
        x, y, z, w = a / np.linalg.norm(a)
        t = np.eye(4)
        t[:3, :3] = [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
        t[:3, 3] = rng.uniform(-1.2, 1.2, 3) * robot.reach
        targets.append(t)
    refs = [None if i % 2 else robot.random_q(1, rng)[0] for i in range(len(targets))]
    return targets, refs


def answers(robot: Robot, n: int, seed: int) -> list[dict[str, Any]]:
    """Every field of ``robot.ik`` of each pose, as plain values."""
    targets, refs = poses(robot, n, seed)
    out = []
    for t, r in zip(targets, refs, strict=True):
        sol: IKSolution = robot.ik(t, r)
        out.append({f.name: getattr(sol, f.name) for f in fields(IKSolution)})
    return out


def differences(before: list[dict[str, Any]], after: list[dict[str, Any]]) -> list[str]:
    """What differs, one line a field of a pose."""
    lines = []
    for i, (a, b) in enumerate(zip(before, after, strict=True)):
        for name in EXACT:
            x, y = a[name], b[name]
            same = np.array_equal(x, y) if isinstance(x, np.ndarray) else x == y
            if isinstance(x, np.ndarray):
                same = same and x.dtype == y.dtype and x.shape == y.shape
            if not same:
                lines.append(f"pose {i}: {name} {x!r} != {y!r}")
        for name in CLOSE:
            if a[name].shape != b[name].shape or not np.allclose(a[name], b[name], atol=1e-12):
                lines.append(f"pose {i}: {name} {a[name]!r} !~ {b[name]!r}")
    return lines


def main() -> int:
    """Save or compare; the exit status is 1 on any difference."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    group = ap.add_mutually_exclusive_group(required=True)
    group.add_argument("--save", type=Path)
    group.add_argument("--compare", type=Path)
    ap.add_argument("--poses", type=int, default=1000)
    ap.add_argument("--no-general", action="store_true", help="leave the general 6R arm out")
    args = ap.parse_args()
    got = {
        name: answers(robot, args.poses, seed)
        for seed, (name, robot) in enumerate(arms(not args.no_general).items())
    }
    if args.save:
        args.save.write_bytes(pickle.dumps(got))
        print(f"saved {sum(map(len, got.values()))} answers to {args.save}")
        return 0
    saved = pickle.loads(args.compare.read_bytes())
    bad = 0
    for name, after in got.items():
        lines = differences(saved[name], after)
        total = sum(len(a["all_q"]) for a in after)
        print(f"{name}: {len(after)} poses, {total} solutions, {len(lines)} differences")
        for line in lines[:5]:
            print("   ", line)
        bad += len(lines)
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
