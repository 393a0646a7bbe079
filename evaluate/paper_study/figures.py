"""The reproduction's figures: Fig. 5 (a traced episode's targets and states), the failed episode's
frames, and success against approach angle. Canvas and file writing are :mod:`crawler_gym.evaluation.plots`'."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING

import numpy as np

from crawler_gym.evaluation.plots import blank_figure
from evaluate.paper_study.suite import STEP_ANGLES_DEG
from evaluate.paper_study.summary import CaseSummary
from evaluate.paper_study.trace import FRAME_CAMERAS, PARTS, Trace

if TYPE_CHECKING:
    from matplotlib.figure import Figure

_FLIPPER_LABELS = ("front left", "front right", "rear left", "rear right")
_FLIPPER_COLOURS = ("tab:blue", "tab:orange", "tab:green", "tab:red")


def figure_time_series(trace: Trace, title: str | None = None) -> Figure:
    """The paper's Fig. 5 for one traced episode: target (dashed) and actual (solid) body height,
    roll and pitch, and the four flipper angles, with the time each flipper first touches the step."""
    fig = blank_figure(8.0, 9.0)
    axes = fig.subplots(4, 1, sharex=True)
    t = trace.time_s
    ax = axes[0]
    ax.plot(t, trace.z_m, color="k", label="actual")
    ax.plot(t, trace.target_z_m, color="k", ls="--", label="target")
    ax.set_ylabel("body centre z (m)")
    ax.set_title("(i) body height", loc="left", fontsize=10)
    ax = axes[1]
    for name, actual, target, colour in (
        ("roll", trace.roll_rad, trace.target_roll_rad, "tab:purple"),
        ("pitch", trace.pitch_rad, trace.target_pitch_rad, "tab:brown"),
    ):
        ax.plot(t, np.degrees(actual), color=colour, label=f"{name}")
        ax.plot(t, np.degrees(target), color=colour, ls="--", label=f"{name} target")
    ax.set_ylabel("angle (deg)")
    ax.set_title("(ii) posture: roll + = left side up, pitch + = nose down", loc="left", fontsize=10)
    for ax, idx, label in ((axes[2], (0, 1), "(iii) front flippers"), (axes[3], (2, 3), "(iv) rear flippers")):
        for i in idx:
            ax.plot(t, np.degrees(trace.flipper_rad[:, i]), color=_FLIPPER_COLOURS[i], label=_FLIPPER_LABELS[i])
            ax.plot(
                t,
                np.degrees(trace.target_flipper_rad[:, i]),
                color=_FLIPPER_COLOURS[i],
                ls="--",
                label=f"{_FLIPPER_LABELS[i]} target",
            )
        ax.set_ylabel("joint angle (deg)")
        ax.set_title(f"{label}: 0 = level, + = tip up", loc="left", fontsize=10)
    for i, part in enumerate(PARTS[:4]):
        touch = trace.first_touch_s(part)
        if touch is None:
            continue
        for ax in axes:
            ax.axvline(touch, color=_FLIPPER_COLOURS[i], lw=0.8, alpha=0.6)
        axes[0].annotate(
            f"{_FLIPPER_LABELS[i]} on step",
            (touch, 0.97),
            xycoords=("data", "axes fraction"),
            rotation=90,
            va="top",
            ha="center",
            fontsize=7,
            color=_FLIPPER_COLOURS[i],
            bbox={"boxstyle": "round,pad=0.15", "fc": "white", "ec": "none", "alpha": 0.85},
        )
    for ax in axes:
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, ncol=2, loc="best")
    axes[-1].set_xlabel("time (s)")
    outcome = "climbed" if trace.success else f"failed ({trace.end_reason})"
    fig.suptitle(
        title
        or (
            f"Task (a): 0.30 m step at {trace.approach_deg:.0f} deg, level seed {trace.level_seed}, "
            f"{trace.speed_mps:.2f} m/s: {outcome}"
        ),
        fontsize=11,
    )
    return fig


def frame_events(trace: Trace) -> list[tuple[str, float]]:
    """(label, time) of the moments worth a picture: each front flipper meeting the step, the largest
    roll, the end."""
    events = []
    for part, label in (("front_right", "front right meets the step"), ("front_left", "front left meets the step")):
        t = trace.first_touch_s(part)
        if t is not None:
            events.append((label, t))
    k = int(np.argmax(np.abs(trace.roll_rad)))
    events.append((f"largest roll, {math.degrees(trace.roll_rad[k]):.0f} deg", float(trace.time_s[k])))
    events.append(("end: " + ("goal" if trace.success else trace.end_reason), float(trace.time_s[-1])))
    return sorted(events, key=lambda e: e[1])


def figure_frames(trace: Trace, title: str | None = None) -> Figure:
    """Rendered frames at :func:`frame_events`, one row per camera of :data:`~evaluate.paper_study.trace.FRAME_CAMERAS`."""
    if not trace.frames:
        raise ValueError("the trace holds no frames (trace_step_episode(..., frame_every_s=...))")
    events = frame_events(trace)
    times = np.array([t for t, _ in trace.frames])
    fig = blank_figure(2.9 * len(events), 2.3 * len(FRAME_CAMERAS) + 0.4)
    axes = np.asarray(fig.subplots(len(FRAME_CAMERAS), len(events), squeeze=False))
    for col, (label, t) in enumerate(events):
        k = int(np.argmin(np.abs(times - t)))
        for row, view in enumerate(FRAME_CAMERAS):
            ax = axes[row, col]
            ax.imshow(trace.frames[k][1][row])
            ax.set_xticks([])
            ax.set_yticks([])
            if row == 0:
                ax.set_title(f"t = {times[k]:.1f} s: {label}", fontsize=8)
            if col == 0:
                ax.set_ylabel(view, fontsize=8)
    fig.suptitle(
        title or f"Task (a): 0.30 m step at {trace.approach_deg:.0f} deg, level seed {trace.level_seed}", fontsize=10
    )
    return fig


def figure_step_sweep(summaries: Mapping[str, Sequence[CaseSummary]], labels: Mapping[str, str]) -> Figure:
    """Success rate (95 % Wilson interval) against approach angle, one line per variant, with the paper's result."""
    fig = blank_figure(8.0, 4.8)
    ax = fig.subplots()
    ax.axvspan(-2.5, 47.5, color="tab:green", alpha=0.08)
    ax.axvspan(47.5, 52.5, color="tab:red", alpha=0.12)
    ax.text(22.5, 0.04, "paper: climbed (shown up to 45 deg)", ha="center", fontsize=8, color="tab:green")
    ax.text(50, 0.04, "paper:\nfell", ha="center", fontsize=8, color="tab:red")
    offsets = np.linspace(-0.9, 0.9, max(1, len(summaries)))
    for (key, step_cases), dx in zip(summaries.items(), offsets):
        x = np.array([c.value for c in step_cases])
        y = np.array([c.rate for c in step_cases])
        lo = np.array([c.interval.low for c in step_cases])
        hi = np.array([c.interval.high for c in step_cases])
        ax.errorbar(x + dx, y, yerr=[y - lo, hi - y], marker="o", ms=4, capsize=2, label=labels.get(key, key))
    ax.set_xlabel("approach angle (deg from the step's normal)")
    ax.set_ylabel("success rate")
    ax.set_ylim(-0.02, 1.05)
    ax.set_xticks(list(STEP_ANGLES_DEG))
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="upper center", bbox_to_anchor=(0.5, -0.16), ncol=2, frameon=False)
    ax.set_title("Task (a): 0.30 m step, success against approach angle (error bars: 95 % Wilson)", fontsize=10)
    return fig


