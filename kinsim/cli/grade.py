"""``kinsim grade fk|ik FUNCTION --robot ROBOT``: a user's FK or IK function, graded
against kinsim's FK and MuJoCo (:mod:`kinsim.jobs.grade`)."""

from __future__ import annotations

import argparse
import json

from kinsim.errors import UsageError
from kinsim.ik.robot import load_robot
from kinsim.jobs.grade import grade


def cmd_grade(args: argparse.Namespace) -> int:
    """Grade the function; exit 0 when every check passes, 1 otherwise."""
    robot = load_robot(args.robot)
    if args.min_solved is not None and args.kind != "ik":
        raise UsageError("--min-solved: only for kinsim grade ik")
    report = grade(
        args.kind,
        args.function,
        robot,
        samples=args.samples,
        seed=args.seed,
        tol=args.tol,
        min_solved=0.99 if args.min_solved is None else args.min_solved,
        timeout=args.timeout,
    )
    if args.json:
        print(json.dumps(report.to_dict(), indent=2))
    else:
        print("\n".join(report.lines()))
    return 0 if report.passed else 1
