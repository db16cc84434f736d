"""``python -m kinsim`` runs the CLI."""

from kinsim.cli import program

raise SystemExit(program())
