"""Train an SB3 agent on a crawler env: one run folder with everything needed to reproduce and reload it.

A run folder (``runs/<algo>-<action_mode>-<env>-s<seed>/`` unless given) holds:
``config.yml`` (the hyperparameters used), ``args.yml`` (the command's arguments), ``model.zip``,
``vecnormalize.pkl`` (observation statistics, when normalising), ``evaluations.npz`` (periodic
validation results), ``segments.json`` (each stretch of training and its wall time), ``summary.json``,
``checkpoints/``, ``tb/`` (TensorBoard) and ``best_model.zip``.
Validation uses the ``validation`` level split, never ``test``.

A run resumed from a checkpoint (``--resume``) continues the same folder: its evaluations, best model
and wall time carry on (``training/ledger.py``), and its envs are seeded with ``seed + steps done`` so
that it draws new levels instead of replaying the first stretch's. It is therefore not step-for-step
the run that an uninterrupted command would have made.
"""

from __future__ import annotations

import functools
import json
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import yaml

from crawler_gym.training.config import TrainConfig, algorithm_class, load_config, resolve_policy_kwargs
from crawler_gym.usage import import_extra, output_dir

VEC_ENV_KINDS = ("shared", "subproc", "dummy")  # shared: SharedMemoryVecEnv (training/vec_env.py)


@dataclass
class TrainArgs:
    algo: str
    env_id: str
    seed: int = 0
    timesteps: int | None = None
    action_mode: str = "absolute"
    n_envs: int | None = None
    run_dir: str | None = None
    config_path: str | None = None
    resume: str | None = None
    eval_freq: int = 10_000
    eval_episodes: int = 10
    eval_envs: int = 1  # validation episodes on this many envs at once (worker processes when > 1)
    checkpoint_freq: int = 50_000
    progress_bar: bool = True
    vec_env: str = "shared"  # one of VEC_ENV_KINDS
    workers: int | None = None  # worker processes of the "shared" vec env (default: the usable cores, at most n_envs)
    curriculum: bool = False  # training envs follow a difficulty curriculum (training/curriculum.py)
    # torch threads for the gradient updates (UpdateThreadsCallback; None: the config's ``callback``, else 1);
    # collection keeps one
    update_threads: int | None = None


def worker_env(env_id: str, **env_kwargs: Any):
    """An env for one vec-env slot, made where it runs (a worker process, or this process).

    One torch thread there too: a worker imports torch with SB3's worker module, and torch's default
    of a thread per core would contend with the other processes if anything in it ran torch.
    """
    import sys

    import gymnasium as gym

    if "torch" in sys.modules:
        sys.modules["torch"].set_num_threads(1)
    return gym.make(f"crawler_gym:{env_id}", **env_kwargs)


def wrap_env(env: Any, env_wrapper: tuple[tuple[str, dict[str, Any]], ...] = (), curriculum: bool = False):
    """``env`` in the config's training wrappers, then (outermost) the difficulty curriculum."""
    from crawler_gym.training.curriculum import DifficultyCurriculum
    from crawler_gym.training.wrappers import apply_wrappers

    env = apply_wrappers(env, list(env_wrapper))
    return DifficultyCurriculum(env) if curriculum else env


def make_vec_env(
    env_id: str,
    n_envs: int,
    seed: int,
    env_kwargs: dict[str, Any],
    kind: str = "shared",
    curriculum: bool = False,
    env_wrapper: list[tuple[str, dict[str, Any]]] | None = None,
    workers: int | None = None,
):
    """``n_envs`` envs: ``kind="shared"``, split over ``workers`` spawned processes (default: the
    usable cores, at most ``n_envs``) that step several envs each (:class:`SharedMemoryVecEnv`);
    ``"subproc"``, SB3's one spawned process an env; ``"dummy"``, all in this process (a single env
    always steps here: no worker to wait for). Each env in the config's ``env_wrapper`` wrappers
    and, with ``curriculum``, a :class:`~crawler_gym.training.curriculum.DifficultyCurriculum`."""
    from stable_baselines3.common.env_util import make_vec_env as sb3_make_vec_env
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv

    from crawler_gym.training.vec_env import SharedMemoryVecEnv

    if kind not in VEC_ENV_KINDS:
        raise ValueError(f"vec_env={kind!r} is not one of {VEC_ENV_KINDS}")
    if workers is not None and not 1 <= workers <= n_envs:
        raise ValueError(f"workers={workers} must be between 1 and n_envs={n_envs}")
    vec_env_cls, vec_env_kwargs = DummyVecEnv, None
    if kind == "shared" and n_envs > 1:
        vec_env_cls, vec_env_kwargs = SharedMemoryVecEnv, {"n_workers": workers}
    elif kind == "subproc" and n_envs > 1:
        vec_env_cls, vec_env_kwargs = SubprocVecEnv, {"start_method": "spawn"}
    return sb3_make_vec_env(
        functools.partial(worker_env, env_id),
        n_envs=n_envs,
        seed=seed,
        env_kwargs=env_kwargs,
        vec_env_cls=vec_env_cls,
        vec_env_kwargs=vec_env_kwargs,
        wrapper_class=functools.partial(wrap_env, env_wrapper=tuple(env_wrapper or ()), curriculum=curriculum)
        if env_wrapper or curriculum
        else None,
    )


