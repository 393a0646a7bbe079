"""The leaderboard's success-against-cost figure: each ranked row a point with its intervals on both axes.

Left: family-weighted success against flipper energy per metre (log axis: the rows span two orders
of magnitude, from raised flippers that barely move to random motion). Right: the same success
against the largest roll beyond the terrain (the attitude that tips a robot over sideways).
Both from :mod:`crawler_gym.evaluation.ranking` (costs over successful episodes, fixed-seed intervals).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

from crawler_gym.evaluation.plots import blank_figure
from crawler_gym.evaluation.ranking import COST_COLUMNS, RankingRow

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

PANELS: tuple[tuple[str, bool], ...] = (
    ("energy_j_per_m", True),
    ("max_abs_roll_over_terrain_rad", False),
)  # (cost, log x)
MARKER_CLEARANCE_PT = 6.0  # half the side of the square around each point that no name may cover
# Where a point's name may go, in points from it (x, y, horizontal alignment), tried in this order.
LABEL_OFFSETS: tuple[tuple[float, float, str], ...] = (
    (8, 6, "left"),
    (8, -16, "left"),
    (-8, 6, "right"),
    (-8, -16, "right"),
    (8, 18, "left"),
    (-8, 18, "right"),
    (8, -28, "left"),
    (-8, -28, "right"),
)


def _draw_panel(ax: Axes, rows: Sequence[RankingRow], field: str, log_x: bool, reference: str | None) -> None:
    column = next(c for c in COST_COLUMNS if c.field == field)
    for index, row in enumerate(rows):  # the colour by the row's place, so that it matches across panels
        if row.costs.get(field) is None:
            continue
        cost, success = row.costs[field], row.headline.success
        x, y = column.scale * cost.estimate, 100 * success.estimate
        xerr = np.array([[x - column.scale * cost.low], [column.scale * cost.high - x]])
        yerr = np.array([[y - 100 * success.low], [100 * success.high - y]])
        is_reference = row.policy == reference
        ax.errorbar(
            x,
            y,
            xerr=xerr,
            yerr=yerr,
            fmt="*" if is_reference else "o",
            markersize=13 if is_reference else 8,
            color=f"C{index}",
            capsize=4,
            elinewidth=1.5,
            label=row.policy + (" (reference)" if is_reference else ""),
        )
        ax.annotate(
            row.policy, (x, y), xytext=LABEL_OFFSETS[0][:2], textcoords="offset points", fontsize=11, color=f"C{index}"
        )
    if log_x:
        ax.set_xscale("log")
    ax.set_xlabel(column.heading + ", mean over successful episodes" + (" (log scale)" if log_x else ""), fontsize=11)
    ax.set_ylabel("family-weighted success (%)", fontsize=11)
    ax.grid(True, which="both", alpha=0.3)
    ax.margins(x=0.25, y=0.15)
    missing = [r.policy for r in rows if r.costs.get(field) is None]
    if missing:
        ax.text(0.01, 0.01, "n/a: " + ", ".join(missing), transform=ax.transAxes, fontsize=9, va="bottom")


def _separate_labels(ax: Axes) -> None:
    """Move each point's name to the first of :data:`LABEL_OFFSETS` where it overlaps no point and no
    name placed before it, nor leaves the panel: rows close in success and cost (the reference and an agent level
    with it) otherwise print their names over each other. A name with no free place keeps the first."""
    from matplotlib.transforms import Bbox

    renderer = ax.figure.canvas.get_renderer()
    panel = ax.get_window_extent(renderer)
    half = renderer.points_to_pixels(MARKER_CLEARANCE_PT)
    points = [ax.transData.transform(np.column_stack(c.lines[0].get_data()).astype(float))[0] for c in ax.containers]
    placed = [Bbox.from_extents(x - half, y - half, x + half, y + half) for x, y in points]  # no name over a point
    for label in ax.texts:
        if not hasattr(label, "xyann"):  # the "n/a" note, not a point's name
            continue
        for dx, dy, align in LABEL_OFFSETS:
            label.xyann, label.horizontalalignment = (dx, dy), align
            box = label.get_window_extent(renderer)
            inside = panel.x0 <= box.x0 and box.x1 <= panel.x1 and panel.y0 <= box.y0 and box.y1 <= panel.y1
            if inside and not any(box.overlaps(other) for other in placed):
                break
        else:
            label.xyann, label.horizontalalignment = LABEL_OFFSETS[0][:2], LABEL_OFFSETS[0][2]
            box = label.get_window_extent(renderer)
        placed.append(box)


def success_vs_cost(rows: Sequence[RankingRow], reference: str | None, suite: str) -> Figure:
    """Two panels: success against energy per metre and against max roll beyond the terrain."""
    if not rows:
        raise ValueError("no ranked rows to plot")
    fig = blank_figure(12.0, 5.5)
    axes = fig.subplots(1, len(PANELS), sharey=True)
    for ax, (field, log_x) in zip(axes, PANELS):
        _draw_panel(ax, rows, field, log_x, reference)
    with_points = [ax for ax in axes if ax.containers]  # none when no row reports the costs (older records)
    if with_points:
        # Below the panels, not inside one: inside, it hid whichever row landed in its corner.
        handles, labels = with_points[0].get_legend_handles_labels()
        fig.legend(handles, labels, loc="outside lower center", ncol=min(len(labels), 5), fontsize=10, frameon=False)
    fig.suptitle(
        f"{suite}: up and to the left is better. Success: each family once, 95 % paired level bootstrap; "
        "costs: mean over successful episodes, 95 % level bootstrap",
        fontsize=10,
    )
    fig.canvas.draw()  # the final limits and layout (with the legend and title), which the names' places depend on
    for ax in axes:
        _separate_labels(ax)
    return fig
