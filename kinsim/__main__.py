"""``python -m kinsim`` runs the CLI."""

from kinsim.cli import main

raise SystemExit(main())
