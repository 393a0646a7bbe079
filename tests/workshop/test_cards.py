"""Model cards (train/cards.py): the commands that reproduce a run, the code it trained on, its
benchmark headline beside the reference, comparisons of variants, and exports that leave models alone."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import yaml

pytest.importorskip("stable_baselines3")

from crawler_gym.training.run import train  # noqa: E402
from tests.paths import REPO_ROOT  # noqa: E402
from tests.training.short_runs import short_run_args  # noqa: E402


def test_card_names_each_training_code_once_with_its_commits(tmp_path):
    # a seed resumed at a later commit of the same code, and a second seed: one fingerprint, two commits
    from train.cards import training_code_lines

    for name, commits in (("s0", ["81ac0db", "916be91"]), ("s1", ["916be91"])):
        (tmp_path / name).mkdir()
        segments = [
            {"from_steps": 0, "to_steps": 1, "code_fingerprint": "b9cee40fb2d5", "git_commit": c} for c in commits
        ]
        (tmp_path / name / "segments.json").write_text(json.dumps(segments))
    line = training_code_lines([tmp_path / "s0", tmp_path / "s1"])[0]
    assert line.startswith("Trained on code fingerprint `b9cee40fb2d5` (commits 81ac0db, 916be91) (the hash")
    assert line.count("b9cee40fb2d5") == 1


@pytest.mark.slow
def test_export_keeps_a_seed_exported_from_the_same_training(tmp_path):
    # Evaluations are cached by the model's hash: exporting the seeds again (a card built after the
    # next seed finished) must not re-save the ones already there; a run trained further must be.
    from train.cards import CURVE_TAGS, export_model, read_curves, read_scalars

    run_dir = train(short_run_args(tmp_path, "ppo", "absolute"))
    out = tmp_path / "baseline" / "seed0"
    first = export_model(run_dir, out).read_bytes()
    # the curves can be redrawn from the export: the card's points, exactly as TensorBoard logged them
    assert not (out / "tb").exists() and (out / "curves.csv").exists()
    from_csv, from_log = read_curves(out / "curves.csv"), read_scalars(run_dir)
    assert set(from_csv) == {tag for tag, _ in CURVE_TAGS}
    for tag, (steps, values) in from_csv.items():
        assert steps.tolist() == from_log[tag][0].tolist() and values.tolist() == from_log[tag][1].tolist()
    assert export_model(run_dir, out).read_bytes() == first
    train(short_run_args(tmp_path, "ppo", "absolute", timesteps=64, resume=str(run_dir / "model.zip")))
    (out / "stale-file-of-another-training").write_text("")
    assert export_model(run_dir, out).read_bytes() != first
    assert not (out / "stale-file-of-another-training").exists()  # the new export replaced the folder


def test_card_only_rewrites_the_card_and_leaves_the_models(tmp_path, monkeypatch):
    # Model hashes key the evaluation cache and the leaderboard's commands: refreshing a card after
    # new results must not re-save them.
    import json

    from train.cards import main as cards_main

    for seed in (0, 1):
        folder = tmp_path / "ppo" / f"seed{seed}"
        folder.mkdir(parents=True)
        args = {
            **vars(short_run_args(tmp_path, "ppo", "absolute", timesteps=1000)),
            "seed": seed,
            "run_dir": f"runs/v1/ppo-s{seed}",
        }
        (folder / "args.yml").write_text(yaml.safe_dump(args))
        (folder / "summary.json").write_text(json.dumps({"timesteps": 1024, "wall_s": 60.0, "env_steps_per_s": 17.1}))
        (folder / "model.zip").write_bytes(b"stand-in model %d" % seed)
    before = {p.parent.name: p.read_bytes() for p in (tmp_path / "ppo").glob("seed*/model.zip")}
    monkeypatch.chdir(tmp_path)  # no evaluate/results here: the card says how to evaluate
    assert cards_main(["--name", "ppo", "--out", str(tmp_path), "--card-only"]) == 0
    card = (tmp_path / "ppo" / "MODEL_CARD.md").read_text()
    assert {p.parent.name: p.read_bytes() for p in (tmp_path / "ppo").glob("seed*/model.zip")} == before
    for seed in (0, 1):
        assert f"--seed {seed} --timesteps 1000" in card and f"--run-dir runs/v1/ppo-s{seed}" in card
        assert f"| {seed} | 1,024 | 1.0 min | 17 |" in card
    assert "--runs runs/v1/ppo-s0 runs/v1/ppo-s1" in card
    # the config its command named, as a path from the folder the card was written in (the repository's root)
    assert "(from `ppo.yml`)" in card and "--config ppo.yml " in card
    assert "Not evaluated yet" in card and "each seed's `curves.csv`" in card
    assert "tensorboard --logdir <run folder>/tb" in card  # the full log stays in the run folder


def _plain_results(path: Path) -> dict:
    """A committed results file as one format-1 dict, to edit into stand-ins (the cards read both formats)."""
    from crawler_gym.evaluation.results import PLAIN_RESULTS_FORMAT, read_stored

    data, raw_records = read_stored(path)
    return {"format": PLAIN_RESULTS_FORMAT, "metadata": data["metadata"], "records": raw_records}


def test_the_card_reports_the_benchmark_headline_beside_the_reference(tmp_path):
    """A baseline's card gives its v1 headline, difference to the reference and costs, from the leaderboard's files."""
    import json

    from train.cards import evaluation_lines

    committed = REPO_ROOT / "evaluate" / "results"
    for suite in ("standard", "robustness"):
        data = _plain_results(committed / f"geometric__{suite}.json")
        (tmp_path / f"geometric__{suite}.json").write_text(json.dumps(data))
        # a stand-in agent: the reference's episodes, failing every other stairs level
        data["metadata"].update(policy="agent-x", kind="agent", policy_specs=["agent-x"])
        for i, record in enumerate(data["records"]):
            record["policy"] = "agent-x"
            if record["family"] == "stairs" and i % 2:
                record.update(success=False, termination_reason=None, truncated=True, time_to_goal_s=None)
        (tmp_path / f"agent-x__{suite}.json").write_text(json.dumps(data))
    text = "\n".join(evaluation_lines("agent-x", tmp_path, validation_dir=tmp_path)["lines"])
    assert "| policy | family-weighted success [CI] | vs `geometric` (points) |" in text
    # the first agent-x line after the provenance table's (which names its kind) is its headline row
    headline = next(line for line in text.splitlines() if line.startswith("| agent-x | ") and " | agent | " not in line)
    difference = float(headline.split(" | ")[2].split(" [")[0])
    assert difference < 0  # it lost stairs levels the reference won, and nothing else changed
    assert "### Robustness (`robustness`)" in text and "| agent-x | " in text.split("### Robustness")[1]
    assert evaluation_lines("nobody", tmp_path) is None


def test_the_card_compares_training_variants_on_validation(tmp_path):
    """comparisons.yml's variants get a table beside the reference, from their validation results."""
    import json

    from train.cards import comparison_lines

    # the reference's standard-suite episodes stand in for its validation results (a results file is
    # checked against the suite it names, so they keep naming theirs)
    data = _plain_results(REPO_ROOT / "evaluate" / "results" / "geometric__standard.json")
    (tmp_path / "geometric__validation.json").write_text(json.dumps(data))
    data["metadata"].update(policy="cnn-300k", kind="agent", policy_specs=["cnn-300k"])
    for i, record in enumerate(data["records"]):
        record["policy"] = "cnn-300k"
        if record["family"] == "step" and i % 2:
            record.update(success=False, termination_reason="tipped_over", truncated=False, time_to_goal_s=None)
    (tmp_path / "cnn-300k__validation.json").write_text(json.dumps(data))
    lines = comparison_lines("Encoder", {"cnn-300k": "HeightmapCNN, 300k steps"}, tmp_path)
    assert lines[0] == "## Encoder"
    rows = {line.split(" | ")[1].strip("`"): line for line in lines if line.startswith("| ") and " | `" in line}
    assert set(rows) == {"geometric", "cnn-300k"} and rows["cnn-300k"].startswith("| HeightmapCNN, 300k steps |")
    difference = float(rows["cnn-300k"].split(" | ")[4].split(" [")[0])
    assert difference < 0  # it tips over on step levels the reference passes, nothing else changed
    with pytest.raises(FileNotFoundError, match="mlp-300k__validation.json is missing: crawler-gym eval"):
        comparison_lines("Encoder", {"mlp-300k": "MLP"}, tmp_path)

    # Once the reference's code moves on, the variants are compared with its episodes from their code
    code = data["metadata"]["code_fingerprint"]
    (tmp_path / f"geometric-code-{code}__validation.json").write_text(
        (tmp_path / "geometric__validation.json").read_text()
    )
    moved_on = json.loads((tmp_path / "geometric__validation.json").read_text())
    moved_on["metadata"]["code_fingerprint"] = "0123456789ab"
    for record in moved_on["records"]:
        record.update(success=False, termination_reason="tipped_over", truncated=False, time_to_goal_s=None)
    (tmp_path / "geometric__validation.json").write_text(json.dumps(moved_on))
    assert comparison_lines("Encoder", {"cnn-300k": "HeightmapCNN, 300k steps"}, tmp_path) == lines
    other = json.loads((tmp_path / "cnn-300k__validation.json").read_text())
    other["metadata"]["code_fingerprint"] = "0123456789ab"
    (tmp_path / "mlp-300k__validation.json").write_text(json.dumps(other))
    with pytest.raises(ValueError, match="ran under different code fingerprints"):
        comparison_lines("Encoder", {"cnn-300k": "CNN", "mlp-300k": "MLP"}, tmp_path)
    (tmp_path / f"geometric-code-{code}__validation.json").unlink()
    with pytest.raises(
        FileNotFoundError, match=f"no validation results of 'geometric' under code fingerprint '{code}'"
    ):
        comparison_lines("Encoder", {"cnn-300k": "HeightmapCNN, 300k steps"}, tmp_path)


