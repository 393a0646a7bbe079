"""Regenerate evaluate/LEADERBOARD.md (and its plots) from the results in evaluate/results/*.json:
``python -m evaluate.board`` from the checkout's root (``--check``: is it current?).

To submit a row: evaluate your policy on the standard suite into evaluate/results
(``crawler-gym eval --policy my.zip --suite standard --name my-agent --out evaluate/results
--plots-dir evaluate/plots``; without ``--out`` results go to the untracked ``runs/eval/``), run
``python -m evaluate.board``, and commit the results JSON together with LEADERBOARD.md.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from crawler_gym.usage import import_extra, output_dir, output_file


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The board's options (those of the former ``crawler-gym leaderboard``)."""
    parser.add_argument("--results-dir", default="evaluate/results", help="folder of results JSON")
    parser.add_argument("--out", default="evaluate/LEADERBOARD.md", help="Markdown file to write")
    parser.add_argument("--plots-dir", default="evaluate/plots", help="folder for the leaderboard plots")
    parser.add_argument("--no-plots", action="store_true", help="write only the Markdown")
    parser.add_argument(
        "--readme", default="README.md", help="README whose marked leaderboard section is updated ('-': none)"
    )
    parser.add_argument(
        "--check", action="store_true", help="write nothing; exit 1 if --out differs from what the results give"
    )
    parser.add_argument(
        "--versus",
        metavar="POLICY",
        help="write nothing; print every row's headline and its paired difference to POLICY (a row's name, e.g. "
        "residual-random) instead of to the reference, over the same cells as the leaderboard",
    )


def run(args: argparse.Namespace) -> int:
    """Render (or check) the leaderboard; 0 on success, 1 if --check finds it stale (bad results raise)."""
    from crawler_gym.evaluation.leaderboard import load_results_dir
    from evaluate.board.render import render_leaderboard

    if args.versus is not None:
        return print_versus(args.results_dir, args.versus)
    text = render_leaderboard(args.results_dir)
    out = Path(args.out)
    if args.check:
        board = (out, out.read_text() if out.is_file() else "", text)
        stale = [name for name, current, fresh in [board, *_readme_check(args)] if current != fresh]
        for name in stale:
            print(f"{name} is out of date: run `python -m evaluate.board`", file=sys.stderr)
        if stale:
            return 1
        print(f"{out} is up to date")
        return 0
    output_file(out, "--out")
    if not args.no_plots:
        output_dir(args.plots_dir, "--plots-dir")
        import_extra("matplotlib", "the leaderboard plots (or pass --no-plots)")
    out.write_text(text)
    print(text)
    print(f"wrote {out}")
    if args.readme != "-" and Path(args.readme).is_file():
        from evaluate.board.render import update_readme

        if update_readme(args.readme, args.results_dir, args.plots_dir):
            print(f"updated the leaderboard section of {args.readme}")
    if not args.no_plots:
        for path in write_leaderboard_plots(load_results_dir(args.results_dir), args.plots_dir):
            print(f"plot: {path}")
    return 0


def _readme_check(args: argparse.Namespace) -> list[tuple[Path, str, str]]:
    """(README, its text, its text with a fresh leaderboard section) when --readme names a file with the markers."""
    from evaluate.board.render import README_END, README_START, readme_section, update_between_markers

    readme = Path(args.readme)
    if args.readme == "-" or not readme.is_file():
        return []
    text = readme.read_text()
    if README_START not in text or README_END not in text:
        return []
    section = readme_section(args.results_dir, args.plots_dir)
    return [(readme, text, update_between_markers(text, README_START, README_END, section))]


def print_versus(results_dir: str | Path, versus: str) -> int:
    """Each suite's headline table with ``versus`` in the reference's place: the same cells and paired
    level bootstrap as the leaderboard, so "does agent A beat baseline B" has a command."""
    from crawler_gym.evaluation import ranking
    from crawler_gym.evaluation.leaderboard import load_results_dir

    suites = _headline_suites(load_results_dir(results_dir))
    names = sorted({policy for by_policy in suites.values() for policy in by_policy})
    if versus not in names:
        raise ValueError(f"--versus {versus!r} is no row of {results_dir}; the rows: {', '.join(names) or 'none'}")
    for suite, by_policy in suites.items():
        if versus not in by_policy:
            continue
        rows = ranking.ranking_rows(by_policy, versus)
        print(
            f"suite {suite!r}: family-weighted success over {rows[0].headline.cells} cells, "
            f"paired difference to {versus!r} in points [95 % interval]"
        )
        width = max(len(row.policy) for row in rows)
        for row in rows:
            success, difference = ranking.headline_text(row.headline)
            print(f"  {row.policy:<{width}}  {success:<22}  {difference}")
    return 0


def write_leaderboard_plots(results: list, plots_dir: str | Path) -> list[Path]:
    """Per suite: success by family for every ranked policy, success against cost, success by cell (factorial
    suites) and the traversability maps of the step levels."""
    from crawler_gym.evaluation import plots, ranking
    from crawler_gym.evaluation.leaderboard import REFERENCE_POLICY, safe_name
    from evaluate.board import cell_plots, cost_plots

    written: list[Path] = []
    folder = Path(plots_dir)
    for suite, by_policy in _headline_suites(results).items():
        ordered = dict(sorted(by_policy.items(), key=lambda kv: _policy_order(kv[0])))
        written.append(
            plots.save_figure(plots.success_by_family(ordered), folder / f"success_by_family__{safe_name(suite)}.png")
        )
        reference = REFERENCE_POLICY if REFERENCE_POLICY in ordered else None
        cost_figure = cost_plots.success_vs_cost(ranking.ranking_rows(ordered, reference), reference, suite)
        written.append(plots.save_figure(cost_figure, folder / f"success_vs_cost__{safe_name(suite)}.png"))
        if cell_plots.has_design_cells(ordered):
            figure = cell_plots.cells_figure(ordered, ranking.discriminating_cells(ordered))
            written.append(plots.save_figure(figure, folder / f"cells__{safe_name(suite)}.png"))
        with_steps = {p: r for p, r in ordered.items() if plots.step_points(r)[0].size}
        if with_steps:
            written.append(
                plots.save_figure(
                    plots.traversability_maps(with_steps), folder / f"traversability__{safe_name(suite)}.png"
                )
            )
    return written


def _headline_suites(results: list) -> dict[str, dict[str, list]]:
    """Per suite with a headline (a robustness suite has its condition table instead), each ranked
    policy's records; a partial file is not ranked beside complete ones."""
    from crawler_gym.evaluation.leaderboard import ranked_results
    from evaluate.board import robustness

    by_suite: dict[str, dict[str, list]] = {}
    for result in ranked_results(results):
        if result.records:
            by_suite.setdefault(result.suite, {})[result.policy] = result.records
    return {
        suite: by_policy
        for suite, by_policy in sorted(by_suite.items())
        if not any(robustness.condition_success(records) for records in by_policy.values())
    }


def _policy_order(policy: str) -> tuple[int, str]:
    """Reference first, then the baselines, then agents by name."""
    order = {"geometric": 0, "synced": 1, "fixed": 2, "random": 3}
    return (order.get(policy, 4), policy)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m evaluate.board", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    add_arguments(parser)
    return run(parser.parse_args(argv))
