"""``python -m evaluate.board``: regenerate (or ``--check``) evaluate/LEADERBOARD.md and its plots."""

import sys

from evaluate.board.cli import main

sys.exit(main())
