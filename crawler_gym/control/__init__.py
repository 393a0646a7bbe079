"""The paper's controller and the baselines, as policies.

Every policy has the SB3 call ``predict(obs, state=None, episode_start=None, deterministic=True)
-> (action, state)`` and accepts one observation or a batch (VecEnv). Build one for an env with
:func:`make_policy`: the geometric controller (and ``residual-random``, which adds to it) then
gets the env's :class:`LevelMap` (``env.unwrapped.level_map()``: the level's elevation map and the
robot's pose, the layers computed once per level) as its ``level_map`` argument; built with
``level_map=None`` they need only observations and a RobotSpec (the controller then computes its
layers on each observation's patch). Which policies read a level map: :data:`LEVEL_MAP_POLICIES`.
"""

from __future__ import annotations

from typing import Any

from crawler_gym.contract import LEVEL_MAP_POLICIES, POLICY_NAMES
from crawler_gym.control.base import AngleActionPolicy
from crawler_gym.control.baselines import FixedPolicy, RandomPolicy, ResidualRandomPolicy, SyncedPolicy
from crawler_gym.control.geometric import GeometricController, GeometricPlan, reference_controller
from crawler_gym.control.level_map import LevelMap
from crawler_gym.robot.spec import DEFAULT_SPEC, RobotSpec

__all__ = [
    "AngleActionPolicy",
    "FixedPolicy",
    "GeometricController",
    "GeometricPlan",
    "LEVEL_MAP_POLICIES",
    "LevelMap",
    "RandomPolicy",
    "ResidualRandomPolicy",
    "SyncedPolicy",
    "make_policy",
    "reference_controller",
]

_MISSING = object()


def _env_attr(env: Any, name: str, default: Any = _MISSING) -> Any:
    """An attribute of the (unwrapped) env, or of the first sub-env of a vector env."""
    for holder in (getattr(env, "unwrapped", env), env):
        value = getattr(holder, name, _MISSING)
        if value is not _MISSING:
            return value
    get_attr = getattr(env, "get_attr", None)  # SB3 VecEnv and Gymnasium vector envs
    if callable(get_attr):
        try:
            return get_attr(name)[0]
        except (AttributeError, IndexError, KeyError):
            pass
    if default is _MISSING:
        raise ValueError(f"cannot read {name!r} from env {env!r}")
    return default


def _env_settings(env: Any) -> dict[str, Any]:
    """spec, action_mode, control, control_dt_s, residual_scale of an env (defaults where it lacks them)."""
    mapper = _env_attr(env, "actions", None)
    # gym.make overwrites env.unwrapped.spec with its EnvSpec, so prefer the action mapper's RobotSpec
    candidates = (getattr(mapper, "spec", None), _env_attr(env, "robot_spec", None), _env_attr(env, "spec", None))
    robot = next((c for c in candidates if isinstance(c, RobotSpec)), DEFAULT_SPEC)
    settings: dict[str, Any] = {"spec": robot}
    settings["action_mode"] = _env_attr(env, "action_mode", "absolute")
    control = _env_attr(env, "control", None)
    if control is None:
        space = _env_attr(env, "single_action_space", None) or _env_attr(env, "action_space")
        size = int(space.shape[-1])
        if size not in (4, 6):
            raise ValueError(f"cannot infer control mode from an action space of size {size} (expected 4 or 6)")
        control = "flippers" if size == 4 else "full"
    settings["control"] = control
    if mapper is not None and hasattr(mapper, "control_dt_s"):
        settings["control_dt_s"] = mapper.control_dt_s
        settings["residual_scale"] = mapper.residual_scale
    return settings


def make_policy(name: str, env: Any, **kwargs: Any) -> AngleActionPolicy:
    """Build policy ``name`` (one of :data:`POLICY_NAMES`) for ``env``'s spaces, action mode and control.

    Extra keyword arguments go to the policy's constructor, e.g. ``make_policy("fixed", env,
    angle_deg=30)`` or ``make_policy("random", env, seed=0)`` (``residual-random`` takes a seed too). In residual mode a policy that needs
    the env's reference gets :func:`reference_controller`'s angles, those the env adds residuals to.

    The policies of :data:`LEVEL_MAP_POLICIES` get the env's level map (``level_map=
    env.unwrapped.level_map()``, a :class:`LevelMap`): ``predict(obs)`` then plans for the env's
    current step, so give it the observations the env returns. A vector env in this process gives
    one level map per observation of a batch; for one whose envs live in other processes
    (SubprocVecEnv) a policy that reads the level map (those, and any policy's residual reference)
    raises, unless ``level_map=None``: the layers then come from each observation's patch. ``fixed``
    and ``random`` in absolute mode read no level map and work on any vector env.
    """
    if name not in POLICY_NAMES:
        raise ValueError(f"unknown policy {name!r}; allowed: {list(POLICY_NAMES)} (or an SB3 model path in the CLI)")
    kind: type[AngleActionPolicy] = {
        "geometric": GeometricController,
        "fixed": FixedPolicy,
        "synced": SyncedPolicy,
        "random": RandomPolicy,
        "residual-random": ResidualRandomPolicy,
    }[name]
    settings = {**_env_settings(env), **kwargs}
    explicit_level_map = settings.pop("level_map", _MISSING)
    needs_reference = (
        settings["action_mode"] == "residual" and kind.uses_reference and settings.get("reference") is None
    )
    reads_map = getattr(kind, "reads_level_map", False)
    if needs_reference or reads_map:  # only these read the level map: the others work on any vector env
        level_map = _level_map_of(env) if explicit_level_map is _MISSING else explicit_level_map
        if needs_reference:
            settings["reference"] = reference_controller(settings["spec"], level_map=level_map).flipper_angles_rad
        if reads_map:
            settings["level_map"] = level_map
    return kind(**settings)


def _level_map_of(env: Any) -> LevelMap | list[LevelMap] | None:
    """The env's level map (``env.unwrapped.level_map()``), one per sub-env of an in-process vector env
    (one per observation of a batch), or None (an env without one: the layers come from the patch)."""
    sub_envs = getattr(env, "envs", None)  # SB3's DummyVecEnv, Gymnasium's SyncVectorEnv
    if sub_envs is not None:
        levels = [getattr(e, "unwrapped", e) for e in sub_envs]
        return [e.level_map() for e in levels] if all(callable(getattr(e, "level_map", None)) for e in levels) else None
    unwrapped = getattr(env, "unwrapped", env)
    if callable(getattr(unwrapped, "level_map", None)):
        return unwrapped.level_map()
    if callable(getattr(env, "env_method", None)) or callable(getattr(env, "call", None)):
        raise ValueError(
            f"make_policy needs each env's level map, which {type(env).__name__} keeps in other processes: "
            "build the policy inside each worker, use DummyVecEnv, or pass level_map=None to compute the "
            "layers on each observation's patch"
        )
    return None
