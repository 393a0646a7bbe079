"""The reproduction's summaries, failure boundary, report and figures on hand-made records (no simulator),
and the report's independence from the evaluation cache."""

from __future__ import annotations

import math
import shutil
from pathlib import Path

import numpy as np
import pytest

import crawler_gym
from crawler_gym.evaluation.metrics import EpisodeRecord
from crawler_gym.evaluation.plots import save_figure
from crawler_gym.evaluation.protocol import code_fingerprint, source_fingerprint
from crawler_gym.evaluation.suites import parse_suite
from evaluate.paper_study.figures import (
    figure_corridor_contacts,
    figure_frames,
    figure_step_sweep,
    figure_time_series,
    frame_events,
)
from evaluate.paper_study.report import render_report
from evaluate.paper_study.suite import STEP_ANGLES_DEG, TASKS, paper_suite_data, task_of
from evaluate.paper_study.summary import boundary_text, failure_boundary, summarize
from evaluate.paper_study.trace import PARTS, Trace


def _record(entry, success: bool, reason: str | None, roll_deg: float = 10.0, contacts: int = 0) -> EpisodeRecord:
    return EpisodeRecord(
        policy="geometric",
        env_id=entry.env_id,
        family=entry.family,
        difficulty=entry.difficulty,
        level_seed=entry.level_seed,
        terrain=dict(entry.terrain),
        success=success,
        termination_reason="goal" if success else reason,
        truncated=reason is None and not success,
        progress=1.0 if success else 0.6,
        time_to_goal_s=10.0 if success else None,
        max_abs_roll_rad=math.radians(roll_deg),
        max_abs_pitch_rad=0.2,
        flipper_collisions=contacts,
        energy_j=None,
        energy_source=None,
        episode_return=0.0,
        steps=200,
        duration_s=1.0,
        suite="paper",
        entry_id=entry.entry_id,
    )


# Seed-by-seed outcome per approach angle: True = goal; everything else succeeds.
STEP_OUTCOMES = {40.0: (True, True, "stuck"), 50.0: ("stuck", True, "tipped_over"), 55.0: ("stuck", "stuck", True)}


def _records(outcomes=STEP_OUTCOMES) -> list[EpisodeRecord]:
    suite = parse_suite(paper_suite_data({t: 3 for t in TASKS}))
    out = []
    for e in suite.entries:
        if task_of(e.tags) == "step_approach":
            seed = int(e.entry_id.rsplit("_s", 1)[1])
            result = outcomes.get(float(e.terrain["approach_deg"]), (True, True, True))[seed]
            out.append(_record(e, result is True, None if result is True else result, roll_deg=20.0 + seed))
        else:
            out.append(_record(e, True, None, contacts=2 if task_of(e.tags) == "corridor_wall" else 0))
    return out


def test_summaries_count_each_case_in_suite_order():
    summaries = summarize(_records())
    assert list(summaries) == list(TASKS)
    steps = summaries["step_approach"]
    assert [c.value for c in steps] == list(STEP_ANGLES_DEG)
    at50 = next(c for c in steps if c.value == 50.0)
    assert (at50.successes, at50.n) == (1, 3)
    assert at50.reasons == {"stuck": 1, "goal": 1, "tipped_over": 1}
    assert at50.interval.low < 1 / 3 < at50.interval.high
    assert at50.max_roll_deg == pytest.approx(21.0)  # median of 20, 21, 22
    assert summaries["corridor_wall"][0].contacts == (2, 2, 2)


def test_failure_boundary_first_majority_and_recovery():
    b = failure_boundary(summarize(_records())["step_approach"])
    assert b["first_failure_deg"] == 40.0 and b["first_failure_reasons"] == {"stuck": 1}
    assert b["majority_failure_deg"] == 50.0
    assert b["recovered_above_deg"] == [60.0]  # 55 fails 2 of 3, 60 succeeds again
    assert b["last_all_success_deg"] == 35.0
    clean = failure_boundary(summarize(_records({}))["step_approach"])
    assert clean["first_failure_deg"] is None and clean["majority_failure_deg"] is None
    assert "no failure" in boundary_text(clean)


