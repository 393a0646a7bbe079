"""Short training runs shared by the training and model-card tests: a tiny hyperparameter file per
algorithm, the arguments of a run of a few hundred steps, and the scalars a run logged."""

from __future__ import annotations

from pathlib import Path

import yaml

from crawler_gym.training.config import load_config
from crawler_gym.training.run import TrainArgs

TINY = {
    "ppo": {"n_steps": 64, "batch_size": 32, "n_epochs": 1, "policy_kwargs": "dict(net_arch=[32])"},
    "sac": {
        "learning_starts": 32,
        "batch_size": 32,
        "buffer_size": 1000,
        "train_freq": 8,
        "gradient_steps": 1,
        "policy_kwargs": "dict(net_arch=[32])",
    },
}


def tiny_config(tmp_path: Path, algo: str) -> Path:
    # Episodes cut at 32 steps so that several end within a short run and the episode scalars appear;
    # the committed config's normalisation (SAC's normalises only some observation keys).
    entry = {
        "policy": "MultiInputPolicy",
        "n_envs": 1,
        "normalize": repr(load_config(algo, "CrawlerMixed-v0").normalize),
        "env_kwargs": {"max_episode_steps": 32},
    }
    path = tmp_path / f"{algo}.yml"
    path.write_text(yaml.safe_dump({"default": {**entry, **TINY[algo]}}))
    return path


def short_run_args(tmp_path: Path, algo: str, mode: str, **kw) -> TrainArgs:
    """160 steps on CrawlerStep-v0 with the tiny config, evaluated and checkpointed every 64."""
    return TrainArgs(
        algo=algo,
        env_id="CrawlerStep-v0",
        seed=0,
        timesteps=kw.pop("timesteps", 160),
        action_mode=mode,
        run_dir=str(tmp_path / f"{algo}-{mode}"),
        config_path=str(tiny_config(tmp_path, algo)),
        eval_freq=64,
        eval_episodes=1,
        checkpoint_freq=64,
        progress_bar=False,
        vec_env="dummy",
        **kw,
    )


def logged_scalars(run_dir: Path) -> dict[str, list[float]]:
    """Every TensorBoard scalar of the run by tag, its values over the run's event files (tensorboard
    is imported here, so that a module using this collects without it)."""
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    scalars: dict[str, list[float]] = {}
    for event_file in (run_dir / "tb").rglob("events.out.tfevents.*"):
        acc = EventAccumulator(str(event_file))
        acc.Reload()
        for tag in acc.Tags()["scalars"]:
            scalars.setdefault(tag, []).extend(e.value for e in acc.Scalars(tag))
    return scalars
