"""Evaluate a policy on a suite of held-out levels: prints a table, writes results JSON and plots.

Examples:
  crawler-gym eval                                     # geometric controller on the smoke suite
  crawler-gym eval --policy fixed --suite standard --workers 2
  crawler-gym eval --policy runs/ppo-s0/model.zip --policy runs/ppo-s1/model.zip --name ppo
  crawler-gym eval --policy my_pkg.agents:make_policy --suite path/to/suite.yaml
  RAY_ADDRESS=10.0.0.5:6379 crawler-gym eval --suite standard --backend ray   # on a Ray cluster

--policy takes geometric, fixed, synced, random, residual-random, a Stable-Baselines3 .zip (the algorithm is read
from it; a crawler-gym train or rl-zoo run's normalisation and env settings beside it are used;
repeat --policy for several training seeds of one agent) or package.module:factory.
Loading an SB3 zip unpickles code stored in it: only evaluate model files you trust.
Without --name, a model is named by its run folder (runs/ppo-s0/model.zip -> ppo-s0; seeds ppo-s0,
ppo-s1 -> ppo), so two runs never share a results file.
"""

from __future__ import annotations

import argparse
import json
import math
import shlex
import sys
from pathlib import Path
from typing import Any

from crawler_gym.evaluation.backends import BACKEND_NAMES
from crawler_gym.evaluation.user_cache import CACHE_ENV_VAR, episode_cache_dir
from crawler_gym.usage import UsageError, import_extra, json_object, writable_dir


def add_episode_run_arguments(parser: argparse.ArgumentParser) -> None:
    """How episodes run (workers, cache, progress): shared by ``crawler-gym eval`` and ``paper``."""
    parser.add_argument(
        "--workers", type=int, default=None, help="worker processes (default: all cores; 1 = in process)"
    )
    parser.add_argument(
        "--cache-dir",
        default=str(episode_cache_dir()),
        help=f"per-episode cache keyed by the code, so a re-run resumes (default: %(default)s; "
        f"${CACHE_ENV_VAR} moves it to ${CACHE_ENV_VAR}/episodes)",
    )
    parser.add_argument("--no-cache", action="store_true", help="run every episode again, keep no cache")
    parser.add_argument("--no-progress", action="store_true", help="no progress bars")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The ``crawler-gym eval`` options (outputs default to the untracked ``runs/eval/``)."""
    parser.add_argument(
        "--policy",
        action="append",
        default=None,
        metavar="P",
        help="policy spec (default geometric); repeat for several runs (training seeds) of one policy",
    )
    parser.add_argument(
        "--suite", default="smoke", help="smoke | standard | validation | robustness | paper | path to a suite .yaml"
    )
    parser.add_argument(
        "--out",
        default="runs/eval/results",
        help="folder for <policy>__<suite>.json (`crawler-gym leaderboard` ranks such files)",
    )
    parser.add_argument("--plots-dir", default="runs/eval/plots", help="folder for the PNG plots")
    parser.add_argument("--no-plots", action="store_true", help="do not draw plots")
    parser.add_argument(
        "--name",
        default=None,
        help="the policy's name in results and leaderboard (default: a model's run folder, e.g. "
        "ppo-residual-CrawlerMixed-v0-s0 for its model.zip; with several --policy their common part)",
    )
    parser.add_argument(
        "--kind",
        choices=["reference", "baseline", "agent"],
        default=None,
        help="leaderboard kind (default: reference for geometric, baseline for fixed/synced/random, else agent)",
    )
    parser.add_argument(
        "--runs",
        type=int,
        nargs="+",
        default=None,
        help="run ids (training seeds) of the --policy flags, default 0 1 ...",
    )
    parser.add_argument("--env", dest="env_id", default=None, help="evaluate only the suite's entries of this env id")
    parser.add_argument(
        "--env-label",
        default=None,
        help="the leaderboard's env column (default: the agent's training env or the suite's envs)",
    )
    parser.add_argument(
        "--env-kwargs",
        type=json_object,
        default=None,
        help='JSON of extra gym.make kwargs, e.g. \'{"action_mode": "residual"}\'',
    )
    parser.add_argument(
        "--backend",
        choices=BACKEND_NAMES,
        default="local",
        help="where episodes run: local worker processes, or a Ray cluster (RAY_ADDRESS; unset: a local "
        "Ray instance; --workers then caps the episodes in flight)",
    )
    add_episode_run_arguments(parser)


def _command_line(args: argparse.Namespace, specs: list[str]) -> str:
    parts = ["crawler-gym", "eval"]
    for spec in specs:
        parts += ["--policy", spec]
    parts += ["--suite", str(args.suite)]
    for flag, value in (("--env", args.env_id), ("--name", args.name)):
        if value:
            parts += [flag, str(value)]
    if args.env_kwargs:
        parts += ["--env-kwargs", json.dumps(args.env_kwargs)]
    if args.runs:
        parts += ["--runs", *map(str, args.runs)]
    return shlex.join(parts)


def _env_label(args: argparse.Namespace, specs: list[str], records: list[Any]) -> str:
    if args.env_label:
        return str(args.env_label)
    from crawler_gym.evaluation.policies import model_setup, policy_kind

    for spec in specs:
        # the settings were read (and checked) before the episodes: this cannot fail after them
        trained = model_setup(spec).trained_env_id if policy_kind(spec) == "sb3" else None
        if trained:
            return f"trained on {trained.rpartition(':')[2]}"
    envs = list(dict.fromkeys(r.env_id for r in records))
    return envs[0] if len(envs) == 1 else f"{len(envs)} envs"


def _refuse_to_replace_another_policy(path: Path, specs: list[str]) -> None:
    """A results file of the same name made from other specs is another policy's: keep it (before any episode)."""
    import os

    try:
        previous = json.loads(path.read_text()).get("metadata", {}).get("policy_specs")
    except (OSError, ValueError, AttributeError):
        return  # no file, or a broken one: nothing to keep
    if isinstance(previous, list) and [os.path.normpath(str(s)) for s in previous] != [
        os.path.normpath(s) for s in specs
    ]:
        raise UsageError(
            f"{path} holds the results of {previous}, not of {specs}: give --name to keep both, "
            "or delete the file to replace it"
        )


