"""``python -m cvtlab`` runs the command-line interface."""

from cvtlab.cli.main import main

raise SystemExit(main())
