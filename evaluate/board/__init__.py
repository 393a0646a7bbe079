"""The project's published board: ``evaluate/LEADERBOARD.md``, its figures in ``evaluate/plots/`` and
the README's headline section, from the committed results (``python -m evaluate.board``).

Modules: :mod:`.render` (the Markdown), :mod:`.cli` (the command), the board-only figures
:mod:`.cost_plots` and :mod:`.cell_plots`, the cost-aware score :mod:`.cost_score` and the robustness
suite's condition table :mod:`.robustness`. Scoring is the library's (:mod:`crawler_gym.evaluation.leaderboard`).
"""
