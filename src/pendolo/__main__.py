"""``python -m pendolo`` runs the command line."""

from pendolo.cli import main

raise SystemExit(main())
