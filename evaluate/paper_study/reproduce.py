"""The whole reproduction: run the variants, summarise, trace, draw, and write ``evaluate/paper/``."""

from __future__ import annotations

import json
import math
import time
from pathlib import Path
from typing import Any

from crawler_gym.evaluation.metrics import EpisodeRecord, jsonable
from crawler_gym.evaluation.plots import save_figure
from evaluate.paper_study.figures import figure_corridor_contacts, figure_frames, figure_step_sweep, figure_time_series
from evaluate.paper_study.report import OUTPUT_FILES, render_report
from evaluate.paper_study.suite import PAPER_CLAIMS, REPRODUCTION_SEEDS, TASKS, paper_suite_data
from evaluate.paper_study.summary import CaseSummary, failure_boundary, first_failed_episode, summarize
from evaluate.paper_study.trace import trace_step_episode, yaw_tracking
from evaluate.paper_study.variants import DIAGNOSTIC_VARIANTS, MAIN_VARIANTS, run_variant

DEFAULT_OUT_DIR = "evaluate/paper"
DEFAULT_COMMAND = "python -m evaluate.paper_study"
FIG5_ANGLE_DEG = 45.0
FAILURE_FRAME_EVERY_S = 0.25


def _record_row(r: EpisodeRecord) -> dict[str, Any]:
    return {
        "entry_id": r.entry_id,
        "level_seed": r.level_seed,
        "success": bool(r.success),
        "end_reason": r.end_reason,
        "progress": round(float(r.progress), 4),
        "max_abs_roll_deg": round(math.degrees(r.max_abs_roll_rad), 2),
        "max_abs_pitch_deg": round(math.degrees(r.max_abs_pitch_rad), 2),
        "flipper_collisions": int(r.flipper_collisions),
        "steps": int(r.steps),
        "time_to_goal_s": r.time_to_goal_s,
    }


def _case_row(c: CaseSummary) -> dict[str, Any]:
    return {
        "case": c.case,
        "value": c.value,
        "n": c.n,
        "successes": c.successes,
        "rate": c.rate,
        "wilson95": [c.interval.low, c.interval.high],
        "reasons": c.reasons,
        "median_max_roll_deg": round(c.max_roll_deg, 2),
        "contacts": list(c.contacts),
    }


def reproduce(
    out_dir: str | Path = DEFAULT_OUT_DIR,
    n_workers: int | None = None,
    cache_dir: str | Path | None = "evaluate/cache",
    quick: bool = False,
    diagnostics: bool = True,
    progress: bool = True,
    command: str = DEFAULT_COMMAND,
    log: Any = print,
) -> dict[str, Any]:
    """Run the paper's tasks (and, with ``diagnostics``, the variants that explain the differences),
    write the report, JSON and figures under ``out_dir`` and return the JSON's content.

    ``quick``: one level per case and no diagnostics (a smoke run; the report says so).
    """
    from crawler_gym.evaluation.leaderboard import git_commit
    from crawler_gym.evaluation.suites import parse_suite

    if n_workers is not None and (isinstance(n_workers, bool) or not isinstance(n_workers, int) or n_workers < 1):
        raise ValueError(f"n_workers={n_workers!r} (--workers) must be an integer >= 1, or None for all cores")
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise ValueError(f"output folder {str(out)!r} is a file; give a folder (created if missing)")
    started, cpu0 = time.time(), time.process_time()
    seeds = {t: 1 for t in TASKS} if quick else dict(REPRODUCTION_SEEDS)
    suite = parse_suite(paper_suite_data(seeds), source="evaluate.paper_study.suite")
    variants = list(MAIN_VARIANTS) + ([] if quick or not diagnostics else list(DIAGNOSTIC_VARIANTS))
    out.mkdir(parents=True, exist_ok=True)

    records: dict[str, list[EpisodeRecord]] = {}
    for v in variants:
        log(f"[paper] {v.key}: {v.label}")
        records[v.key] = run_variant(v, suite, n_workers=n_workers, cache_dir=cache_dir, progress=progress)
    summaries = {k: summarize(rs) for k, rs in records.items()}
    boundaries = {k: failure_boundary(s["step_approach"]) for k, s in summaries.items() if "step_approach" in s}

    log("[paper] traces and figures")
    fig5 = trace_step_episode(FIG5_ANGLE_DEG, 0)
    save_figure(figure_time_series(fig5), out / OUTPUT_FILES["fig5"])
    failure = first_failed_episode(summaries["geometric"]["step_approach"], records["geometric"])
    failure_trace = None
    if failure is not None:
        failure_trace = trace_step_episode(failure[0], failure[1], frame_every_s=FAILURE_FRAME_EVERY_S)
        save_figure(figure_time_series(failure_trace), out / OUTPUT_FILES["failure"])
        save_figure(figure_frames(failure_trace), out / OUTPUT_FILES["failure_frames"])
    step_keys = [k for k in ("geometric", "synced", "horizon_0.30", "joint_plane") if k in summaries]
    labels = {v.key: v.label for v in variants}
    save_figure(
        figure_step_sweep({k: summaries[k]["step_approach"] for k in step_keys}, labels), out / OUTPUT_FILES["sweep"]
    )
    corridor_keys = [k for k in ("geometric", "synced", "fixed_raised") if "corridor_wall" in summaries.get(k, {})]
    save_figure(
        figure_corridor_contacts({k: summaries[k]["corridor_wall"] for k in corridor_keys}, labels),
        out / OUTPUT_FILES["corridors"],
    )
    yaw = yaw_tracking() if diagnostics and not quick else []

    results = {
        "meta": {
            "commit": git_commit(),
            "command": command,
            "quick": quick,
            "seeds_per_case": seeds,
            "date_utc": time.strftime("%Y-%m-%d %H:%M", time.gmtime()),
            "wall_s": round(time.time() - started, 1),
            "cpu_s_this_process": round(time.process_time() - cpu0, 1),
            "workers": n_workers,
        },
        "paper": dict(PAPER_CLAIMS),
        "variants": {
            v.key: {
                "label": v.label,
                "group": v.group,
                "policy": v.policy,
                "tasks": list(v.tasks),
                "angles_deg": None if v.angles_deg is None else list(v.angles_deg),
                "spec_changes": dict(v.spec_changes),
                "records": [_record_row(r) for r in records[v.key]],
            }
            for v in variants
        },
        "summaries": {k: {t: [_case_row(c) for c in cs] for t, cs in s.items()} for k, s in summaries.items()},
        "boundary": boundaries,
        "traces": {"fig5": fig5.summary(), "failure": None if failure_trace is None else failure_trace.summary()},
        "yaw_tracking": yaw,
    }
    (out / OUTPUT_FILES["json"]).write_text(json.dumps(jsonable(results), indent=1) + "\n")
    (out / OUTPUT_FILES["report"]).write_text(render_report(results, summaries))
    log(f"[paper] wrote {out / OUTPUT_FILES['report']} in {time.time() - started:.0f} s")
    return results