def configure_torch() -> None:
    """The training process's torch settings, for throughput (neither changes what is computed):

    * one thread: the env workers use the other cores, and torch's thread pool spinning beside them
      cost a fifth of the throughput (477 against 602 env steps/s, CrawlerMixed-v0, 2 workers, 2 cores);
      ``--update-threads`` gives the updates more, while the workers wait (``UpdateThreadsCallback``);
    * no argument validation in ``torch.distributions`` (for the rest of the process): SB3 builds a
      Normal every policy call, and checking its parameters, which only raises on bad ones, was about
      a seventh of a rollout step's forward (319 against 276 us, docs/training.md).
    """
    import torch

    torch.set_num_threads(1)
    torch.distributions.Distribution.set_default_validate_args(False)


def config_callbacks(cfg: TrainConfig, update_threads: int | None = None) -> list[Any]:
    """The callbacks the config's ``callback`` names; ``update_threads``, when given, replaces the
    config's :class:`~crawler_gym.training.callbacks.UpdateThreadsCallback` (1: none, collection's one thread)."""
    import importlib

    from crawler_gym.training.callbacks import UpdateThreadsCallback

    made = []
    for path, kwargs in cfg.callback:
        module, name = path.rsplit(".", 1)
        made.append(getattr(importlib.import_module(module), name)(**kwargs))
    if update_threads is not None:
        made = [c for c in made if not isinstance(c, UpdateThreadsCallback)]
        made += [UpdateThreadsCallback(update_threads)] if update_threads > 1 else []
    return made


def new_model(cfg: TrainConfig, env: Any, seed: int, tensorboard_log: str | None = None):
    """The algorithm of ``cfg`` on ``env`` with the config's policy, policy_kwargs and hyperparameters."""
    return algorithm_class(cfg.algo)(
        cfg.policy,
        env,
        seed=seed,
        verbose=0,
        tensorboard_log=tensorboard_log,
        policy_kwargs=resolve_policy_kwargs(cfg.policy_kwargs),
        **cfg.hyperparams,
    )


