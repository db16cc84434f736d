"""The ``kinsim`` command line: list | fk | ik | build | check | run | view.

Argument parsing and printing only; no domain rules. Every user mistake ends as one line
on stderr and exit status 2; no traceback.
"""

from __future__ import annotations

import os
import sys
from collections.abc import Sequence
from importlib import import_module

from kinsim.cli.parser import attach_negative_values, build_parser
from kinsim.errors import KinsimError


def main(argv: Sequence[str] | None = None) -> int:
    """Run the CLI; returns the exit status (0 ok, 1 check failed/unreachable, 2 bad input)."""
    parser = build_parser()
    tokens = sys.argv[1:] if argv is None else argv
    args = parser.parse_args(attach_negative_values(parser, tokens))
    try:
        # Only the command's own module is imported: `kinsim fk` stays free of MuJoCo.
        handler = getattr(import_module(f"kinsim.cli.{args.module}"), args.handler)
        return int(handler(args))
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
