"""Figures of evaluation results: traversability maps and success by family.

Built on :class:`matplotlib.figure.Figure` with the Agg canvas, never ``pyplot``: no global figure
state, no display needed.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from crawler_gym.evaluation.metrics import EpisodeRecord
from crawler_gym.evaluation.stats import wilson_interval
from crawler_gym.usage import import_extra

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

HEIGHT_KEY = "height_m"
APPROACH_KEY = "approach_deg"
# With more distinct values than this a grid axis is binned instead of one cell per lattice point.
_MAX_DISCRETE = 16


def blank_figure(width_in: float, height_in: float) -> Figure:
    """An empty figure on the Agg canvas (no pyplot state), ``layout="constrained"``."""
    import_extra("matplotlib", "plotting")
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width_in, height_in), layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def step_points(records: Sequence[EpisodeRecord]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(height_m, approach_deg, success) of the step-family records that report both parameters."""
    rows = [
        (float(r.terrain[HEIGHT_KEY]), float(r.terrain[APPROACH_KEY]), float(r.success))
        for r in records
        if r.family == "step" and HEIGHT_KEY in r.terrain and APPROACH_KEY in r.terrain
    ]
    if not rows:
        return np.empty(0), np.empty(0), np.empty(0)
    data = np.asarray(rows)
    return data[:, 0], data[:, 1], data[:, 2]


def _cell_edges(values: np.ndarray, bin_width: float) -> np.ndarray:
    """Cell edges: one cell per lattice point when the values lie on a regular lattice (a sweep such
    as the paper's 0, 5, ..., 60 deg), else regular bins of ``bin_width``."""
    distinct = np.unique(np.round(values, 6))
    if distinct.size == 1:
        return np.array([distinct[0] - bin_width / 2, distinct[0] + bin_width / 2])
    step = float(np.min(np.diff(distinct)))
    multiples = (distinct - distinct[0]) / step
    cells = int(round(multiples[-1])) + 1
    if (
        distinct.size <= _MAX_DISCRETE
        and cells <= 2 * _MAX_DISCRETE
        and np.allclose(multiples, np.round(multiples), atol=1e-6)
    ):
        return distinct[0] + step * (np.arange(cells + 1) - 0.5)
    lo = math.floor(values.min() / bin_width) * bin_width
    hi = math.ceil(values.max() / bin_width + 1e-9) * bin_width
    return np.arange(lo, hi + bin_width / 2, bin_width)


