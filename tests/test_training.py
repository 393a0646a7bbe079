"""Short training runs: each algorithm and mode trains, saves, reloads, resumes; bad configs are clear."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

pytest.importorskip("stable_baselines3")

from crawler_gym.training.config import DEFAULT_CONFIG_DIR, load_config  # noqa: E402
from crawler_gym.training.run import TrainArgs, train  # noqa: E402

REPO = Path(__file__).resolve().parents[1]
TINY = {
    "ppo": {"n_steps": 64, "batch_size": 32, "n_epochs": 1, "policy_kwargs": "dict(net_arch=[32])"},
    "sac": {"learning_starts": 32, "batch_size": 32, "buffer_size": 1000, "train_freq": 8,
            "gradient_steps": 1, "policy_kwargs": "dict(net_arch=[32])"},
}  # fmt: skip


def _tiny_config(tmp_path: Path, algo: str) -> Path:
    # Episodes cut at 32 steps so that several end within a short run and the episode scalars appear;
    # the committed config's normalisation (SAC's normalises only some observation keys).
    entry = {
        "policy": "MultiInputPolicy", "n_envs": 1, "normalize": repr(load_config(algo, "CrawlerMixed-v0").normalize),
        "env_kwargs": {"max_episode_steps": 32},
    }  # fmt: skip
    path = tmp_path / f"{algo}.yml"
    path.write_text(yaml.safe_dump({"default": {**entry, **TINY[algo]}}))
    return path


def _args(tmp_path: Path, algo: str, mode: str, **kw) -> TrainArgs:
    return TrainArgs(
        algo=algo, env_id="CrawlerStep-v0", seed=0, timesteps=kw.pop("timesteps", 160), action_mode=mode,
        run_dir=str(tmp_path / f"{algo}-{mode}"), config_path=str(_tiny_config(tmp_path, algo)),
        eval_freq=64, eval_episodes=1, checkpoint_freq=64, progress_bar=False, vec_env="dummy", **kw,
    )  # fmt: skip


@pytest.mark.slow
@pytest.mark.parametrize("algo,mode", [("ppo", "absolute"), ("ppo", "residual"), ("sac", "absolute"), ("sac", "residual")])
def test_short_run_writes_a_complete_run_folder(tmp_path, algo, mode):
    run_dir = train(_args(tmp_path, algo, mode))
    for name in ("model.zip", "vecnormalize.pkl", "config.yml", "args.yml", "evaluations.npz", "summary.json"):
        assert (run_dir / name).is_file(), name
    assert list((run_dir / "checkpoints").glob("model_*_steps.zip"))
    events = list((run_dir / "tb").rglob("events.out.tfevents.*"))
    assert events
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    tags = set()
    for event_file in events:
        acc = EventAccumulator(str(event_file))
        acc.Reload()
        tags |= set(acc.Tags()["scalars"])
    assert {"crawler/success_rate", "crawler/tip_over_rate", "crawler/progress", "crawler/flipper_collisions",
            "reward_terms/progress", "reward_terms/tilt"} <= tags


@pytest.mark.parametrize("algo", ["ppo", "sac"])
def test_updates_get_the_free_cores_and_collection_one_thread(monkeypatch, algo):
    # The workers wait during an update, so torch may use their cores then, and only then.
    import torch
    from stable_baselines3 import PPO, SAC
    from stable_baselines3.common.callbacks import BaseCallback

    from crawler_gym.training.callbacks import UpdateThreadsCallback

    seen: dict[str, set[int]] = {"collect": set(), "update": set()}

    class Record(BaseCallback):
        def _on_step(self) -> bool:
            seen["collect"].add(torch.get_num_threads())
            return True

    if algo == "ppo":
        model = PPO("MultiInputPolicy", "CrawlerStep-v0", n_steps=32, batch_size=32, n_epochs=1, seed=0)
    else:
        model = SAC("MultiInputPolicy", "CrawlerStep-v0", learning_starts=16, batch_size=16, buffer_size=200, train_freq=8, seed=0)
    train = model.train
    monkeypatch.setattr(model, "train", lambda *a, **k: (seen["update"].add(torch.get_num_threads()), train(*a, **k)))
    torch.set_num_threads(1)
    model.learn(96, callback=[UpdateThreadsCallback(update_threads=3), Record()])
    assert seen == {"collect": {1}, "update": {3}} and torch.get_num_threads() == 1
    model.env.close()


@pytest.mark.slow
def test_saved_model_reloads_with_identical_actions(tmp_path):
    import gymnasium as gym
    from stable_baselines3 import PPO

    run_dir = train(_args(tmp_path, "ppo", "absolute"))
    model_a = PPO.load(run_dir / "model.zip")
    model_b = PPO.load(run_dir / "model.zip")
    env = gym.make("CrawlerStep-v0")
    obs, _ = env.reset(seed=3)
    a, _ = model_a.predict(obs, deterministic=True)
    b, _ = model_b.predict(obs, deterministic=True)
    env.close()
    np.testing.assert_array_equal(a, b)


@pytest.mark.slow
def test_resume_continues_the_step_count(tmp_path):
    from stable_baselines3 import PPO

    first = train(_args(tmp_path, "ppo", "absolute"))
    checkpoint = sorted((first / "checkpoints").glob("model_*_steps.zip"))[-1]
    args = _args(tmp_path, "ppo", "absolute", timesteps=128, resume=str(checkpoint))
    args.run_dir = str(tmp_path / "resumed")
    resumed = train(args)
    assert PPO.load(resumed / "model.zip").num_timesteps >= PPO.load(checkpoint).num_timesteps + 128


@pytest.mark.slow
def test_resume_in_the_same_folder_continues_its_evaluations_and_wall_time(tmp_path):
    # A run cut short and resumed from an earlier checkpoint keeps its curve up to that checkpoint,
    # the first command's args.yml, and one segments.json entry per stretch that summary.json sums.
    import json

    run_dir = train(_args(tmp_path, "ppo", "absolute"))  # PPO's rollouts of 64: 192 steps, checkpoints at 64, 128, 192
    first_curve = np.load(run_dir / "evaluations.npz")["timesteps"].tolist()
    assert first_curve == [64, 128, 192]
    resumed = train(_args(tmp_path, "ppo", "absolute", timesteps=128, resume=str(run_dir / "checkpoints" / "model_128_steps.zip")))
    assert resumed == run_dir
    assert np.load(run_dir / "evaluations.npz")["timesteps"].tolist() == [64, 128, 192, 256]
    assert yaml.safe_load((run_dir / "args.yml").read_text())["resume"] is None
    segments = json.loads((run_dir / "segments.json").read_text())
    assert [(s["from_steps"], s["to_steps"], s["finished"]) for s in segments] == [(0, 192, True), (128, 256, True)]
    assert segments[1]["args"]["resume"].endswith("model_128_steps.zip")
    summary = json.loads((run_dir / "summary.json").read_text())
    assert summary["timesteps"] == 256 and summary["segments"] == 2
    assert summary["wall_s"] == pytest.approx(sum(s["wall_s"] for s in segments))
    # the model card lists both commands, each with the steps it trained
    from crawler_gym.training.cards import train_commands

    first, second = train_commands(run_dir, yaml.safe_load((run_dir / "args.yml").read_text()))
    assert "--resume" not in first and first.endswith("# steps 0 to 192")
    assert "--resume " in second and "model_128_steps.zip" in second and second.endswith("# steps 128 to 256")
    # and names the code both stretches trained on (a residual agent learned against its reference)
    from crawler_gym.evaluation.fingerprint import code_fingerprint
    from crawler_gym.training.cards import training_code_lines

    assert {s["code_fingerprint"] for s in segments} == {code_fingerprint()}
    assert training_code_lines([run_dir])[0].startswith(f"Trained on code fingerprint `{code_fingerprint()}` (commit ")
    del segments[0]["code_fingerprint"]  # a run from before the ledger recorded it: the card claims nothing
    (run_dir / "segments.json").write_text(json.dumps(segments))
    assert training_code_lines([run_dir]) == []


def test_card_names_each_training_code_once_with_its_commits(tmp_path):
    # a seed resumed at a later commit of the same code, and a second seed: one fingerprint, two commits
    from crawler_gym.training.cards import training_code_lines

    for name, commits in (("s0", ["81ac0db", "916be91"]), ("s1", ["916be91"])):
        (tmp_path / name).mkdir()
        segments = [{"from_steps": 0, "to_steps": 1, "code_fingerprint": "b9cee40fb2d5", "git_commit": c} for c in commits]
        (tmp_path / name / "segments.json").write_text(json.dumps(segments))
    line = training_code_lines([tmp_path / "s0", tmp_path / "s1"])[0]
    assert line.startswith("Trained on code fingerprint `b9cee40fb2d5` (commits 81ac0db, 916be91) (the hash")
    assert line.count("b9cee40fb2d5") == 1


@pytest.mark.slow
def test_validation_runs_on_several_envs_at_once(tmp_path):
    # --eval-envs 2: the validation episodes of each run come from two worker envs, as many as asked
    args = _args(tmp_path, "ppo", "absolute", eval_envs=2)
    args.vec_env, args.eval_episodes = "subproc", 2
    run_dir = train(args)
    evaluations = np.load(run_dir / "evaluations.npz")
    assert evaluations["results"].shape == (3, 2)  # at 64, 128, 192 steps: PPO's rollouts of 64 pass 160
    assert yaml.safe_load((run_dir / "args.yml").read_text())["eval_envs"] == 2


def test_bad_config_key_and_value_are_clear_errors(tmp_path):
    path = tmp_path / "ppo.yml"
    path.write_text(yaml.safe_dump({"default": {"n_stepz": 64}}))
    with pytest.raises(ValueError, match="n_stepz"):
        load_config("ppo", "CrawlerStep-v0", path)
    path.write_text(yaml.safe_dump({"default": {"n_timesteps": -5}}))
    with pytest.raises(ValueError, match="n_timesteps"):
        load_config("ppo", "CrawlerStep-v0", path)
    path.write_text(yaml.safe_dump({"default": {"policy": "MlpPolicy"}}))
    with pytest.raises(ValueError, match="MultiInputPolicy"):
        load_config("ppo", "CrawlerStep-v0", path)
    with pytest.raises(ValueError, match="ppo"):
        load_config("a2c", "CrawlerStep-v0")


def test_committed_configs_parse():
    for algo in ("ppo", "sac"):
        cfg = load_config(algo, "CrawlerMixed-v0")
        assert cfg.policy == "MultiInputPolicy" and cfg.n_timesteps > 0
    # the experiment configs differ from the default only where their comment says
    from crawler_gym.training.config import resolve_policy_kwargs
    from crawler_gym.training.extractors import HeightmapCNN

    cnn = load_config("ppo", "CrawlerMixed-v0", str(DEFAULT_CONFIG_DIR / "experiments" / "ppo-heightmap-cnn.yml"))
    default = load_config("ppo", "CrawlerMixed-v0")
    assert cnn.hyperparams == default.hyperparams and cnn.n_envs == default.n_envs and cnn.normalize == default.normalize
    assert resolve_policy_kwargs(cnn.policy_kwargs)["features_extractor_class"] is HeightmapCNN
    assert {k: v for k, v in cnn.policy_kwargs.items() if not k.startswith("features_extractor")} == default.policy_kwargs
    cost_aware = load_config("ppo", "CrawlerMixed-v0", str(DEFAULT_CONFIG_DIR / "experiments" / "ppo-cost-aware.yml"))
    assert (cost_aware.hyperparams, cost_aware.policy_kwargs) == (default.hyperparams, default.policy_kwargs)
    assert cost_aware.env_kwargs == {"effort_weight": 0.1, "jerk_weight": 0.1, "roll_threshold_deg": 10.0}
    sac_cost_aware = load_config("sac", "CrawlerMixed-v0", str(DEFAULT_CONFIG_DIR / "experiments" / "sac-cost-aware.yml"))
    sac = load_config("sac", "CrawlerMixed-v0")
    assert (sac_cost_aware.hyperparams, sac_cost_aware.policy_kwargs, sac_cost_aware.normalize) == (sac.hyperparams, sac.policy_kwargs, sac.normalize)
    assert sac_cost_aware.env_kwargs == cost_aware.env_kwargs
    cost_aware_cnn = load_config("ppo", "CrawlerMixed-v0", str(DEFAULT_CONFIG_DIR / "experiments" / "ppo-cost-aware-cnn.yml"))
    assert (cost_aware_cnn.hyperparams, cost_aware_cnn.policy_kwargs, cost_aware_cnn.env_kwargs) == (default.hyperparams, cnn.policy_kwargs, cost_aware.env_kwargs)
    small_std = load_config("ppo", "CrawlerMixed-v0", str(DEFAULT_CONFIG_DIR / "experiments" / "ppo-cost-aware-small-std.yml"))
    assert (small_std.hyperparams, small_std.env_kwargs) == (default.hyperparams, cost_aware.env_kwargs)
    assert small_std.policy_kwargs == {**default.policy_kwargs, "log_std_init": -2.0} and default.policy_kwargs["log_std_init"] == -1.0
    sac_sde = load_config("sac", "CrawlerMixed-v0", str(DEFAULT_CONFIG_DIR / "experiments" / "sac-cost-aware-sde.yml"))
    assert sac_sde.hyperparams == {**sac.hyperparams, "use_sde": True, "use_sde_at_warmup": True} and "use_sde" not in sac.hyperparams
    assert (sac_sde.policy_kwargs, sac_sde.normalize, sac_sde.env_kwargs) == (sac.policy_kwargs, sac.normalize, cost_aware.env_kwargs)
    penalty = load_config("ppo", "CrawlerMixed-v0", str(DEFAULT_CONFIG_DIR / "experiments" / "ppo-residual-penalty.yml"))
    assert (penalty.hyperparams, penalty.policy_kwargs, penalty.env_kwargs) == (default.hyperparams, small_std.policy_kwargs, cost_aware.env_kwargs)
    assert penalty.env_wrapper == [("crawler_gym.training.wrappers.ResidualPenalty", {"weight": 2.0})] and default.env_wrapper == []
    small_scale = load_config("ppo", "CrawlerMixed-v0", str(DEFAULT_CONFIG_DIR / "experiments" / "ppo-residual-small-scale.yml"))
    assert (small_scale.hyperparams, small_scale.policy_kwargs) == (default.hyperparams, small_std.policy_kwargs)
    assert small_scale.env_kwargs == {**cost_aware.env_kwargs, "residual_scale": 0.1} and small_scale.env_wrapper == []
    corridors = load_config("ppo", "CrawlerMixed-v0", str(DEFAULT_CONFIG_DIR / "experiments" / "ppo-residual-small-scale-corridors.yml"))
    assert (corridors.hyperparams, corridors.policy_kwargs, corridors.normalize) == (small_scale.hyperparams, small_scale.policy_kwargs, small_scale.normalize)
    mix = {"step": 1.0, "random_steps": 1.0, "slope": 1.0, "stairs": 1.0, "corridor": 3.0}
    assert corridors.env_kwargs == {**small_scale.env_kwargs, "terrain": {"proportions": mix}}
    # the pooled layout: the same learning settings and rollout size, the map pooled and left unnormalised, 4 workers
    for plain, pooled in (("ppo-cost-aware.yml", "ppo-cost-aware-pooled.yml"), ("ppo-residual-small-scale.yml", "ppo-residual-small-scale-pooled.yml")):
        plain, pooled = (load_config("ppo", "CrawlerMixed-v0", str(DEFAULT_CONFIG_DIR / "experiments" / name)) for name in (plain, pooled))
        assert pooled.hyperparams == {**plain.hyperparams, "n_steps": 512} and (pooled.n_envs, plain.n_envs) == (4, 2)
        assert pooled.n_envs * pooled.hyperparams["n_steps"] == plain.n_envs * plain.hyperparams["n_steps"]
        assert pooled.policy_kwargs == {**plain.policy_kwargs, "features_extractor_class": "HeightmapPool"} and pooled.env_kwargs == plain.env_kwargs
        assert pooled.normalize == {**plain.normalize, "norm_obs_keys": ["proprio"]}
    # its two halves without the pooling: 4 workers alone, and 4 workers with the raw map unnormalised
    four, four_raw = (load_config("ppo", "CrawlerMixed-v0", str(DEFAULT_CONFIG_DIR / "experiments" / f"ppo-cost-aware-{name}.yml"))
                      for name in ("4-workers", "4-workers-raw-map"))  # fmt: skip
    pooled = load_config("ppo", "CrawlerMixed-v0", str(DEFAULT_CONFIG_DIR / "experiments" / "ppo-cost-aware-pooled.yml"))
    for half in (four, four_raw):
        assert (half.hyperparams, half.n_envs, half.policy_kwargs, half.env_kwargs) == (pooled.hyperparams, 4, cost_aware.policy_kwargs, cost_aware.env_kwargs)
    assert four.normalize == cost_aware.normalize and four_raw.normalize == pooled.normalize
    pooled_normalised = load_config("ppo", "CrawlerMixed-v0", str(DEFAULT_CONFIG_DIR / "experiments" / "ppo-cost-aware-pooled-normalised.yml"))
    assert (pooled_normalised.hyperparams, pooled_normalised.n_envs, pooled_normalised.policy_kwargs) == (pooled.hyperparams, 4, pooled.policy_kwargs)
    assert pooled_normalised.normalize == cost_aware.normalize and pooled_normalised.env_kwargs == cost_aware.env_kwargs
    experiments = sorted(p.name for p in (DEFAULT_CONFIG_DIR / "experiments").glob("*.yml"))
    assert experiments == ["ppo-cost-aware-4-workers-raw-map.yml", "ppo-cost-aware-4-workers.yml", "ppo-cost-aware-cnn.yml",
                           "ppo-cost-aware-pooled-normalised.yml", "ppo-cost-aware-pooled.yml", "ppo-cost-aware-small-std.yml", "ppo-cost-aware.yml",
                           "ppo-heightmap-cnn.yml", "ppo-residual-penalty.yml", "ppo-residual-small-scale-corridors.yml", "ppo-residual-small-scale-pooled.yml",
                           "ppo-residual-small-scale.yml", "sac-cost-aware-sde.yml", "sac-cost-aware.yml"]  # fmt: skip


@pytest.mark.slow
def test_rl_zoo_trains_a_crawler_env(tmp_path):
    cmd = [
        sys.executable, "-m", "rl_zoo3.train", "--algo", "ppo", "--env", "CrawlerStep-v0",
        "--gym-packages", "crawler_gym", "--conf-file", str(DEFAULT_CONFIG_DIR / "ppo.yml"),
        "-n", "2000", "--log-folder", str(tmp_path), "--eval-freq", "-1", "--hyperparams", "n_steps:256", "n_envs:1",
    ]  # fmt: skip
    result = subprocess.run(cmd, capture_output=True, text=True, timeout=600, cwd=tmp_path)
    assert result.returncode == 0, result.stderr[-3000:]
    assert list(tmp_path.rglob("CrawlerStep-v0.zip"))


@pytest.mark.slow
def test_export_keeps_a_seed_exported_from_the_same_training(tmp_path):
    # Evaluations are cached by the model's hash: exporting the seeds again (a card built after the
    # next seed finished) must not re-save the ones already there; a run trained further must be.
    from crawler_gym.training.cards import CURVE_TAGS, export_model, read_curves, read_scalars

    run_dir = train(_args(tmp_path, "ppo", "absolute"))
    out = tmp_path / "baseline" / "seed0"
    first = export_model(run_dir, out).read_bytes()
    # the curves can be redrawn from the export: the card's points, exactly as TensorBoard logged them
    assert not (out / "tb").exists() and (out / "curves.csv").exists()
    from_csv, from_log = read_curves(out / "curves.csv"), read_scalars(run_dir)
    assert set(from_csv) == {tag for tag, _ in CURVE_TAGS}
    for tag, (steps, values) in from_csv.items():
        assert steps.tolist() == from_log[tag][0].tolist() and values.tolist() == from_log[tag][1].tolist()
    assert export_model(run_dir, out).read_bytes() == first
    train(_args(tmp_path, "ppo", "absolute", timesteps=64, resume=str(run_dir / "model.zip")))
    (out / "stale-file-of-another-training").write_text("")
    assert export_model(run_dir, out).read_bytes() != first
    assert not (out / "stale-file-of-another-training").exists()  # the new export replaced the folder


def test_card_only_rewrites_the_card_and_leaves_the_models(tmp_path, monkeypatch):
    # Model hashes key the evaluation cache and the leaderboard's commands: refreshing a card after
    # new results must not re-save them.
    import json

    from crawler_gym.training.cards import main as cards_main

    for seed in (0, 1):
        folder = tmp_path / "ppo" / f"seed{seed}"
        folder.mkdir(parents=True)
        args = {**vars(_args(tmp_path, "ppo", "absolute", timesteps=1000)), "seed": seed, "run_dir": f"runs/v1/ppo-s{seed}"}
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

    from crawler_gym.training.cards import evaluation_lines

    committed = REPO / "evaluate" / "results"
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

    from crawler_gym.training.cards import comparison_lines

    # the reference's standard-suite episodes stand in for its validation results (a results file is
    # checked against the suite it names, so they keep naming theirs)
    data = _plain_results(REPO / "evaluate" / "results" / "geometric__standard.json")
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
    (tmp_path / f"geometric-code-{code}__validation.json").write_text((tmp_path / "geometric__validation.json").read_text())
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
    with pytest.raises(FileNotFoundError, match=f"no validation results of 'geometric' under code fingerprint '{code}'"):
        comparison_lines("Encoder", {"cnn-300k": "HeightmapCNN, 300k steps"}, tmp_path)


def test_the_card_repeats_the_update_threads_of_a_run():
    # A card's training command reproduces the run, its wall time included: --update-threads when it was set.
    import argparse

    from crawler_gym.training import cli
    from crawler_gym.training.cards import _train_command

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
    from crawler_gym.training.cards import _train_command

    monkeypatch.chdir(tmp_path)
    a = {"algo": "ppo", "env_id": "CrawlerMixed-v0", "action_mode": "residual", "seed": 2, "timesteps": 300000,
         "eval_freq": 50000, "eval_episodes": 10,
         "config_path": "/elsewhere/frozen/crawler_gym/data/train/experiments/ppo-residual-small-scale.yml",
         "run_dir": str(tmp_path / "runs" / "v2" / "s2"), "resume": str(tmp_path / "runs" / "v2" / "s2" / "checkpoints" / "m.zip")}  # fmt: skip
    command = _train_command(a)
    assert "--config crawler_gym/data/train/experiments/ppo-residual-small-scale.yml " in command
    assert command.endswith("--run-dir runs/v2/s2 --resume runs/v2/s2/checkpoints/m.zip")
    assert "--run-dir /outside/run" in _train_command({**a, "run_dir": "/outside/run", "resume": None})  # kept as it was

