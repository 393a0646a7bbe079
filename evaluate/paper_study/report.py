"""``RESULTS.md``: the numbers and tables from the results, the prose from ``templates/RESULTS.md``.

The template's snippets are filled with :class:`string.Template`; this module decides which appear
and computes what goes into them, so the analysis can be reworded without touching code (and
neither file is part of the evaluation cache's code fingerprint).
"""

from __future__ import annotations

import functools
import math
import re
from collections.abc import Mapping, Sequence
from importlib import resources
from string import Template
from typing import Any

import numpy as np

from crawler_gym.evaluation.stats import wilson_interval
from evaluate.paper_study.suite import IRREGULAR_HEIGHTS_M
from evaluate.paper_study.summary import CaseSummary, boundary_text
from evaluate.paper_study.trace import PARTS
from evaluate.paper_study.variants import BOUNDARY_ANGLES_DEG

OUTPUT_FILES = {
    "report": "RESULTS.md",
    "json": "results.json",
    "fig5": "fig5_step45.png",
    "failure": "fig_step_failure.png",
    "failure_frames": "fig_step_failure_frames.png",
    "sweep": "fig_step_sweep.png",
    "corridors": "fig_corridor_contacts.png",
}
Summaries = Mapping[str, Mapping[str, Sequence[CaseSummary]]]  # variant -> task -> cases
_SNIPPET_MARK = re.compile(r"^<!-- (\w+) -->\n", re.MULTILINE)
_LOW_BLOCKS_MAX_M = 0.15  # the irregular blocks the paper's "crossed" is compared with
_ROLL_ANGLES_DEG = (45.0, 50.0, 55.0, 60.0)
_LOAD_SHOWN_N = 5.0  # loads below this are left out of "how it fails"


@functools.cache
def snippets() -> dict[str, Template]:
    """The template's snippets by name (text before the first one is the template's own comment)."""
    text = resources.files("evaluate.paper_study").joinpath("templates/RESULTS.md").read_text(encoding="utf-8")
    parts = _SNIPPET_MARK.split(text)[1:]
    return {name: Template(body.rstrip("\n")) for name, body in zip(parts[::2], parts[1::2])}


def _text(snippet: str, /, **fields: Any) -> str:
    return snippets()[snippet].substitute({k: str(v) for k, v in fields.items()})


# --- cells -------------------------------------------------------------------------------------------------


def _k_of_n(cases: Sequence[CaseSummary]) -> str:
    ok, n = sum(c.successes for c in cases), sum(c.n for c in cases)
    iv = wilson_interval(ok, n) if n else None
    return f"{ok}/{n}" + ("" if iv is None else f" ({100 * iv.low:.0f}-{100 * iv.high:.0f} %)")


def _fails(cases: Sequence[CaseSummary]) -> str:
    counts: dict[str, int] = {}
    for c in cases:
        for k, v in c.reasons.items():
            if k != "goal":
                counts[k] = counts.get(k, 0) + v
    return ", ".join(f"{k} {v}" for k, v in sorted(counts.items())) or "-"


def _at(cases: Sequence[CaseSummary] | None, value: float) -> list[CaseSummary]:
    return [c for c in (cases or []) if math.isclose(c.value, value)]


def _cell(cases: Sequence[CaseSummary]) -> str:
    if not cases:
        return "not run"
    fails = _fails(cases)
    return _k_of_n(cases) + ("" if fails == "-" else f"; {fails}")


def _contacts_text(cases: Sequence[CaseSummary]) -> str:
    contacts = [x for c in cases for x in c.contacts]
    if not contacts:
        return "not run"
    zero = sum(1 for x in contacts if x == 0)
    return f"mean {np.mean(contacts):.1f}, max {max(contacts)}; none in {zero}/{len(contacts)} episodes"


def _variant_cases(
    summaries: Summaries, key: str, task: str, angles: Sequence[float] | None = None
) -> list[CaseSummary]:
    cases = summaries.get(key, {}).get(task, [])
    return [c for c in cases if angles is None or any(math.isclose(c.value, a) for a in angles)]


def _ok_n(cases: Sequence[CaseSummary]) -> tuple[int, int]:
    return sum(c.successes for c in cases), sum(c.n for c in cases)


