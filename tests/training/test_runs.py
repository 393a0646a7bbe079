"""Short training runs: each algorithm and mode trains, saves, reloads, resumes; bad configs are clear."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest
import yaml

pytest.importorskip("stable_baselines3")

from crawler_gym.training.config import DEFAULT_CONFIG_DIR, load_config  # noqa: E402
from crawler_gym.training.run import train  # noqa: E402
from tests.training.short_runs import logged_scalars, short_run_args  # noqa: E402
from train import EXPERIMENTS  # noqa: E402


@pytest.mark.slow
@pytest.mark.parametrize(
    "algo,mode", [("ppo", "absolute"), ("ppo", "residual"), ("sac", "absolute"), ("sac", "residual")]
)
def test_short_run_writes_a_complete_run_folder(tmp_path, algo, mode):
    run_dir = train(short_run_args(tmp_path, algo, mode))
    for name in ("model.zip", "vecnormalize.pkl", "config.yml", "args.yml", "evaluations.npz", "summary.json"):
        assert (run_dir / name).is_file(), name
    assert list((run_dir / "checkpoints").glob("model_*_steps.zip"))
    events = list((run_dir / "tb").rglob("events.out.tfevents.*"))
    assert events
    tags = set(logged_scalars(run_dir))
    assert {
        "crawler/success_rate",
        "crawler/tip_over_rate",
        "crawler/progress",
        "crawler/flipper_collisions",
        "reward_terms/progress",
        "reward_terms/tilt",
    } <= tags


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
        model = SAC(
            "MultiInputPolicy",
            "CrawlerStep-v0",
            learning_starts=16,
            batch_size=16,
            buffer_size=200,
            train_freq=8,
            seed=0,
        )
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

    run_dir = train(short_run_args(tmp_path, "ppo", "absolute"))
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

    first = train(short_run_args(tmp_path, "ppo", "absolute"))
    checkpoint = sorted((first / "checkpoints").glob("model_*_steps.zip"))[-1]
    args = short_run_args(tmp_path, "ppo", "absolute", timesteps=128, resume=str(checkpoint))
    args.run_dir = str(tmp_path / "resumed")
    resumed = train(args)
    assert PPO.load(resumed / "model.zip").num_timesteps >= PPO.load(checkpoint).num_timesteps + 128


@pytest.mark.slow
def test_resume_in_the_same_folder_continues_its_evaluations_and_wall_time(tmp_path):
    # A run cut short and resumed from an earlier checkpoint keeps its curve up to that checkpoint,
    # the first command's args.yml, and one segments.json entry per stretch that summary.json sums.
    import json

    run_dir = train(
        short_run_args(tmp_path, "ppo", "absolute")
    )  # PPO's rollouts of 64: 192 steps, checkpoints at 64, 128, 192
    first_curve = np.load(run_dir / "evaluations.npz")["timesteps"].tolist()
    assert first_curve == [64, 128, 192]
    resumed = train(
        short_run_args(
            tmp_path, "ppo", "absolute", timesteps=128, resume=str(run_dir / "checkpoints" / "model_128_steps.zip")
        )
    )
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
    from train.cards import train_commands

    first, second = train_commands(run_dir, yaml.safe_load((run_dir / "args.yml").read_text()))
    assert "--resume" not in first and first.endswith("# steps 0 to 192")
    assert "--resume " in second and "model_128_steps.zip" in second and second.endswith("# steps 128 to 256")
    # and names the code both stretches trained on (a residual agent learned against its reference)
    from crawler_gym.evaluation.fingerprint import code_fingerprint
    from train.cards import training_code_lines

    assert {s["code_fingerprint"] for s in segments} == {code_fingerprint()}
    assert training_code_lines([run_dir])[0].startswith(f"Trained on code fingerprint `{code_fingerprint()}` (commit ")
    del segments[0]["code_fingerprint"]  # a run from before the ledger recorded it: the card claims nothing
    (run_dir / "segments.json").write_text(json.dumps(segments))
    assert training_code_lines([run_dir]) == []


@pytest.mark.slow
def test_validation_runs_on_several_envs_at_once(tmp_path):
    # --eval-envs 2: the validation episodes of each run come from two worker envs, as many as asked
    # and the training's 2 envs in 2 worker processes of train's default layout (SharedMemoryVecEnv)
    args = short_run_args(tmp_path, "ppo", "absolute", eval_envs=2, n_envs=2)
    args.vec_env, args.eval_episodes = "shared", 2
    run_dir = train(args)
    evaluations = np.load(run_dir / "evaluations.npz")
    assert evaluations["results"].shape == (4, 2)  # every 64 steps to 256: PPO's 2 rollouts of 2 x 64 pass 160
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


def test_a_config_names_callbacks_in_rl_zoos_form_and_the_command_line_overrides_threads(tmp_path):
    from crawler_gym.training.callbacks import UpdateThreadsCallback
    from crawler_gym.training.run import config_callbacks

    path = tmp_path / "ppo.yml"
    threads = "crawler_gym.training.callbacks.UpdateThreadsCallback"
    path.write_text(yaml.safe_dump({"default": {"callback": [{threads: {"update_threads": 2}}]}}))
    cfg = load_config("ppo", "CrawlerStep-v0", path)
    assert cfg.callback == [(threads, {"update_threads": 2})]
    (made,) = config_callbacks(cfg)
    assert isinstance(made, UpdateThreadsCallback) and made.update_threads == 2
    assert [c.update_threads for c in config_callbacks(cfg, update_threads=3)] == [3]  # --update-threads wins
    assert config_callbacks(cfg, update_threads=1) == []  # one thread: nothing to switch
    for entry, message in (
        ("rl_zoo3.callbacks.ParallelTrainCallback", r"callback 'rl_zoo3.callbacks.ParallelTrainCallback' is not one"),
        ({threads: {"threads": 2}}, r"has no argument\(s\) \['threads'\]; allowed: \['update_threads', 'verbose'\]"),
        ([{threads: {}, "x": {}}], r"callback entry .* must be a class path or a one-key map"),
    ):
        path.write_text(yaml.safe_dump({"default": {"callback": entry}}))
        with pytest.raises(ValueError, match=message):
            load_config("ppo", "CrawlerStep-v0", path)


def test_committed_configs_parse():
    for algo in ("ppo", "sac"):
        cfg = load_config(algo, "CrawlerMixed-v0")
        assert cfg.policy == "MultiInputPolicy" and cfg.n_timesteps > 0
    # the experiment configs differ from the default only where their comment says
    from crawler_gym.training.config import resolve_policy_kwargs
    from crawler_gym.training.extractors import HeightmapCNN

    cnn = load_config("ppo", "CrawlerMixed-v0", str(EXPERIMENTS / "ppo-heightmap-cnn.yml"))
    default = load_config("ppo", "CrawlerMixed-v0")
    # The experiments were trained with ppo.yml's former layout, 2 envs of 1,024 steps; today's ppo.yml
    # steps 16 envs of 128 (docs/training.md, "Throughput"): the same 2,048 steps an update, in the same
    # 8 minibatches of 256 over the same 5 epochs. Against that layout they differ only where they say.
    assert default.n_envs * default.hyperparams["n_steps"] == 2 * 1024 == 2048
    default.hyperparams["n_steps"], default.n_envs, default.callback = 1024, 2, []  # the former layout
    assert (
        cnn.hyperparams == default.hyperparams and cnn.n_envs == default.n_envs and cnn.normalize == default.normalize
    )
    assert resolve_policy_kwargs(cnn.policy_kwargs)["features_extractor_class"] is HeightmapCNN
    assert {
        k: v for k, v in cnn.policy_kwargs.items() if not k.startswith("features_extractor")
    } == default.policy_kwargs
    cost_aware = load_config("ppo", "CrawlerMixed-v0", str(EXPERIMENTS / "ppo-cost-aware.yml"))
    assert (cost_aware.hyperparams, cost_aware.policy_kwargs) == (default.hyperparams, default.policy_kwargs)
    assert cost_aware.env_kwargs == {"effort_weight": 0.1, "jerk_weight": 0.1, "roll_threshold_deg": 10.0}
    sac_cost_aware = load_config("sac", "CrawlerMixed-v0", str(EXPERIMENTS / "sac-cost-aware.yml"))
    sac = load_config("sac", "CrawlerMixed-v0")
    assert (sac_cost_aware.hyperparams, sac_cost_aware.policy_kwargs, sac_cost_aware.normalize) == (
        sac.hyperparams,
        sac.policy_kwargs,
        sac.normalize,
    )
    assert sac_cost_aware.env_kwargs == cost_aware.env_kwargs
    cost_aware_cnn = load_config("ppo", "CrawlerMixed-v0", str(EXPERIMENTS / "ppo-cost-aware-cnn.yml"))
    assert (cost_aware_cnn.hyperparams, cost_aware_cnn.policy_kwargs, cost_aware_cnn.env_kwargs) == (
        default.hyperparams,
        cnn.policy_kwargs,
        cost_aware.env_kwargs,
    )
    small_std = load_config("ppo", "CrawlerMixed-v0", str(EXPERIMENTS / "ppo-cost-aware-small-std.yml"))
    assert (small_std.hyperparams, small_std.env_kwargs) == (default.hyperparams, cost_aware.env_kwargs)
    assert (
        small_std.policy_kwargs == {**default.policy_kwargs, "log_std_init": -2.0}
        and default.policy_kwargs["log_std_init"] == -1.0
    )
    sac_sde = load_config("sac", "CrawlerMixed-v0", str(EXPERIMENTS / "sac-cost-aware-sde.yml"))
    assert (
        sac_sde.hyperparams == {**sac.hyperparams, "use_sde": True, "use_sde_at_warmup": True}
        and "use_sde" not in sac.hyperparams
    )
    assert (sac_sde.policy_kwargs, sac_sde.normalize, sac_sde.env_kwargs) == (
        sac.policy_kwargs,
        sac.normalize,
        cost_aware.env_kwargs,
    )
    penalty = load_config("ppo", "CrawlerMixed-v0", str(EXPERIMENTS / "ppo-residual-penalty.yml"))
    assert (penalty.hyperparams, penalty.policy_kwargs, penalty.env_kwargs) == (
        default.hyperparams,
        small_std.policy_kwargs,
        cost_aware.env_kwargs,
    )
    assert (
        penalty.env_wrapper == [("crawler_gym.training.wrappers.ResidualPenalty", {"weight": 2.0})]
        and default.env_wrapper == []
    )
    small_scale = load_config("ppo", "CrawlerMixed-v0", str(EXPERIMENTS / "ppo-residual-small-scale.yml"))
    assert (small_scale.hyperparams, small_scale.policy_kwargs) == (default.hyperparams, small_std.policy_kwargs)
    assert small_scale.env_kwargs == {**cost_aware.env_kwargs, "residual_scale": 0.1} and small_scale.env_wrapper == []
    corridors = load_config("ppo", "CrawlerMixed-v0", str(EXPERIMENTS / "ppo-residual-small-scale-corridors.yml"))
    assert (corridors.hyperparams, corridors.policy_kwargs, corridors.normalize) == (
        small_scale.hyperparams,
        small_scale.policy_kwargs,
        small_scale.normalize,
    )
    mix = {"step": 1.0, "random_steps": 1.0, "slope": 1.0, "stairs": 1.0, "corridor": 3.0}
    assert corridors.env_kwargs == {**small_scale.env_kwargs, "terrain": {"proportions": mix}}
    # the pooled layout: the same learning settings and rollout size, the map pooled and left unnormalised, 4 workers
    for plain, pooled in (
        ("ppo-cost-aware.yml", "ppo-cost-aware-pooled.yml"),
        ("ppo-residual-small-scale.yml", "ppo-residual-small-scale-pooled.yml"),
    ):
        plain, pooled = (load_config("ppo", "CrawlerMixed-v0", str(EXPERIMENTS / name)) for name in (plain, pooled))
        assert pooled.hyperparams == {**plain.hyperparams, "n_steps": 512} and (pooled.n_envs, plain.n_envs) == (4, 2)
        assert pooled.n_envs * pooled.hyperparams["n_steps"] == plain.n_envs * plain.hyperparams["n_steps"]
        assert (
            pooled.policy_kwargs == {**plain.policy_kwargs, "features_extractor_class": "HeightmapPool"}
            and pooled.env_kwargs == plain.env_kwargs
        )
        assert pooled.normalize == {**plain.normalize, "norm_obs_keys": ["proprio"]}
    # its two halves without the pooling: 4 workers alone, and 4 workers with the raw map unnormalised
    four, four_raw = (
        load_config("ppo", "CrawlerMixed-v0", str(EXPERIMENTS / f"ppo-cost-aware-{name}.yml"))
        for name in ("4-workers", "4-workers-raw-map")
    )
    pooled = load_config("ppo", "CrawlerMixed-v0", str(EXPERIMENTS / "ppo-cost-aware-pooled.yml"))
    for half in (four, four_raw):
        assert (half.hyperparams, half.n_envs, half.policy_kwargs, half.env_kwargs) == (
            pooled.hyperparams,
            4,
            cost_aware.policy_kwargs,
            cost_aware.env_kwargs,
        )
    assert four.normalize == cost_aware.normalize and four_raw.normalize == pooled.normalize
    pooled_normalised = load_config("ppo", "CrawlerMixed-v0", str(EXPERIMENTS / "ppo-cost-aware-pooled-normalised.yml"))
    assert (pooled_normalised.hyperparams, pooled_normalised.n_envs, pooled_normalised.policy_kwargs) == (
        pooled.hyperparams,
        4,
        pooled.policy_kwargs,
    )
    assert pooled_normalised.normalize == cost_aware.normalize and pooled_normalised.env_kwargs == cost_aware.env_kwargs
    experiments = sorted(p.name for p in EXPERIMENTS.glob("*.yml"))
    assert experiments == [
        "ppo-cost-aware-4-workers-raw-map.yml",
        "ppo-cost-aware-4-workers.yml",
        "ppo-cost-aware-cnn.yml",
        "ppo-cost-aware-pooled-normalised.yml",
        "ppo-cost-aware-pooled.yml",
        "ppo-cost-aware-small-std.yml",
        "ppo-cost-aware.yml",
        "ppo-heightmap-cnn.yml",
        "ppo-residual-penalty.yml",
        "ppo-residual-small-scale-corridors.yml",
        "ppo-residual-small-scale-pooled.yml",
        "ppo-residual-small-scale.yml",
        "sac-cost-aware-sde.yml",
        "sac-cost-aware.yml",
    ]


def test_the_bench_times_the_pooled_experiment_from_the_wheel():
    # the bench's copy of the pooled layout (package data) is the experiment's (train/experiments/, not in the wheel)
    from crawler_gym.bench.training import DATA_DIR, LAYOUTS

    bench = load_config("ppo", "CrawlerMixed-v0", DATA_DIR / dict(LAYOUTS)["pooled"])
    pooled = load_config("ppo", "CrawlerMixed-v0", EXPERIMENTS / "ppo-cost-aware-pooled.yml")
    assert (bench.hyperparams, bench.n_envs, bench.normalize, bench.env_kwargs, bench.policy_kwargs) == (
        pooled.hyperparams,
        4,
        pooled.normalize,
        pooled.env_kwargs,
        pooled.policy_kwargs,
    )


@pytest.mark.slow
def test_rl_zoo_trains_a_crawler_env(tmp_path):
    cmd = [
        sys.executable,
        "-m",
        "rl_zoo3.train",
        "--algo",
        "ppo",
        "--env",
        "CrawlerStep-v0",
        "--gym-packages",
        "crawler_gym",
        "--conf-file",
        str(DEFAULT_CONFIG_DIR / "ppo.yml"),
        "-n",
        "2000",
        "--log-folder",
        str(tmp_path),
        "--eval-freq",
        "-1",
        "--hyperparams",
        "n_steps:256",
        "n_envs:1",
    ]
    result = subprocess.run(cmd, capture_output=True, text=True, timeout=600, cwd=tmp_path)
    assert result.returncode == 0, result.stderr[-3000:]
    assert list(tmp_path.rglob("CrawlerStep-v0.zip"))