def test_records_outside_the_suite_are_rejected():
    record = _records()[0]
    record.entry_id = "somewhere_else_s0"
    with pytest.raises(ValueError, match="not an entry of the paper suite"):
        summarize([record])


def _trace(success: bool) -> Trace:
    t = np.arange(1, 201) * 0.05
    ramp = np.clip((t - 3) / 5, 0, 1)
    on_step = np.zeros((t.size, len(PARTS)), dtype=bool)
    on_step[t > 3.0, 1] = True  # front right first
    on_step[t > 5.0, 0] = True
    roll = -np.radians(20) * np.sin(np.pi * ramp)
    angles = np.stack([np.radians(30) * ramp] * 4, axis=1)
    loads = {p: {"step": 50.0 if p == "hull" else 0.0, "floor": 0.0} for p in PARTS}
    return Trace(
        45.0,
        0,
        1,
        0.3,
        t,
        0.08 + 0.3 * ramp,
        0.08 + 0.28 * ramp,
        roll,
        0.8 * roll,
        -0.2 * ramp,
        -0.18 * ramp,
        angles,
        angles + 0.01,
        on_step,
        "goal" if success else "stuck",
        success,
        loads,
    )


def test_trace_events_and_summary():
    trace = _trace(False)
    assert trace.first_touch_s("front_right") == pytest.approx(3.05)
    assert trace.first_touch_s("rear_left") is None
    s = trace.summary()
    assert s["roll_at_left_front_contact_deg"] == pytest.approx(
        math.degrees(np.interp(5.05, trace.time_s, trace.roll_rad))
    )
    assert s["max_abs_roll_deg"] == pytest.approx(20.0, abs=0.1)
    labels = [label for label, _ in frame_events(trace)]
    assert labels[0] == "front right meets the step" and labels[-1] == "end: stuck"


def test_figures_render(tmp_path):
    summaries = summarize(_records())
    out = save_figure(figure_time_series(_trace(True)), tmp_path / "fig5.png")
    sweep = save_figure(figure_step_sweep({"geometric": summaries["step_approach"]}, {}), tmp_path / "sweep.png")
    corridors = save_figure(
        figure_corridor_contacts({"geometric": summaries["corridor_wall"]}, {}), tmp_path / "corridors.png"
    )
    assert out.stat().st_size > 20_000 and sweep.stat().st_size > 10_000 and corridors.stat().st_size > 10_000
    with pytest.raises(ValueError, match="no frames"):
        figure_frames(_trace(True))


def test_report_puts_ours_beside_the_paper():
    records = _records()
    summaries = {"geometric": summarize(records)}
    results = {
        "meta": {
            "command": "crawler-gym paper",
            "commit": "abc1234",
            "date_utc": "2025-01-01 00:00",
            "wall_s": 1.0,
            "quick": False,
            "seeds_per_case": {t: 3 for t in TASKS},
        },
        "variants": {"geometric": {"label": "geometric controller (ours)", "group": "main", "records": []}},
        "boundary": {"geometric": failure_boundary(summaries["geometric"]["step_approach"])},
        "traces": {"fig5": _trace(True).summary(), "failure": _trace(False).summary()},
        "yaw_tracking": [],
    }
    text = render_report(results, summaries)
    row45 = next(line for line in text.splitlines() if line.startswith("| (a) 0.30 m step, 45 deg"))
    assert "| climbed |" in row45 and "3/3" in row45
    row50 = next(line for line in text.splitlines() if line.startswith("| (a) 0.30 m step, 50 deg"))
    assert "1/3" in row50 and "stuck 1" in row50 and "tipped_over 1" in row50
    assert "first failure at 40 deg" in text and "most seeds fail from 50 deg" in text
    assert "hull step 50 N" in text  # the failed episode's load on the step edge
    assert "not run" in text  # no synced column data
    assert "Diagnoses" in text and "Not run" in text


