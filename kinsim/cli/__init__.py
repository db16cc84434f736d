"""The ``kinsim`` command line: list | fk | ik | build | check | run | view.

Argument parsing and printing only; no domain rules. Every user mistake ends as one line
on stderr and exit status 2, a run or check that fails its verdict exits 1; no traceback.
SIGTERM is handled like Ctrl-C (one line, exit 143; no half-written file). Log lines of
the libraries underneath (absl from dm_control and MuJoCo, Rerun's Rust logger) and
numpy's floating-point warnings never reach the terminal: kinsim reports what they mean
(a diverged simulation, a recording that cannot be written, a non-finite figure) itself.
"""

from __future__ import annotations

import logging
import os
import signal
import sys
import warnings
from collections.abc import Sequence
from importlib import import_module
from types import FrameType

import numpy as np

from kinsim.cli.parser import attach_negative_values, build_parser
from kinsim.errors import KinsimError


class Terminated(BaseException):
    """SIGTERM arrived: unwind like Ctrl-C, cleaning up what was being written."""


def _on_sigterm(_signum: int, _frame: FrameType | None) -> None:
    raise Terminated


def _quiet_libraries() -> None:
    # Rerun's Rust logger reads RUST_LOG when rerun is first imported; kinsim reports
    # write failures itself. MuJoCo's warnings come through absl's Python logger.
    os.environ.setdefault("RUST_LOG", "off")
    logging.getLogger("absl").setLevel(logging.CRITICAL)
    # numba's parallel kernels run on OpenMP, whose idle threads spin by default: in a
    # run MuJoCo steps on one thread while IK and the rates launch kernels on the other,
    # and the spinning took the cores from it (1.3-1.7x the steps a second with passive
    # waiting, benchmarks/long_run.py; batched IK unchanged). Read when OpenMP loads (the
    # first parallel kernel, later); the workers of -j inherit it; a user's value is kept.
    os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")


def main(argv: Sequence[str] | None = None) -> int:
    """Run the CLI; returns the exit status (0 ok, 1 check failed/unreachable, 2 bad input,
    130 interrupted, 143 terminated)."""
    parser = build_parser()
    tokens = sys.argv[1:] if argv is None else argv
    try:
        args = parser.parse_args(attach_negative_values(parser, tokens))
    except SystemExit as exc:  # a usage error (one line, printed) or --help / --version
        return exc.code if isinstance(exc.code, int) else 2
    _quiet_libraries()
    previous = signal.signal(signal.SIGTERM, _on_sigterm)
    try:
        with warnings.catch_warnings(), np.errstate(all="ignore"):
            warnings.simplefilter("ignore")
            # Only the command's own module is imported: `kinsim fk` stays free of MuJoCo.
            handler = getattr(import_module(f"kinsim.cli.{args.module}"), args.handler)
            return int(handler(args))
    except KinsimError as exc:
        print(f"kinsim: error: {' '.join(str(exc).split())}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("kinsim: interrupted", file=sys.stderr)
        return 130
    except Terminated:
        print("kinsim: terminated", file=sys.stderr)
        return 143
    except BrokenPipeError:
        # The reader went away (`kinsim fk ... | head`): stop quietly, as Unix tools do, and
        # keep the interpreter's final flush from raising again.
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 141
    finally:
        signal.signal(signal.SIGTERM, previous)
