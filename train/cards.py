"""Turn training run folders into a committed baseline: small model files, a training curve and a
model card (``python -m train.cards --name ppo --runs runs/ppo-...-s0 ...``).

A ``comparisons.yml`` in the baseline's folder (``{section title: {validation results name: what
it is}}``) adds tables of training variants (an encoder, a curriculum) on the validation suite.

``--card-only`` rewrites just the card of a committed baseline from its own ``seed*/`` files (after
new evaluation results, say), leaving the models, whose hashes key the evaluation cache, untouched.

The models are re-saved with a fresh optimizer (Adam's moment estimates are two thirds of a zip
and are not needed to evaluate or fine-tune), so each is about a third of the run's ``model.zip``.
A seed already exported from the same training (its ``summary.json`` unchanged) is not re-saved:
a zip's bytes change with every save, and evaluations already run on it would be cached in vain.
Each seed keeps the points of the card's curves (``curves.csv``: tag, step, value), so the curves can
be redrawn from the committed files; the run's full TensorBoard log stays in its run folder.
"""

from __future__ import annotations

import argparse
import csv
import io
import json
import os
import platform
import shutil
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from crawler_gym.usage import import_extra

CURVE_TAGS = (
    ("crawler/success_rate", "training success rate"),
    ("crawler/progress", "training progress (course fraction)"),
    ("eval/mean_reward", "validation return"),
)
RUN_FILES = ("vecnormalize.pkl", "config.yml", "args.yml", "summary.json", "segments.json", "evaluations.npz")
EXPERIMENTS_DIR = "train/experiments"  # the baselines' training configs, beside this module
CURVES_FILE = "curves.csv"  # each seed's points of the CURVE_TAGS, in place of its TensorBoard events (MBs a seed)


def export_model(run_dir: Path, out_dir: Path) -> Path:
    """Copy a run's model without its optimizer state, plus the files needed to load and reproduce it."""
    from crawler_gym.training.config import algorithm_class

    exported, summary = out_dir / "model.zip", out_dir / "summary.json"
    if exported.exists() and summary.exists() and summary.read_bytes() == (run_dir / "summary.json").read_bytes():
        return exported  # this training's export is there already; re-saving would change the zip's hash
    args = yaml.safe_load((run_dir / "args.yml").read_text())
    cls = algorithm_class(args["algo"])  # an SB3 BaseAlgorithm subclass
    model = cls.load(run_dir / "model.zip", device="cpu")
    for name in ("policy", "actor", "critic"):
        module = getattr(model, name, None)
        optimizer = getattr(module, "optimizer", None)
        if optimizer is not None:
            optimizer.state.clear()
    if (
        out_dir.exists()
    ):  # another training's export: none of its files (TensorBoard events included) may stay beside this one's
        shutil.rmtree(out_dir)
    out_dir.mkdir(parents=True)
    model.save(out_dir / "model.zip")
    for name in RUN_FILES:
        if (run_dir / name).exists():
            shutil.copy2(run_dir / name, out_dir / name)
    write_curves(read_scalars(run_dir), out_dir / CURVES_FILE)
    return exported


def read_scalars(run_dir: Path) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """TensorBoard scalars of a run: tag -> (steps, values)."""
    event_processing = import_extra(
        "tensorboard.backend.event_processing.event_accumulator", "reading TensorBoard logs"
    )
    EventAccumulator = event_processing.EventAccumulator

    out: dict[str, tuple[list, list]] = {}
    for event_file in sorted((run_dir / "tb").rglob("events.out.tfevents.*")):
        acc = EventAccumulator(str(event_file), size_guidance={"scalars": 0})
        acc.Reload()
        for tag in acc.Tags()["scalars"]:
            steps, values = out.setdefault(tag, ([], []))
            for event in acc.Scalars(tag):
                steps.append(event.step)
                values.append(event.value)
    return {tag: (np.asarray(s), np.asarray(v)) for tag, (s, v) in out.items()}


def write_curves(scalars: dict[str, tuple[np.ndarray, np.ndarray]], path: Path) -> Path:
    """The card's curves (:data:`CURVE_TAGS`) of one run as CSV rows ``tag,step,value``.

    TensorBoard stores scalars as float32; each value is written as the shortest text that reads
    back to the same float32, so :func:`read_curves` returns exactly what :func:`read_scalars` did.
    """
    out = io.StringIO()
    writer = csv.writer(out, lineterminator="\n")
    writer.writerow(("tag", "step", "value"))
    for tag, _ in CURVE_TAGS:
        steps, values = scalars.get(tag, ((), ()))
        for step, value in zip(steps, values):
            if float(np.float32(value)) != float(value):
                raise ValueError(f"{tag} at step {step}: {value!r} is not a float32, as a TensorBoard scalar is")
            writer.writerow((tag, int(step), str(np.float32(value))))
    path.write_text(out.getvalue())
    return path


