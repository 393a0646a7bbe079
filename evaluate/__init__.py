"""The project's evaluation workshop, beside what it produces (``results/``, ``plots/``, ``paper/``,
``LEADERBOARD.md``); run from the checkout's root:

* ``python -m evaluate.board``: the leaderboard and its figures (:mod:`evaluate.board`);
* ``python -m evaluate.suite_design``: regenerate the factorial suites' YAML (:mod:`evaluate.suite_design`);
* ``python -m evaluate.paper_study``: reproduce the paper's experiments into ``paper/`` (:mod:`evaluate.paper_study`).

Not part of the wheel: a user scores a policy with ``crawler-gym eval`` and compares results files
with ``crawler-gym leaderboard FILE...``.
"""
