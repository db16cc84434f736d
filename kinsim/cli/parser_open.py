"""The arguments of the open-testbed commands: ``kinsim import``, ``export`` and ``grade``."""

from __future__ import annotations

import argparse

from kinsim.cli.arg_types import float_in, int_in, robot_arg
from kinsim.model.bounds import (
    MAX_CHECK_SAMPLES,
    MAX_GRADE_SAMPLES,
    MAX_SEED,
    MIN_CERTIFICATE_SAMPLES,
    USER_CALL_TIMEOUT,
)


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