def read_curves(path: Path) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """A seed's ``curves.csv`` as :func:`read_scalars` gives its TensorBoard log: tag -> (steps, values)."""
    out: dict[str, tuple[list, list]] = {}
    with path.open(newline="") as handle:
        rows = csv.reader(handle)
        if next(rows, None) != ["tag", "step", "value"]:
            raise ValueError(f"{path}: expected the header row 'tag,step,value'")
        for tag, step, value in rows:
            steps, values = out.setdefault(tag, ([], []))
            steps.append(int(step))
            values.append(float(np.float32(value)))
    return {tag: (np.asarray(s), np.asarray(v)) for tag, (s, v) in out.items()}


def seed_curves(seed_dir: Path) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """A committed seed's curves: its ``curves.csv``, or its TensorBoard log (a seed exported before the CSV)."""
    path = seed_dir / CURVES_FILE
    return read_curves(path) if path.exists() else read_scalars(seed_dir)


def _ema(values: np.ndarray, weight: float = 0.8) -> np.ndarray:
    """TensorBoard-style exponential smoothing (the raw values are drawn faintly beside it)."""
    out = np.empty(len(values))
    acc = values[0] if len(values) else 0.0
    for i, v in enumerate(values):
        acc = weight * acc + (1 - weight) * v
        out[i] = acc
    return out


def plot_curves(runs: dict[str, dict[str, tuple[np.ndarray, np.ndarray]]], title: str, path: Path) -> Path:
    Figure = import_extra("matplotlib.figure", "the training curve").Figure
    fig = Figure(figsize=(11, 3.2), dpi=110)
    axes = fig.subplots(1, len(CURVE_TAGS))
    for ax, (tag, label) in zip(axes, CURVE_TAGS):
        for i, (seed, scalars) in enumerate(runs.items()):
            if tag in scalars:
                steps, values = scalars[tag]
                color = f"C{i}"
                ax.plot(steps, values, color=color, lw=0.6, alpha=0.3)
                ax.plot(steps, _ema(values), color=color, lw=1.6, label=seed)
        ax.set_title(label, fontsize=10)
        ax.set_xlabel("env steps")
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8)
    fig.suptitle(title, fontsize=11)
    fig.tight_layout()
    fig.savefig(path)
    return path


def _card(
    name: str,
    runs: list[Path],
    exported: list[Path],
    curve: Path,
    results: dict[str, Any] | None,
    comparisons: list[str] | None = None,
) -> str:
    """The card's text; ``runs`` are folders holding each seed's ``args.yml`` and ``summary.json``."""
    args = [yaml.safe_load((r / "args.yml").read_text()) for r in runs]
    summaries = [json.loads((r / "summary.json").read_text()) for r in runs]
    first = args[0]
    config_file = shown_path(first.get("config_path") or f"crawler_gym/data/train/{first['algo']}.yml")
    lines = [
        f"# {name}: {first['algo'].upper()} ({first['action_mode']} actions) on {first['env_id']}",
        "",
        "## How it was made",
        "```bash",
        *(command for run, a in zip(runs, args) for command in train_commands(run, a)),
        f"python -m train.cards --name {name} --runs "
        + " ".join(shown_path(a.get("run_dir") or f"runs/{run_name(a)}") for a in args),
        "```",
        f"Hyperparameters: `seed*/config.yml` (from `{config_file}`); the files beside each model "
        "are what `crawler-gym eval` needs to load it (normalisation, action mode).",
        "",
        "| seed | env steps | wall time | env steps/s | model |",
        "|---|---|---|---|---|",
        *(
            f"| {a['seed']} | {s['timesteps']:,} | {s['wall_s'] / 60:.1f} min | {s['env_steps_per_s']:.0f} | "
            f"`{m.parent.name}/{m.name}` |"
            for a, s, m in zip(args, summaries, exported)
        ),
        "",
        *training_code_lines(runs),
        f"Hardware: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, no GPU "
        f"(the machine was shared with other jobs, so wall times are upper bounds); Python {platform.python_version()}.",
        "",
        "## Training curves",
        f"![training curves]({curve.name})",
        "",
        f"The curves' points: each seed's `{CURVES_FILE}`. Every scalar of these runs, SB3's and the env's (success, "
        "tip-over and flipper-collision rates, progress, each reward term): `tensorboard --logdir <run folder>/tb` "
        "for the run folders above (not committed).",
        "",
        "## Evaluation",
    ]
    if results is None:
        lines.append(
            "Not evaluated yet: `crawler-gym eval --policy <each model.zip> --name " + name + " --suite standard`."
        )
    else:
        lines += results["lines"]
    if comparisons:
        lines += ["", *comparisons]
    return "\n".join(lines) + "\n"