def figure_corridor_contacts(summaries: Mapping[str, Sequence[CaseSummary]], labels: Mapping[str, str]) -> Figure:
    """Task (b): flipper-wall contacts an episode against corridor width, one panel per turn layout
    and one line per variant; filled markers where every level reached the goal; the paper's zero."""
    from evaluate.paper_study.suite import CORRIDOR_TURNS, CORRIDOR_WIDTHS_M, cases

    layout = {stem: (terrain["num_turns"], terrain["turn_deg"]) for stem, _, terrain in cases()["corridor_wall"]}
    fig = blank_figure(9.0, 7.0)
    axes = fig.subplots(2, 2, sharex=True, sharey=True).ravel()
    offsets = np.linspace(-0.012, 0.012, max(1, len(summaries)))
    for ax, (turns, angle) in zip(axes, CORRIDOR_TURNS):
        ax.axhline(0.0, color="tab:green", lw=3, alpha=0.3, label="paper: no contact")
        for (key, corridor_cases), dx in zip(summaries.items(), offsets):
            mine = sorted((c for c in corridor_cases if layout[c.case] == (turns, angle)), key=lambda c: c.value)
            if not mine:
                continue
            x = np.array([c.value for c in mine]) + dx
            mean = np.array([np.mean(c.contacts) for c in mine])
            lo = mean - np.array([min(c.contacts) for c in mine])
            hi = np.array([max(c.contacts) for c in mine]) - mean
            line = ax.errorbar(x, mean, yerr=[lo, hi], marker="", capsize=2, label=labels.get(key, key))
            colour = line[0].get_color()
            done = np.array([c.successes == c.n for c in mine])
            ax.scatter(x[done], mean[done], color=colour, zorder=3, s=22)
            ax.scatter(x[~done], mean[~done], facecolors="white", edgecolors=colour, zorder=3, s=22)
        ax.set_title(f"{turns} turn{'s' if turns > 1 else ''} of {angle:.0f} deg", fontsize=9)
        ax.grid(alpha=0.3)
        ax.set_xticks(list(CORRIDOR_WIDTHS_M))
    for ax in axes[2:]:
        ax.set_xlabel("corridor width (m; the robot is 0.59 m wide)")
    for ax in axes[::2]:
        ax.set_ylabel("flipper-wall contacts an episode")
    handles, names = axes[0].get_legend_handles_labels()
    fig.legend(handles, names, fontsize=8, loc="outside lower center", ncol=2, frameon=False)
    fig.suptitle(
        "Task (b), corridors without a step: contacts (mean, min-max over the seeds; hollow: not every level reached the goal)",
        fontsize=9,
    )
    return fig