def train(args: TrainArgs) -> Path:
    """Train (or resume) and return the run folder."""
    import_extra("stable_baselines3", "training")  # it brings torch; a one-line error when the extra is missing
    import_extra("tensorboard", "training's TensorBoard logs")
    if args.progress_bar:
        import_extra("tqdm", "the training progress bar (or pass --no-progress-bar)")
        import_extra("rich", "the training progress bar (or pass --no-progress-bar)")
    from stable_baselines3.common.callbacks import CallbackList, CheckpointCallback
    from stable_baselines3.common.vec_env import VecNormalize

    from crawler_gym.training.callbacks import CrawlerMetricsCallback
    from crawler_gym.training.ledger import ContinuingEvalCallback, SegmentLedgerCallback, run_totals

    cfg: TrainConfig = load_config(args.algo, args.env_id, args.config_path)
    n_envs = args.n_envs or cfg.n_envs
    timesteps = args.timesteps or cfg.n_timesteps
    env_kwargs = {**cfg.env_kwargs, "action_mode": args.action_mode}
    run_dir = Path(args.run_dir or f"runs/{args.algo}-{args.action_mode}-{args.env_id}-s{args.seed}")
    if args.resume is None and (run_dir / "model.zip").exists():
        raise FileExistsError(f"{run_dir} already holds a trained model; pass --resume or another --run-dir")
    output_dir(run_dir, "--run-dir")
    if (
        args.resume is None or not (run_dir / "args.yml").exists()
    ):  # a resume keeps the first command's; segments.json has each
        (run_dir / "args.yml").write_text(yaml.safe_dump(asdict(args), sort_keys=False))
    (run_dir / "config.yml").write_text(
        yaml.safe_dump(json.loads(json.dumps(asdict(cfg), default=str)), sort_keys=False)
    )
    configure_torch()

    steps_done = _steps_of(args.resume) if args.resume else 0
    env = make_vec_env(
        args.env_id,
        n_envs,
        args.seed + steps_done,
        env_kwargs,
        args.vec_env,
        curriculum=args.curriculum,
        env_wrapper=cfg.env_wrapper,
        workers=args.workers,
    )
    # One validation env steps in this process while the workers wait; more run in workers of their own
    # (the episodes then come from several seeded envs, so other validation levels than with one).
    # The training wrappers too (as rl-zoo does), so that its rewards are the training's; never the curriculum.
    eval_env = make_vec_env(
        args.env_id,
        args.eval_envs,
        args.seed + 10_000,
        {**env_kwargs, "split": "validation"},
        args.vec_env,
        env_wrapper=cfg.env_wrapper,
    )
    if cfg.normalize is not None:
        if args.resume:
            env = VecNormalize.load(str(_vecnormalize_beside(args.resume)), env)
        else:
            env = VecNormalize(env, **cfg.normalize)
        # The same observation keys as the training env's: SB3 copies its statistics over before each
        # validation run, and they hold only the keys it normalises (SAC's config leaves the map raw).
        eval_env = VecNormalize(
            eval_env, training=False, norm_obs=env.norm_obs, norm_obs_keys=env.norm_obs_keys, norm_reward=False
        )

    if args.resume:
        model = algorithm_class(args.algo).load(args.resume, env=env, tensorboard_log=str(run_dir / "tb"))
    else:
        model = new_model(cfg, env, args.seed, tensorboard_log=str(run_dir / "tb"))

    callbacks = CallbackList(
        [
            CrawlerMetricsCallback(),
            *config_callbacks(cfg, args.update_threads),
            CheckpointCallback(
                save_freq=max(args.checkpoint_freq // n_envs, 1),
                save_path=str(run_dir / "checkpoints"),
                name_prefix="model",
                save_vecnormalize=cfg.normalize is not None,
            ),
            SegmentLedgerCallback(run_dir, asdict(args), every=args.checkpoint_freq),
            ContinuingEvalCallback(
                eval_env,
                n_eval_episodes=args.eval_episodes,
                eval_freq=max(args.eval_freq // n_envs, 1),
                log_path=str(run_dir),
                best_model_save_path=str(run_dir),
                deterministic=True,
                verbose=0,
            ),
        ]
    )
    model.learn(
        total_timesteps=timesteps,
        callback=callbacks,
        progress_bar=args.progress_bar,
        reset_num_timesteps=args.resume is None,
        tb_log_name="run",
    )
    model.save(run_dir / "model.zip")
    if cfg.normalize is not None:
        env.save(str(run_dir / "vecnormalize.pkl"))
    (run_dir / "summary.json").write_text(json.dumps(run_totals(run_dir), indent=2))
    env.close()
    eval_env.close()
    return run_dir


def _steps_of(model_path: str) -> int:
    """The env steps a saved model had trained (SB3 stores them in the zip's ``data``)."""
    import zipfile

    with zipfile.ZipFile(model_path) as archive:
        return int(json.loads(archive.read("data"))["num_timesteps"])


def _vecnormalize_beside(model_path: str) -> Path:
    """The normalisation file saved with a model or checkpoint (SB3's naming for checkpoints)."""
    path = Path(model_path)
    candidates = [path.parent / "vecnormalize.pkl"]
    if path.stem.startswith("model_") and path.stem.endswith("_steps"):
        steps = path.stem[len("model_") : -len("_steps")]
        candidates.insert(0, path.parent / f"model_vecnormalize_{steps}_steps.pkl")
    for candidate in candidates:
        if candidate.exists():
            return candidate
    raise FileNotFoundError(
        f"no normalisation statistics beside {model_path} (looked for {[str(c) for c in candidates]})"
    )