def _comparisons(out: Path) -> list[str] | None:
    """The card's validation comparisons named in ``out/comparisons.yml`` (sections: title -> {results name: what it is})."""
    path = out / COMPARISONS_FILE
    if not path.exists():
        return None
    sections = yaml.safe_load(path.read_text())
    return [line for title, variants in sections.items() for line in comparison_lines(title, variants)]


VALIDATION_DIR = Path(
    "evaluate/validation"
)  # committed validation results (`crawler-gym eval --suite validation --out evaluate/validation`); the leaderboard never reads them
COMPARISONS_FILE = "comparisons.yml"  # baselines/<name>/: the design choices its card compares on validation


def comparison_lines(title: str, variants: dict[str, str], validation_dir: Path = VALIDATION_DIR) -> list[str]:
    """A card section comparing training variants on the validation suite with the reference:
    ``variants`` maps each results name (``<name>__validation.json``) to what it is. The headline
    counts every cell, as the leaderboard's does.

    The reference row ran under the variants' code fingerprint: a residual variant's actions are
    added to the reference's, so a changed controller would change both sides. The reference's
    validation file under earlier code is kept as ``geometric-code-<fingerprint>__validation.json``
    when the current one has moved on."""
    from crawler_gym.evaluation import ranking
    from crawler_gym.evaluation.leaderboard import REFERENCE_POLICY
    from crawler_gym.evaluation.results import read_results
    from crawler_gym.evaluation.stats import wilson_interval

    results = {}
    for name in variants:
        path = validation_dir / f"{name}__validation.json"
        if not path.exists():
            raise FileNotFoundError(
                f"{path} is missing: crawler-gym eval --policy <its model> --name {name} --suite validation --out {validation_dir}"
            )
        results[name] = read_results(path)
    codes = {name: str(r.metadata.get("code_fingerprint", "unknown")) for name, r in results.items()}
    if len(set(codes.values())) != 1:
        raise ValueError(
            f"section {title!r}: its variants ran under different code fingerprints {codes}; compare variants of one code"
        )
    code = next(iter(codes.values()))
    records = {
        REFERENCE_POLICY: reference_validation(code, validation_dir).records,
        **{n: r.records for n, r in results.items()},
    }
    rows = {r.policy: r for r in ranking.ranking_rows(records, REFERENCE_POLICY)}
    headings = ["variant", "policy", "success, all episodes [CI]", *ranking.readme_headings(REFERENCE_POLICY)]
    lines = [f"## {title}", "", "| " + " | ".join(headings) + " |", "|" + "|".join("---" for _ in headings) + "|"]
    for name, what in {REFERENCE_POLICY: "the reference controller", **variants}.items():
        share = ranking.format_share(
            wilson_interval(sum(r.success for r in records[name]), len(records[name])), unit=" %"
        )
        lines.append(f"| {what} | `{name}` | {share} | " + " | ".join(ranking.readme_cells(rows[name])) + " |")
    cells = next(iter(rows.values())).headline
    return lines + [
        "",
        f"Validation suite (validation split, `{validation_dir}`), {len(records[REFERENCE_POLICY])} episodes a row, "
        f"every row under code fingerprint `{code}`; the headline counts its {cells.cells} cells; costs over the successes.",
        "",
    ]


def reference_validation(code: str, validation_dir: Path = VALIDATION_DIR) -> Any:
    """The reference's validation results that ran under code fingerprint ``code``: the current file,
    or the one kept from that code (``geometric-code-<code>__validation.json``)."""
    from crawler_gym.evaluation.leaderboard import REFERENCE_POLICY
    from crawler_gym.evaluation.results import read_results

    candidates = [
        validation_dir / f"{REFERENCE_POLICY}__validation.json",
        validation_dir / f"{REFERENCE_POLICY}-code-{code}__validation.json",
    ]
    for path in candidates:
        if path.exists():
            found = read_results(path)
            if found.metadata.get("code_fingerprint") == code:
                return found
    raise FileNotFoundError(
        f"no validation results of {REFERENCE_POLICY!r} under code fingerprint {code!r} in {validation_dir} "
        f"(looked at {[p.name for p in candidates]}): run `crawler-gym eval --policy {REFERENCE_POLICY} --suite validation` "
        "at that code, or re-run the variants at the current code"
    )