def test_rewording_a_report_keeps_cached_episodes_but_changing_the_controller_does_not(tmp_path):
    package = Path(crawler_gym.__file__).resolve().parent
    copy = tmp_path / "crawler_gym"
    shutil.copytree(package, copy, ignore=shutil.ignore_patterns("__pycache__"))
    original = source_fingerprint(copy)
    assert original == code_fingerprint()  # the copy hashes like the package itself
    for report_only in ("evaluation/leaderboard.py", "evaluation/plots.py", "evaluation/cli_leaderboard.py"):
        with (copy / report_only).open("a") as f:
            f.write("\n# reworded\n")
    assert source_fingerprint(copy) == original
    # the paper study's controller variants are library factories: their code is episode code
    for episode_code in ("control/geometric.py", "control/variants.py", "sim/simulation.py"):
        text = (copy / episode_code).read_text()
        (copy / episode_code).write_text(text + "\n# changed\n")
        assert source_fingerprint(copy) != original, episode_code
        (copy / episode_code).write_text(text)
    assert source_fingerprint(copy) == original


def test_every_variant_names_a_policy_the_library_can_make():
    import importlib

    from crawler_gym.contract import POLICY_NAMES
    from evaluate.paper_study.variants import DIAGNOSTIC_VARIANTS, FACTORIES, MAIN_VARIANTS

    factories = [v.policy for v in (*MAIN_VARIANTS, *DIAGNOSTIC_VARIANTS) if ":" in v.policy]
    assert len(factories) == 4 and all(spec.startswith(f"{FACTORIES}:") for spec in factories)
    for spec in factories:
        module, name = spec.split(":")
        assert callable(getattr(importlib.import_module(module), name)), spec
    assert {v.policy for v in (*MAIN_VARIANTS, *DIAGNOSTIC_VARIANTS) if ":" not in v.policy} <= set(POLICY_NAMES)


def test_corridor_widths_name_the_narrowest_contact_free_width_and_the_geometry():
    """Contacts only in the two narrowest 90 deg cells: the text names the width from which none
    touches, as a multiple of the robot's full width, and the corner widths of both footprints."""
    suite = parse_suite(paper_suite_data({t: 3 for t in TASKS}))
    records = []
    for e in suite.entries:
        touches = task_of(e.tags) == "corridor_wall" and e.terrain["turn_deg"] == 90.0 and e.terrain["width_m"] < 0.9
        records.append(_record(e, not touches, None if not touches else "stuck", contacts=3 if touches else 0))
    results = {
        "meta": {
            "command": "crawler-gym paper",
            "commit": "abc1234",
            "date_utc": "2025-01-01 00:00",
            "wall_s": 1.0,
            "quick": False,
            "seeds_per_case": {t: 3 for t in TASKS},
        },
        "variants": {"geometric": {"label": "geometric controller (ours)", "group": "main", "records": []}},
        "boundary": {"geometric": failure_boundary(summarize(records)["step_approach"])},
        "traces": {"fig5": _trace(True).summary(), "failure": _trace(False).summary()},
        "yaw_tracking": [
            {
                "flipper_deg": 0.0,
                "command_v_mps": 0.3,
                "command_omega_radps": -0.9,
                "yaw_rate_radps": -0.86,
                "fraction": 0.95,
                "fraction_open": 0.38,
            }
        ],
    }
    text = render_report(results, {"geometric": summarize(records)})
    assert "0.70 m: 0/6 reached, contacts 3/3/3/3/3/3" in text
    assert "It touches no wall from 1.00 m (1.7 x its full width) up." in text
    assert "0.84 m (1.42 x) on the best path" in text and "1.33 m (2.26 x) turning in place" in text