def format_table(summaries: list[Any]) -> str:
    """Plain-text table of family x difficulty summaries."""
    header = ("family", "difficulty", "episodes", "success [95 % CI]", "progress", "tip-overs", "collisions/ep", "ends")
    rows = [header]
    for s in summaries:
        ends = ", ".join(f"{k} {v}" for k, v in s.termination_counts.items())
        rows.append(
            (
                str(s.key.get("family", "all")),
                str(s.key.get("bucket", "all")),
                str(s.episodes),
                f"{100 * s.success.estimate:5.1f} % [{100 * s.success.low:4.1f}, {100 * s.success.high:5.1f}]",
                f"{s.mean_progress:.2f}",
                f"{100 * s.tip_over_rate:.0f} %",
                f"{s.mean_flipper_collisions:.2f}",
                ends,
            )
        )
    return _aligned(rows)


def _cost_mean(costs: dict[str, Any], name: str, digits: int, interval: bool = False, scale: float = 1.0) -> str:
    value = costs.get(name)
    if value is None:  # no successful episode reported it (an env without the key, an old record)
        return "n/a"
    m = value.mean
    if not interval:
        return f"{scale * m.estimate:.{digits}f}"
    return f"{scale * m.estimate:.{digits}f} [{scale * m.low:.{digits}f}, {scale * m.high:.{digits}f}]"


def format_cost_table(summaries: list[Any]) -> str:
    """Plain-text table of what success cost: means over each group's successful episodes
    (``GroupSummary.costs_of_success``), the per-metre ones with their 95 % bootstrap interval."""
    header = (
        "family",
        "successes",
        "energy J/m",
        "power W",
        "wall contact s/m",
        "collisions/m",
        "max roll / pitch over terrain deg",
        "rate RMS rad/s",
        "jerk RMS rad/s^3",
    )
    rows = [header]
    for s in summaries:
        c = s.costs_of_success
        attitude = " / ".join(
            _cost_mean(c, f"max_abs_{axis}_over_terrain_rad", 1, scale=180.0 / math.pi) for axis in ("roll", "pitch")
        )
        rows.append(
            (
                str(s.key.get("family", "all")),
                str(s.successes),
                _cost_mean(c, "energy_j_per_m", 1, interval=True),
                _cost_mean(c, "mean_flipper_power_w", 1),
                _cost_mean(c, "flipper_wall_contact_s_per_m", 3, interval=True),
                _cost_mean(c, "flipper_collisions_per_m", 3),
                attitude,
                _cost_mean(c, "rms_angular_rate_radps", 3),
                _cost_mean(c, "rms_flipper_jerk_radps3", 0),
            )
        )
    return _aligned(rows)