def evaluation_lines(
    name: str, results_dir: Path = Path("evaluate/results"), validation_dir: Path = VALIDATION_DIR
) -> dict[str, Any] | None:
    """The card's evaluation section on the benchmark's protocol: this baseline's leaderboard rows
    (standard: the headline over every cell, its difference to the reference and the
    costs; robustness when run) beside the reference's, and its validation results when present."""
    from crawler_gym.evaluation import ranking
    from crawler_gym.evaluation.leaderboard import (
        REFERENCE_POLICY,
        compute_rows,
        load_results_dir,
        ranked_results,
        render_rows,
    )
    from evaluate.board import robustness

    path = results_dir / f"{name}__standard.json"
    if not path.exists():
        return None
    ranked = ranked_results(load_results_dir(results_dir))
    standard = [r for r in ranked if r.suite == "standard"]
    rows, _ = compute_rows(standard)
    shown = [r for r in rows if r.policy == name] + [r for r in rows if r.kind == "reference"]
    lines = [
        f"Standard suite (test split), from `{path}`, with the reference controller's row:",
        "",
        *render_rows(shown),
        "",
    ]
    by_policy = {r.policy: r.records for r in standard if r.records}
    reference = REFERENCE_POLICY if REFERENCE_POLICY in by_policy else None
    headline = {r.policy: r for r in ranking.ranking_rows(by_policy, reference)}
    lines += [
        "| policy | " + " | ".join(ranking.readme_headings(reference)) + " |",
        "|---|" + "|".join("---" for _ in ranking.readme_headings(reference)) + "|",
    ]
    lines += [
        f"| {p} | " + " | ".join(ranking.readme_cells(headline[p])) + " |" for p in (name, reference) if p in headline
    ]
    lines += [
        "",
        "Headline: family-weighted success over every cell of the suite (docs/benchmark.md); "
        "costs: means over the successful episodes.",
    ]
    if shown and shown[0].improvement is not None and reference:
        lines += ["", f"Probability of improvement over `{reference}` per cell (rliable): {shown[0].improvement:.2f}."]
    robust = {r.policy: r.records for r in ranked if r.suite == "robustness" and r.policy in (name, reference)}
    if name in robust:
        lines += ["", *robustness.render_robustness(robust, "robustness")]
    validation = validation_dir / f"{name}__validation.json"
    if validation.exists():
        from crawler_gym.evaluation.results import read_results
        from crawler_gym.evaluation.stats import wilson_interval

        records = read_results(validation).records
        families = list(dict.fromkeys(r.family for r in records))
        cells = [
            f"{sum(r.success for r in records if r.family == f)}/{sum(r.family == f for r in records)}"
            for f in families
        ]
        total = wilson_interval(sum(r.success for r in records), len(records))
        lines += [
            "",
            f"Validation suite (validation split, `{validation}`): {100 * total.estimate:.1f} % "
            f"[{100 * total.low:.1f}, {100 * total.high:.1f}] of {len(records)} episodes; "
            + ", ".join(f"{f} {c}" for f, c in zip(families, cells))
            + ".",
        ]
    return {"lines": lines}


def training_code_lines(runs: list[Path]) -> list[str]:
    """The card's line naming the code the seeds trained on (``segments.json``; none for runs from
    before the ledger recorded it): the leaderboard's rows name the code they ran under, and a
    residual agent learned against the reference controller of its training code."""
    from crawler_gym.training.ledger import read_segments

    segments = [s for run in runs for s in read_segments(run)]
    if not segments or any("code_fingerprint" not in s for s in segments):
        return []
    commits: dict[str, list[str]] = {}
    for segment in segments:  # one fingerprint, once, with every commit that trained under it
        listed = commits.setdefault(segment["code_fingerprint"], [])
        if (commit := segment.get("git_commit", "unknown")) not in listed:
            listed.append(commit)
    codes = [
        f"`{code}` ({'commit' if len(c) == 1 else 'commits'} {', '.join(c)})" for code, c in sorted(commits.items())
    ]
    return [
        f"Trained on code fingerprint {', '.join(codes)} (the hash of the episode code: "
        "`crawler_gym.evaluation.fingerprint.code_fingerprint`).",
        "",
    ]


def train_commands(run_dir: Path, args: dict[str, Any]) -> list[str]:
    """The commands that trained a run: the first, then one per resume (``segments.json``), each with
    the steps it took the run to, since a run cut short resumes from a checkpoint."""
    from crawler_gym.training.ledger import read_segments

    segments = read_segments(run_dir)
    if len(segments) < 2:
        return [_train_command(args)]
    return [f"{_train_command(s['args'])}  # steps {s['from_steps']:,} to {s['to_steps']:,}" for s in segments]