def _reason_count(cases: Sequence[CaseSummary], reason: str) -> int:
    return sum(c.reasons.get(reason, 0) for c in cases)


def _max_roll(variant: Mapping[str, Any], task_prefix: str, values: Sequence[float] | None = None) -> float:
    rolls = [
        r["max_abs_roll_deg"]
        for r in variant["records"]
        if r["entry_id"].startswith(task_prefix)
        and (values is None or any(f"_a{a:02.0f}_" in r["entry_id"] for a in values))
    ]
    return max(rolls) if rolls else float("nan")


def _columns(values: Sequence[float], fmt: str, extra: int = 0) -> dict[str, str]:
    """A table's value columns and the rule under them (``extra`` more columns after them)."""
    return {"columns": " | ".join(fmt.format(v) for v in values), "rules": "---|" * (len(values) + extra)}


def _case_table(
    task: str, summaries: Summaries, keys: Sequence[str], labels: Mapping[str, str], header: str, value_fmt: str
) -> str:
    present = [k for k in keys if task in summaries.get(k, {})]
    lines = [f"| {header} | " + " | ".join(labels[k] for k in present) + " |", "|---|" + "---|" * len(present)]
    cases = summaries[present[0]][task] if present else []
    for base in cases:
        cells = []
        for k in present:
            match = [c for c in summaries[k][task] if c.case == base.case]
            if not match:
                cells.append("")
                continue
            c = match[0]
            cell = f"{c.successes}/{c.n}"
            fails = _fails([c])
            if fails != "-":
                cell += f" ({fails})"
            cell += f", roll {c.max_roll_deg:.0f}"
            if task == "corridor_wall":
                cell += f", contacts {'/'.join(map(str, c.contacts))}"
            cells.append(cell)
        label = base.case.split("_", 1)[1] if task == "corridor_wall" else value_fmt.format(base.value)
        lines.append(f"| {label} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


# --- the report ------------------------------------------------------------------------------------------


def render_report(results: Mapping[str, Any], summaries: Summaries) -> str:
    """``RESULTS.md``: ours beside the paper, the failure boundary, per-case tables, figures, diagnoses."""
    meta = results["meta"]
    seeds = meta["seeds_per_case"]
    lines = [
        _text(
            "header",
            command=meta["command"],
            commit=meta["commit"],
            date_utc=meta["date_utc"],
            wall_s=f"{meta['wall_s']:.0f}",
            seeds_step=seeds["step_approach"],
            seeds_corridor=seeds["corridor_wall"],
            seeds_slope=seeds["slope_side"],
            seeds_irregular=seeds["irregular_side_steps"],
        )
    ]
    if meta["quick"]:
        lines += ["", _text("quick_run")]
    lines += ["", _ours_beside_the_paper(results, summaries)]
    lines += _boundary_section(results)
    lines += ["", _per_case_section(results, summaries)]
    lines += _figures_section(results)
    lines += _diagnosis_section(results, summaries)
    return "\n".join(lines) + "\n"


def _ours_beside_the_paper(results: Mapping[str, Any], summaries: Summaries) -> str:
    cells: dict[str, str] = {}
    for key, column in (("geometric", "ours"), ("synced", "synced")):
        s = summaries.get(key, {})
        steps, irregular = s.get("step_approach"), s.get("irregular_side_steps")
        low = [c for h in IRREGULAR_HEIGHTS_M if h <= _LOW_BLOCKS_MAX_M + 1e-9 for c in _at(irregular, h)]
        high = [c for h in IRREGULAR_HEIGHTS_M if h > _LOW_BLOCKS_MAX_M + 1e-9 for c in _at(irregular, h)]
        cells.update(
            {
                f"step45_{column}": _cell(_at(steps, 45.0)),
                f"step50_{column}": _cell(_at(steps, 50.0)),
                f"steps_{column}": _k_of_n(steps or []),
                f"boundary_{column}": boundary_text(results["boundary"].get(key)),
                f"corridor_{column}": _k_of_n(s.get("corridor_wall", [])),
                f"contacts_{column}": _contacts_text(s.get("corridor_wall", [])),
                f"slope30_{column}": _cell(_at(s.get("slope_side"), 30.0)),
                f"slopes_{column}": _cell(s.get("slope_side", [])),
                f"irregular_{column}": _cell(irregular or []),
                f"irregular_low_{column}": _cell(low),
                f"irregular_high_{column}": _cell(high),
            }
        )
    return _text("ours_beside_the_paper", **cells)


def _boundary_section(results: Mapping[str, Any]) -> list[str]:
    b = results["boundary"].get("geometric")
    lines = ["", _text("boundary_heading"), ""]
    if not b:
        return lines + [_text("boundary_not_run")]
    lines.append(_text("boundary", boundary=boundary_text(b)))
    fail = results["traces"]["failure"]
    for name, t in (("Fig. 5 episode", results["traces"]["fig5"]), ("first failed episode", fail)):
        if not t:
            continue
        lf = t["first_step_contact_s"].get("front_left")
        left_front = (
            _text("left_front_never")
            if lf is None
            else _text(
                "left_front_touched",
                time=f"{lf:.1f}",
                roll=f"{t['roll_at_left_front_contact_deg']:.1f}",
                max_before=f"{t['max_abs_roll_before_left_front_contact_deg']:.1f}",
            )
        )
        lines.append(
            _text(
                "traced_episode",
                name=name,
                approach=f"{t['approach_deg']:.0f}",
                seed=t["seed_index"],
                speed=f"{t['speed_mps']:.2f}",
                end_reason=t["end_reason"],
                left_front=left_front,
                max_roll=f"{t['max_abs_roll_deg']:.1f}",
            )
        )
    if fail:
        loads = fail["end_loads_n"]
        parts = [
            f"{p.replace('_', ' ')} {where} {n:.0f} N"
            for p in PARTS
            for where, n in loads[p].items()
            if n > _LOAD_SHOWN_N
        ]
        lines.append(_text("how_it_fails", max_roll=f"{fail['max_abs_roll_deg']:.0f}", loads="; ".join(parts)))
    return lines


def _per_case_section(results: Mapping[str, Any], summaries: Summaries) -> str:
    labels = {k: v["label"] for k, v in results["variants"].items()}
    keys = ["geometric", "synced", "horizon_0.30", "joint_plane"]
    return _text(
        "per_case",
        step_table=_case_table("step_approach", summaries, keys, labels, "approach", "{:.0f} deg"),
        corridor_table=_case_table(
            "corridor_wall", summaries, keys + ["fixed_level", "fixed_raised"], labels, "corridor", "{}"
        ),
        corridor_widths=_corridor_widths_text(summaries.get("geometric", {}).get("corridor_wall", [])),
        corridors=OUTPUT_FILES["corridors"],
        slope_table=_case_table("slope_side", summaries, keys[:2], labels, "incline", "{:.0f} deg"),
        irregular_table=_case_table("irregular_side_steps", summaries, keys[:2], labels, "tallest block", "{:.2f} m"),
    )


def _figures_section(results: Mapping[str, Any]) -> list[str]:
    lines = ["", _text("figures", fig5=OUTPUT_FILES["fig5"], sweep=OUTPUT_FILES["sweep"])]
    if results["traces"]["failure"]:
        lines += [
            "",
            _text("failure_figures", failure_frames=OUTPUT_FILES["failure_frames"], failure=OUTPUT_FILES["failure"]),
        ]
    return lines


def _diagnosis_section(results: Mapping[str, Any], summaries: Summaries) -> list[str]:
    variants = results["variants"]
    if not any(v["group"] != "main" for v in variants.values()):
        return ["", _text("diagnoses_not_run")]
    lines = ["", _text("diagnoses_heading"), ""]
    lines += _readings_lines(variants, summaries)
    lines += _roll_lines(results, variants, summaries)
    lines += _physics_lines(variants, summaries)
    lines += _irregular_lines(variants, summaries)
    lines += _corridor_lines(results, variants, summaries)
    return lines


def _readings_lines(variants: Mapping[str, Any], summaries: Summaries) -> list[str]:
    rows = []
    for key in ("geometric", "horizon_0.30", "joint_plane"):
        if key not in variants:
            continue
        row = [variants[key]["label"]]
        for lo, hi in ((0, 10), (15, 40), (45, 60)):
            row.append(_cell([c for c in _variant_cases(summaries, key, "step_approach") if lo <= c.value <= hi]))
        row.append(_contacts_text(_variant_cases(summaries, key, "corridor_wall")))
        rows.append("| " + " | ".join(row) + " |")
    return [_text("readings", rows="\n".join(rows)), ""]


def _roll_lines(results: Mapping[str, Any], variants: Mapping[str, Any], summaries: Summaries) -> list[str]:
    if "level_roll" not in variants:
        return []
    angles = _ROLL_ANGLES_DEG
    rows = []
    for key in ("geometric", "level_roll", "synced"):
        if key in variants:
            cells = [_cell(_variant_cases(summaries, key, "step_approach", [a])) for a in angles]
            rows.append(
                f"| {variants[key]['label']} | "
                + " | ".join(cells)
                + f" | {_max_roll(variants[key], 'step_', angles):.0f} deg |"
            )
    g_ok, g_n = _ok_n(_variant_cases(summaries, "geometric", "step_approach", angles))
    l_ok, l_n = _ok_n(_variant_cases(summaries, "level_roll", "step_approach", angles))
    columns = _columns(angles, "{:.0f} deg", extra=1)
    lines = [
        _text(
            "roll_target",
            angle_columns=columns["columns"],
            angle_rules=columns["rules"],
            rows="\n".join(rows),
            level_ok=l_ok,
            level_n=l_n,
            ours_ok=g_ok,
            ours_n=g_n,
            level_roll=f"{_max_roll(variants['level_roll'], 'step_', angles):.0f}",
            ours_roll=f"{_max_roll(variants['geometric'], 'step_', angles):.0f}",
        )
    ]
    fail = results["traces"]["failure"]
    if fail:
        lines.append(_text("roll_target_ending", max_roll=f"{fail['max_abs_roll_deg']:.0f}"))
    return lines + [""]


def _physics_lines(variants: Mapping[str, Any], summaries: Summaries) -> list[str]:
    physics = [k for k, v in variants.items() if v["group"] == "physics"]
    if not physics:
        return []
    angles = BOUNDARY_ANGLES_DEG
    rows = []
    for key in ["geometric"] + physics:
        cases = _variant_cases(summaries, key, "step_approach", angles)
        cells = [_cell([c for c in cases if math.isclose(c.value, a)]) for a in angles]
        label = _text("physics_defaults_label") if key == "geometric" else variants[key]["label"]
        rows.append(f"| {label} | " + " | ".join(cells) + f" | {_max_roll(variants[key], 'step_', angles):.0f} deg |")

    def at(key: str) -> str:
        ok, n = _ok_n(_variant_cases(summaries, key, "step_approach", angles))
        return f"{ok}/{n}"

    def successes(key: str) -> int:
        return _ok_n(_variant_cases(summaries, key, "step_approach", angles))[0]

    biggest = max(physics, key=lambda k: abs(successes(k) - successes("geometric")))
    text = [
        _text("physics_largest_change", label=variants[biggest]["label"], changed=at(biggest), ours=at("geometric"))
    ]
    if "mu_0.6" in variants and "mu_1.0" in variants:
        text.append(_text("physics_friction", mu_0_6=at("mu_0.6"), mu_0_8=at("geometric"), mu_1_0=at("mu_1.0")))
    if "com_0.10" in variants:
        text.append(
            _text(
                "physics_centre_of_mass",
                tips=_reason_count(_variant_cases(summaries, "com_0.10", "step_approach", angles), "tipped_over"),
                ours_tips=_reason_count(_variant_cases(summaries, "geometric", "step_approach", angles), "tipped_over"),
            )
        )
    columns = _columns(angles, "{:.0f} deg", extra=1)
    physics_table = _text(
        "physics",
        angles=", ".join(f"{a:.0f}" for a in angles),
        angle_columns=columns["columns"],
        angle_rules=columns["rules"],
        rows="\n".join(rows),
    )
    return [physics_table, "", " ".join(text), ""]


def _irregular_lines(variants: Mapping[str, Any], summaries: Summaries) -> list[str]:
    keys = [
        k
        for k in ("geometric", "synced", "first_hull", "mu_1.0")
        if _variant_cases(summaries, k, "irregular_side_steps")
    ]
    if len(keys) < 3:
        return []
    heights = IRREGULAR_HEIGHTS_M
    rows = []
    for key in keys:
        cells = [_cell(_variant_cases(summaries, key, "irregular_side_steps", [h])) for h in heights]
        rows.append(f"| {variants[key]['label']} | " + " | ".join(cells) + " |")
    g = _ok_n(_variant_cases(summaries, "geometric", "irregular_side_steps"))
    h = _ok_n(_variant_cases(summaries, "first_hull", "irregular_side_steps"))
    columns = _columns(heights, "{:.2f} m")
    return [
        _text(
            "irregular",
            height_columns=columns["columns"],
            height_rules=columns["rules"],
            rows="\n".join(rows),
            hull_ok=h[0],
            hull_n=h[1],
            ours_ok=g[0],
            ours_n=g[1],
        ),
        "",
    ]


def _corridor_lines(results: Mapping[str, Any], variants: Mapping[str, Any], summaries: Summaries) -> list[str]:
    keys = [
        k
        for k in ("geometric", "synced", "horizon_0.30", "joint_plane", "fixed_level", "fixed_raised")
        if _variant_cases(summaries, k, "corridor_wall")
    ]
    rows = []
    for key in keys:
        cases = _variant_cases(summaries, key, "corridor_wall")
        rows.append(f"| {variants[key]['label']} | {_k_of_n(cases)} | {_contacts_text(cases)} |")
    lines = [_text("corridor", rows="\n".join(rows))]
    yaw = results.get("yaw_tracking") or []
    if yaw:
        reached = ", ".join(
            _text(
                "corridor_yaw_reached",
                percent=f"{100 * y['fraction']:.0f}",
                flipper=f"{y['flipper_deg']:.0f}",
                open=f"{100 * y.get('fraction_open', float('nan')):.0f}",
            )
            for y in yaw
        )
        lines += [
            "",
            _text("corridor_yaw", v=yaw[0]["command_v_mps"], omega=yaw[0]["command_omega_radps"], reached=reached),
        ]
    return lines + [""]


def _corridor_widths_text(reference: Sequence[CaseSummary], turn_deg: float = 90.0) -> str:
    """The reference's contacts at ``turn_deg`` turns by width, the width from which it touches no
    wall, and the geometry that explains the narrower ones."""
    from crawler_gym.robot.spec import DEFAULT_SPEC
    from crawler_gym.terrain.limits import corner_min_width_m, footprint_m, turn_in_place_width_m
    from evaluate.paper_study.suite import cases

    if not reference:
        return ""
    turns = {stem: terrain["turn_deg"] for stem, _, terrain in cases()["corridor_wall"]}
    by_width: dict[float, list[CaseSummary]] = {}
    for c in reference:
        if math.isclose(turns[c.case], turn_deg):
            by_width.setdefault(c.value, []).append(c)
    widths = sorted(by_width)
    parts = []
    for w in widths:
        contacts = [x for c in by_width[w] for x in c.contacts]
        ok, n = sum(c.successes for c in by_width[w]), sum(c.n for c in by_width[w])
        parts.append(f"{w:.2f} m: {ok}/{n} reached, contacts {'/'.join(map(str, contacts))}")
    clean = [
        w for i, w in enumerate(widths) if all(x == 0 for v in widths[i:] for c in by_width[v] for x in c.contacts)
    ]
    full = DEFAULT_SPEC.full_width_m
    free = (
        f"It touches no wall from {clean[0]:.2f} m ({clean[0] / full:.1f} x its full width) up."
        if clean
        else f"It touches a wall at every width up to {widths[-1]:.2f} m."
    )
    ratio = lambda w: f"{w:.2f} m ({w / full:.2f} x)"  # noqa: E731
    return _text(
        "corridor_widths",
        turn=f"{turn_deg:.0f}",
        full_width=f"{full:.2f}",
        by_width="; ".join(parts),
        free=free,
        level_length=f"{footprint_m(DEFAULT_SPEC)[0]:.2f}",
        level_corner=ratio(corner_min_width_m(DEFAULT_SPEC, turn_deg, "level")),
        level_in_place=ratio(turn_in_place_width_m(DEFAULT_SPEC, "level")),
        raised_corner=ratio(corner_min_width_m(DEFAULT_SPEC, turn_deg)),
        raised_in_place=ratio(turn_in_place_width_m(DEFAULT_SPEC)),
    )