def test_the_card_repeats_the_update_threads_of_a_run():
    # A card's training command reproduces the run, its wall time included: --update-threads when it was set.
    import argparse

    from crawler_gym.training import cli
    from train.cards import _train_command

    a = {"algo": "sac", "env_id": "CrawlerMixed-v0", "action_mode": "absolute", "seed": 2, "timesteps": 300000,
         "eval_freq": 50000, "eval_episodes": 10}  # fmt: skip
    assert "--update-threads" not in _train_command(a) + _train_command({**a, "update_threads": 1})
    parser = argparse.ArgumentParser()
    cli.add_arguments(parser)
    parsed = parser.parse_args(_train_command({**a, "update_threads": 2}).split()[2:])
    assert (parsed.update_threads, parsed.seed, parsed.algo) == (2, 2, "sac")


def test_the_cards_commands_run_from_the_repository_wherever_the_training_ran(monkeypatch, tmp_path):
    # A run trained in another checkout (a frozen worktree beside the repository) records absolute
    # paths; its card shows the package's config from the package on and the run folder relative to
    # the repository, so that the commands run as printed.
    from train.cards import _train_command

    monkeypatch.chdir(tmp_path)
    a = {"algo": "ppo", "env_id": "CrawlerMixed-v0", "action_mode": "residual", "seed": 2, "timesteps": 300000,
         "eval_freq": 50000, "eval_episodes": 10,
         "config_path": "/elsewhere/frozen/crawler_gym/data/train/experiments/ppo-residual-small-scale.yml",
         "run_dir": str(tmp_path / "runs" / "v2" / "s2"), "resume": str(tmp_path / "runs" / "v2" / "s2" / "checkpoints" / "m.zip")}  # fmt: skip
    command = _train_command(a)
    # recorded before the experiment configs moved out of the package: shown where they are now
    assert "--config train/experiments/ppo-residual-small-scale.yml " in command
    moved = {**a, "config_path": "/elsewhere/frozen/train/experiments/ppo-residual-small-scale.yml"}
    assert "--config train/experiments/ppo-residual-small-scale.yml " in _train_command(moved)
    default = {**a, "config_path": "/elsewhere/frozen/crawler_gym/data/train/ppo.yml"}
    assert "--config crawler_gym/data/train/ppo.yml " in _train_command(default)
    assert command.endswith("--run-dir runs/v2/s2 --resume runs/v2/s2/checkpoints/m.zip")
    assert "--run-dir /outside/run" in _train_command(
        {**a, "run_dir": "/outside/run", "resume": None}
    )  # kept as it was
