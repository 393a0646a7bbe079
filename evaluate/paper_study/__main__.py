"""``python -m evaluate.paper_study``: reproduce the paper's experiments into evaluate/paper/."""

import sys

from evaluate.paper_study.cli import main

sys.exit(main())
