"""``python -m livetrack`` runs the CLI."""

import sys

from livetrack.cli import main

sys.exit(main())