def success_grid(
    height_m: np.ndarray,
    approach_deg: np.ndarray,
    success: np.ndarray,
    height_edges: np.ndarray,
    approach_edges: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """(successes, episodes) per cell, shape (len(height_edges) - 1, len(approach_edges) - 1)."""
    shape = (len(height_edges) - 1, len(approach_edges) - 1)
    hi = np.clip(np.searchsorted(height_edges, height_m, side="right") - 1, 0, shape[0] - 1)
    ai = np.clip(np.searchsorted(approach_edges, approach_deg, side="right") - 1, 0, shape[1] - 1)
    wins, total = np.zeros(shape), np.zeros(shape)
    np.add.at(wins, (hi, ai), success)
    np.add.at(total, (hi, ai), 1.0)
    return wins, total


def draw_traversability(
    ax: Axes,
    records: Sequence[EpisodeRecord],
    title: str = "",
    height_bin_m: float = 0.05,
    approach_bin_deg: float = 10.0,
    height_edges: np.ndarray | None = None,
    approach_edges: np.ndarray | None = None,
):
    """Success rate over (approach angle, step height) cells on ``ax``; returns the image (or None)."""
    height, approach, success = step_points(records)
    ax.set_title(title or "traversability")
    ax.set_xlabel("approach angle (deg, 0 = head-on)")
    ax.set_ylabel("step height (m, < 0 = down)")
    if height.size == 0:
        ax.text(
            0.5,
            0.5,
            "no step episodes with\nheight_m and approach_deg",
            ha="center",
            va="center",
            transform=ax.transAxes,
        )
        return None
    h_edges = height_edges if height_edges is not None else _cell_edges(height, height_bin_m)
    a_edges = approach_edges if approach_edges is not None else _cell_edges(approach, approach_bin_deg)
    wins, total = success_grid(height, approach, success, h_edges, a_edges)
    with np.errstate(invalid="ignore", divide="ignore"):
        rate = np.where(total > 0, wins / total, np.nan)
    image = ax.pcolormesh(
        a_edges,
        h_edges,
        np.ma.masked_invalid(rate),
        cmap="RdYlGn",
        vmin=0.0,
        vmax=1.0,
        edgecolors="white",
        linewidth=0.5,
    )
    ax.set_facecolor("#dddddd")  # cells without episodes
    for i in range(total.shape[0]):
        for j in range(total.shape[1]):
            if total[i, j] > 0:
                x = (a_edges[j] + a_edges[j + 1]) / 2
                y = (h_edges[i] + h_edges[i + 1]) / 2
                ax.text(x, y, f"{int(wins[i, j])}/{int(total[i, j])}", ha="center", va="center", fontsize=7)
    return image


def traversability_maps(records_by_policy: Mapping[str, Sequence[EpisodeRecord]], **kwargs) -> Figure:
    """One traversability map per policy, sharing cells so that they compare."""
    policies = list(records_by_policy)
    if not policies:
        raise ValueError("traversability_maps needs records of at least one policy")
    every = [r for p in policies for r in records_by_policy[p]]
    height, approach, _ = step_points(every)
    if height.size:
        kwargs.setdefault("height_edges", _cell_edges(height, kwargs.pop("height_bin_m", 0.05)))
        kwargs.setdefault("approach_edges", _cell_edges(approach, kwargs.pop("approach_bin_deg", 10.0)))
    columns = min(3, len(policies))
    rows = math.ceil(len(policies) / columns)
    fig = blank_figure(4.2 * columns + 0.8, 3.4 * rows)
    axes = np.atleast_1d(fig.subplots(rows, columns, squeeze=False)).ravel()
    image = None
    for ax, policy in zip(axes, policies):
        image = draw_traversability(ax, records_by_policy[policy], title=policy, **kwargs) or image
    for ax in axes[len(policies) :]:
        ax.set_visible(False)
    if image is not None:
        fig.colorbar(image, ax=list(axes[: len(policies)]), label="success rate")
    fig.suptitle("Traversability: step family")
    return fig


def success_by_family(records_by_policy: Mapping[str, Sequence[EpisodeRecord]], confidence: float = 0.95) -> Figure:
    """Grouped bars: success rate per family, one bar per policy, Wilson interval error bars."""
    policies = list(records_by_policy)
    if not policies:
        raise ValueError("success_by_family needs records of at least one policy")
    families = list(dict.fromkeys(r.family for p in policies for r in records_by_policy[p]))
    fig = blank_figure(max(5.0, 1.3 * len(families) * max(1, len(policies)) ** 0.5 + 2.0), 3.8)
    ax = fig.add_subplot()
    width = 0.8 / len(policies)
    x = np.arange(len(families))
    for k, policy in enumerate(policies):
        rates, lows, highs = [], [], []
        for family in families:
            fam = [r for r in records_by_policy[policy] if r.family == family]
            if fam:
                interval = wilson_interval(sum(r.success for r in fam), len(fam), confidence)
                rates.append(interval.estimate)
                lows.append(max(0.0, interval.estimate - interval.low))
                highs.append(max(0.0, interval.high - interval.estimate))
            else:
                rates.append(np.nan)
                lows.append(0.0)
                highs.append(0.0)
        ax.bar(x + (k - (len(policies) - 1) / 2) * width, rates, width, yerr=[lows, highs], capsize=3, label=policy)
    ax.set_xticks(x, families)
    ax.set_ylim(0.0, 1.05)
    ax.set_ylabel(f"success rate ({100 * confidence:.0f} % Wilson interval)")
    ax.set_title("Success by family")
    ax.legend(fontsize=8, ncols=min(4, len(policies)), loc="upper right")
    ax.grid(axis="y", alpha=0.3)
    return fig


def save_figure(fig: Figure, path: str | Path, dpi: int = 120) -> Path:
    """Write ``fig`` as PNG (folders created)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=dpi)
    return path
