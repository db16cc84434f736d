"""``kinsim build`` and ``kinsim check``: the committed MuJoCo models, and MuJoCo against
the analytic model."""

from __future__ import annotations

import argparse
import json
import sys

from kinsim.errors import BuildCheckError, UsageError
from kinsim.ik.robot import load_mechanism
from kinsim.model.catalog import builtin_models
from kinsim.physics.build import build
from kinsim.physics.check import check


def cmd_build(args: argparse.Namespace) -> int:
    """Regenerate (or check) the committed model files."""
    known = list(builtin_models())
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


def cmd_check(args: argparse.Namespace) -> int:
    """MuJoCo against the analytic model at random samples; exit 1 if it fails."""
    result = check(load_mechanism(args.robot), samples=args.samples, seed=args.seed)
    if args.json:
        print(json.dumps(result.to_dict(), indent=2))
        return 0 if result.passed else 1
    verdict = "PASS" if result.passed else "FAIL"
    print(f"{result.robot}: {result.samples} {result.method}")
    width = max(len(label) for label in result.labels.values())
    for name, value in result.figures.items():
        print(f"  {result.labels[name]:<{width}}: {value:.3e}")
    print(f"  verdict (<= {result.tolerance:g}): {verdict}  ({result.seconds:.3f} s)")
    return 0 if result.passed else 1