def _train_command(a: dict[str, Any]) -> str:
    command = (
        f"crawler-gym train --algo {a['algo']} --env {a['env_id']} --action-mode {a['action_mode']} "
        f"--seed {a['seed']} --timesteps {a['timesteps']} --eval-freq {a['eval_freq']} --eval-episodes {a['eval_episodes']}"
    )
    if a.get("curriculum"):
        command += " --curriculum"
    if (a.get("update_threads") or 1) > 1:  # speed only, but the card's wall times depend on it
        command += f" --update-threads {a['update_threads']}"
    if a.get("workers"):  # the same
        command += f" --workers {a['workers']}"
    for flag, key in (("--config", "config_path"), ("--run-dir", "run_dir"), ("--resume", "resume")):
        if a.get(key):
            command += f" {flag} {shown_path(a[key])}"
    return command


def shown_path(path: str | Path) -> str:
    """A path of a training command as a user of the repository types it: an experiment config
    (``train/experiments/...``, where a run before it moved recorded ``crawler_gym/data/train/experiments/``)
    and a default config of the package (``crawler_gym/data/train/...``) from the checkout's root on,
    wherever the checkout that trained it was, and any other path under the working directory relative to it."""
    path = Path(path)
    parts = path.parts
    for i in range(len(parts) - 1):
        if parts[i : i + 2] == ("train", "experiments") and (i == 0 or parts[i - 1] != "data"):
            return Path(*parts[i:]).as_posix()
        if parts[i : i + 4] == ("crawler_gym", "data", "train", "experiments"):
            return Path(EXPERIMENTS_DIR, *parts[i + 4 :]).as_posix()
    if path.is_absolute() and "crawler_gym" in parts:
        inside = len(parts) - 1 - parts[::-1].index("crawler_gym")
        if parts[inside + 1 : inside + 3] == ("data", "train"):
            return Path(*parts[inside:]).as_posix()
    if path.is_absolute():
        try:
            return path.relative_to(Path.cwd()).as_posix()
        except ValueError:
            pass
    return path.as_posix()


def run_name(args: dict[str, Any]) -> str:
    """The folder ``crawler-gym train`` gives a run (``runs/<algo>-<action mode>-<env>-s<seed>``)."""
    return f"{args['algo']}-{args['action_mode']}-{args['env_id']}-s{args['seed']}"


def refresh_card(name: str, out_root: Path = Path("baselines")) -> Path:
    """Rewrite ``out_root/name/MODEL_CARD.md`` (and its curves, from each seed's ``curves.csv``) from the
    committed ``seed*/`` folders; models untouched."""
    out = out_root / name
    seeds = sorted(p for p in out.glob("seed*") if (p / "args.yml").exists() and (p / "model.zip").exists())
    if not seeds:
        raise FileNotFoundError(f"no seed*/ folders with args.yml and model.zip under {out}")
    if any((s / CURVES_FILE).exists() or (s / "tb").is_dir() for s in seeds):
        plot_curves({s.name: seed_curves(s) for s in seeds}, name, out / "curves.png")
    card = out / "MODEL_CARD.md"
    card.write_text(
        _card(
            name, seeds, [s / "model.zip" for s in seeds], out / "curves.png", evaluation_lines(name), _comparisons(out)
        )
    )
    return card


def build(name: str, runs: list[Path], out_root: Path = Path("baselines")) -> Path:
    out = out_root / name
    exported = [
        export_model(run, out / f"seed{yaml.safe_load((run / 'args.yml').read_text())['seed']}") for run in runs
    ]
    curve = plot_curves({run.name.rsplit("-", 1)[-1]: read_scalars(run) for run in runs}, name, out / "curves.png")
    card = out / "MODEL_CARD.md"
    card.write_text(_card(name, runs, exported, curve, evaluation_lines(name), _comparisons(out)))
    return card


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m train.cards", description=__doc__)
    parser.add_argument("--name", required=True, help="baseline name, e.g. ppo or residual-ppo")
    parser.add_argument("--runs", nargs="+", type=Path, help="run folders, one per seed")
    parser.add_argument("--out", type=Path, default=Path("baselines"))
    parser.add_argument("--card-only", action="store_true", help="rewrite only the card of a committed baseline")
    args = parser.parse_args(argv)
    if args.card_only:
        print(refresh_card(args.name, args.out))
        return 0
    if not args.runs:
        parser.error("--runs is required unless --card-only is given")
    print(build(args.name, args.runs, args.out))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