def _aligned(rows: list[tuple[str, ...]]) -> str:
    header = rows[0]
    widths = [max(len(r[i]) for r in rows) for i in range(len(header))]
    lines = ["  ".join(cell.ljust(w) for cell, w in zip(row, widths)).rstrip() for row in rows]
    lines.insert(1, "  ".join("-" * w for w in widths))
    return "\n".join(lines)


def run(args: argparse.Namespace) -> int:
    """Run the evaluation; a bad policy, suite or output raises before any episode runs."""
    from crawler_gym.evaluation.backends import BackendError
    from crawler_gym.evaluation.leaderboard import default_kind, make_metadata, results_path, write_results
    from crawler_gym.evaluation.metrics import aggregate
    from crawler_gym.evaluation.protocol import EvaluationError, EvaluationInterrupted, default_policy_name, evaluate
    from crawler_gym.evaluation.suites import load_suite

    specs = list(args.policy or ["geometric"])
    # Checked, not created: a run that fails before its results leaves no empty folder (the writers create them).
    writable_dir(args.out, "--out")
    if not args.no_cache:
        writable_dir(args.cache_dir, "--cache-dir")
    if not args.no_plots:
        writable_dir(args.plots_dir, "--plots-dir")
        import_extra("matplotlib", "plotting (or pass --no-plots)")
    suite = load_suite(args.suite)
    name = args.name or default_policy_name(specs)
    kind = args.kind or default_kind(specs[0])
    _refuse_to_replace_another_policy(results_path(args.out, name, suite.name), specs)
    try:
        records = evaluate(
            specs,
            suite,
            n_workers=args.workers,
            cache_dir=None if args.no_cache else args.cache_dir,
            progress=not args.no_progress,
            name=name,
            runs=args.runs,
            env_kwargs=args.env_kwargs,
            env_id=args.env_id,
            backend=args.backend,
        )
    except (EvaluationError, BackendError) as error:  # an env the suite cannot make, a failing user policy, no cluster
        raise UsageError(str(error)) from error
    except EvaluationInterrupted as interrupted:  # Ctrl-C: one line and the shell's status for SIGINT, not a traceback
        print(f"crawler-gym eval: interrupted; {interrupted}", file=sys.stderr)
        return 130

    by_bucket = aggregate(records, by=("family", "bucket"), bucket_edges=suite.bucket_edges)
    total = aggregate(records, by=())
    print(
        f"\n{name} ({kind}) on suite {suite.name!r}: {len(records)} episodes, runs {sorted({r.run for r in records})}"
    )
    print(format_table(by_bucket + total))
    print("\nwhat success cost (means over the successful episodes, 95 % bootstrap interval in brackets):")
    print(format_cost_table(aggregate(records, by=("family",)) + total))

    runs = sorted({r.run for r in records})
    meta = make_metadata(
        name,
        kind,
        suite.name,
        runs,
        _command_line(args, specs),
        policy_specs=specs,
        env=_env_label(args, specs, records),
        split=suite.split,
        suite_source=suite.source,
        bucket_edges=suite.bucket_edges,
        suite_entries=[e.entry_id for e in suite.entries],
    )
    path = write_results(results_path(args.out, name, suite.name), records, meta)
    print(f"\nresults: {path}")
    if not args.no_plots:
        for plot in write_policy_plots(records, name, suite.name, args.plots_dir):
            print(f"plot:    {plot}")
    return 0


def write_policy_plots(records: list[Any], name: str, suite: str, plots_dir: str | Path) -> list[Path]:
    """Success by family and (when the suite has step levels) the traversability map."""
    from crawler_gym.evaluation import plots
    from crawler_gym.evaluation.leaderboard import safe_name

    folder = Path(plots_dir)
    stem = f"{safe_name(name)}__{safe_name(suite)}"
    written = [plots.save_figure(plots.success_by_family({name: records}), folder / f"{stem}_success_by_family.png")]
    if plots.step_points(records)[0].size:
        written.append(
            plots.save_figure(plots.traversability_maps({name: records}), folder / f"{stem}_traversability.png")
        )
    return written
