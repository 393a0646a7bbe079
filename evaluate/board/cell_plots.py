"""The per-cell figure: every row's success in every cell of the factorial suite, one heat map a family.

Rows of the figure are the families of :data:`~evaluate.suite_design.GRIDS`, columns
the policies. In a panel, the last axis of the family's grid runs across (the approach angle, the
fill fraction, the turn angle) and the other axes down (height, direction x rise, width x turns);
each square shows the successes out of the cell's levels, pale where every row had the same
outcome on every level (cells that move no row against another).
"""

from __future__ import annotations

import itertools
from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING

import numpy as np

from crawler_gym.evaluation.metrics import EpisodeRecord
from crawler_gym.evaluation.plots import blank_figure
from evaluate.suite_design import GRIDS, FamilyGrid

if TYPE_CHECKING:
    from matplotlib.figure import Figure


def _layout(grid: FamilyGrid) -> tuple[list[str], list[str], dict[str, tuple[int, int]]]:
    """Row labels, column labels and cell name -> (row, column) of a family's panel."""
    *down, across = grid.axes
    row_values = list(itertools.product(*(a.values for a in down)))
    rows = [" ".join(a.name_of(v) for a, v in zip(down, values)) for values in row_values]
    cols = [across.name_of(v) for v in across.values]
    position = {}
    for (name, _), index in zip(grid.cells(), itertools.count()):
        position[name] = (index // len(across.values), index % len(across.values))
    return rows, cols, position


def _counts(records: Sequence[EpisodeRecord]) -> dict[str, tuple[int, int]]:
    """cell -> (successes, episodes)."""
    out: dict[str, list[int]] = {}
    for r in records:
        entry = out.setdefault(r.cell, [0, 0])
        entry[0] += int(r.success)
        entry[1] += 1
    return {cell: (s, n) for cell, (s, n) in out.items()}


def has_design_cells(records_by_policy: Mapping[str, Sequence[EpisodeRecord]]) -> bool:
    """Whether any record lies in a cell of the factorial design (so that the figure has a panel)."""
    names = {name for grid in GRIDS for name, _ in grid.cells()}
    return any(r.cell in names for records in records_by_policy.values() for r in records)


def cells_figure(
    records_by_policy: Mapping[str, Sequence[EpisodeRecord]], discriminating: set[tuple[str, str]]
) -> Figure:
    """The figure of the module docstring; families without records are left out."""
    counts = {p: _counts(records) for p, records in records_by_policy.items()}
    grids = [g for g in GRIDS if any(_layout(g)[2].keys() & c.keys() for c in counts.values())]
    if not grids:
        raise ValueError("no record belongs to a cell of the factorial design (suite_design.GRIDS)")
    policies = list(records_by_policy)
    heights = [max(2.0, 0.32 * len(_layout(g)[0]) + 0.9) for g in grids]
    fig = blank_figure(2.3 * len(policies) + 1.5, sum(heights))
    axes = fig.subplots(len(grids), len(policies), squeeze=False, gridspec_kw={"height_ratios": heights})
    cmap = _colormap()
    for i, grid in enumerate(grids):
        rows, cols, position = _layout(grid)
        for j, policy in enumerate(policies):
            ax = axes[i][j]
            rate = np.full((len(rows), len(cols)), np.nan)
            faded = np.zeros((len(rows), len(cols), 4))  # a white veil over the cells that do not discriminate
            for cell, (r, c) in position.items():
                if cell in counts[policy]:
                    s, n = counts[policy][cell]
                    rate[r, c] = s / n
                    shared = (grid.family, cell) not in discriminating
                    if shared:
                        faded[r, c] = (1.0, 1.0, 1.0, 0.6)
                    ax.text(
                        c,
                        r,
                        f"{s}/{n}",
                        ha="center",
                        va="center",
                        fontsize=7,
                        color="0.45" if shared else ("white" if s / n < 0.35 else "black"),
                    )
            ax.imshow(rate, cmap=cmap, vmin=0.0, vmax=1.0, aspect="auto")
            ax.imshow(faded, aspect="auto")
            ax.set_xticks(range(len(cols)), cols, fontsize=7)
            ax.set_yticks(range(len(rows)), rows if j == 0 else [""] * len(rows), fontsize=7)
            if i == 0:
                ax.set_title(policy, fontsize=10)
            if j == 0:
                ax.set_ylabel(grid.family, fontsize=10)
    fig.suptitle(
        "success by cell (successes / levels)\npale: every row had the same outcome there (it moves no row against another)",
        fontsize=10,
    )
    return fig


def _colormap():
    import matplotlib

    return matplotlib.colormaps["RdYlGn"]
