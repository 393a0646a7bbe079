"""Per-episode records and their aggregation by family and difficulty bucket.

An :class:`EpisodeRecorder` follows one episode through the Gymnasium loop
(``reset`` -> ``step`` ... until ``terminated or truncated``) and reads only ``info`` keys of the
public contract (:mod:`crawler_gym.contract`): its ``REQUIRED_INFO_KEYS`` (``success``,
``termination_reason``, ``progress``, ``roll_rad``, ``pitch_rad``, ``flipper_collisions``) and,
when present, ``terrain``, ``level_seed``, ``time_s`` and the costs (:data:`INFO_COST_KEYS`); for
the energy, also the optional keys below.

Optional ``info`` keys (an env that provides them gets more precise records)
----------------------------------------------------------------------------
The contract carries no joint torques, so the flipper energy comes from the first of these that
the env reports (``EpisodeRecord.energy_source`` says which one was used; ``None`` if none):

========================  ==========================================================  ==============
key                       meaning                                                     energy_source
========================  ==========================================================  ==============
``flipper_energy_j``      mechanical energy of the four flipper drives since reset,   ``"info_energy"``
                          sum over joints of the integral of abs(torque * speed), J
``flipper_power_w``       the same power at this control step, W (integrated * dt)    ``"info_power"``
``flipper_torques_nm`` +  four joint torques, N m, and four joint speeds, rad/s, at   ``"torque_speed"``
``flipper_speeds_radps``  this step (sum of abs(torque * speed) integrated * dt)
========================  ==========================================================  ==============

``time_s`` (simulated seconds since reset), when present, gives the time to goal; otherwise it is
``steps * dt_s`` with the env's control period ``dt_s``.

Costs (what the episode cost the robot)
---------------------------------------
The record copies these ``info`` keys of the contract from the episode's last ``info``; each is
accumulated since reset by the env (definitions in :mod:`crawler_gym.envs.costs`), and a field is
``None`` when the env does not report its key (a third-party env, a record written before the key
existed): ``flipper_wall_contact_s``, ``distance_driven_m``, ``progress_m``,
``max_abs_roll_over_terrain_rad``, ``rms_roll_over_terrain_rad``, ``max_abs_pitch_over_terrain_rad``,
``rms_pitch_over_terrain_rad``, ``rms_angular_rate_radps``, ``rms_flipper_jerk_radps3``,
``stall_time_s`` (:data:`INFO_COST_KEYS`), and ``time_budget_s``, the level's time budget that
ended the episode if it ran out (:data:`INFO_OUTCOME_KEYS`). From them and the energy the record derives (:data:`DERIVED_FIELDS`,
computed from the stored fields, so a record read back or written before them has them too)

====================================  =========================================================  =====
field                                 definition                                                 unit
====================================  =========================================================  =====
``flipper_collisions_per_m``          ``flipper_collisions / distance_driven_m``                 1/m
``flipper_wall_contact_s_per_m``      ``flipper_wall_contact_s / distance_driven_m``             s/m
``energy_j_per_m``                    ``energy_j / distance_driven_m``                           J/m
``mean_flipper_power_w``              ``energy_j / duration_s``                                  W
====================================  =========================================================  =====

The per-metre figures divide by the path driven (the cost of transport), and are ``None`` when the
robot drove less than :data:`MIN_DISTANCE_FOR_RATES_M` (a robot stuck at its start has no cost
per metre, and a few millimetres would blow one episode up to dominate a mean); ``progress_m`` is
recorded too, for figures per metre of course instead.

:func:`summarise_group` gives each cost (:data:`COST_FIELDS`) as a mean over the episodes that
report it, with a percentile-bootstrap interval over those episodes (:class:`CostMean`), once over
all the group's episodes (``costs``) and once over its successful ones (``costs_of_success``: what
success cost, the figure to rank by; a failure's costs stop wherever it failed).
"""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import asdict, dataclass, field, fields
from typing import Any

import numpy as np

from crawler_gym.contract import ENV_TABLE, REQUIRED_INFO_KEYS, TERMINATION_REASONS
from crawler_gym.evaluation.stats import Interval, bootstrap_rng, mean_interval, wilson_interval

# Name used in counts for an episode that ended by truncation (time limit) with no reason set.
TRUNCATED_REASON = "time_limit"

# Family of each contract id; CrawlerMixed reports the family it drew in info["terrain"]["family"].
ENV_FAMILIES: dict[str, str] = {entry.env_id: entry.family for entry in ENV_TABLE}

DEFAULT_BUCKET_EDGES: tuple[float, ...] = (0.0, 0.2, 0.4, 0.6, 0.8, 1.0)

# The cost keys of info a record copies (from the episode's last info; None where the env has none).
INFO_COST_KEYS: tuple[str, ...] = (
    "flipper_wall_contact_s",
    "distance_driven_m",
    "progress_m",
    "max_abs_roll_over_terrain_rad",
    "rms_roll_over_terrain_rad",
    "max_abs_pitch_over_terrain_rad",
    "rms_pitch_over_terrain_rad",
    "rms_angular_rate_radps",
    "rms_flipper_jerk_radps3",
    "stall_time_s",
)
# The info keys of the episode's outcome a record copies likewise: the level's time budget (None
# when the episode had only the registered time limit).
INFO_OUTCOME_KEYS: tuple[str, ...] = ("time_budget_s",)
# Below this path length an episode has no per-metre costs (None): see the module docstring.
MIN_DISTANCE_FOR_RATES_M = 0.1
# The record fields computed from the others (EpisodeRecord.__post_init__).
DERIVED_FIELDS: tuple[str, ...] = (
    "flipper_collisions_per_m",
    "flipper_wall_contact_s_per_m",
    "energy_j_per_m",
    "mean_flipper_power_w",
)
# The record fields summarised as means with intervals (GroupSummary.costs and .costs_of_success).
COST_FIELDS: tuple[str, ...] = (
    "energy_j",
    "mean_flipper_power_w",
    "energy_j_per_m",
    "flipper_collisions",
    "flipper_collisions_per_m",
    "flipper_wall_contact_s",
    "flipper_wall_contact_s_per_m",
    "distance_driven_m",
    "max_abs_roll_over_terrain_rad",
    "rms_roll_over_terrain_rad",
    "max_abs_pitch_over_terrain_rad",
    "rms_pitch_over_terrain_rad",
    "rms_angular_rate_radps",
    "rms_flipper_jerk_radps3",
    "stall_time_s",
)
# The cost intervals' bootstrap replicates; the generator is seeded (stats.bootstrap_rng) so that a summary
# is a pure function of its records.
COST_BOOTSTRAP_REPS = 2000


def family_of(env_id: str, terrain: Mapping[str, Any] | None = None) -> str:
    """Family of an episode: ``terrain["family"]`` when the env reports it, else from the env id."""
    if terrain and isinstance(terrain.get("family"), str):
        return str(terrain["family"])
    base_id = env_id.split(":", 1)[-1]
    if base_id in ENV_FAMILIES:
        return ENV_FAMILIES[base_id]
    raise ValueError(
        f"cannot tell the terrain family of env {env_id!r}: give it in the suite entry ('family') or report "
        f"info['terrain']['family']; known ids: {sorted(ENV_FAMILIES)}"
    )


def difficulty_bucket(difficulty: float | None, edges: Sequence[float] = DEFAULT_BUCKET_EDGES) -> str:
    """Label of the half-open bucket ``[lo, hi)`` holding ``difficulty`` (the last one closed)."""
    if difficulty is None:
        return "unset"
    if not edges or list(edges) != sorted(edges) or len(edges) < 2:
        raise ValueError(f"bucket edges must be at least two increasing numbers, got {list(edges)}")
    if not edges[0] <= difficulty <= edges[-1]:
        raise ValueError(f"difficulty {difficulty!r} lies outside the bucket edges [{edges[0]}, {edges[-1]}]")
    index = int(np.searchsorted(np.asarray(edges), difficulty, side="right")) - 1
    index = min(index, len(edges) - 2)
    return f"{edges[index]:.1f}-{edges[index + 1]:.1f}"


def jsonable(value: Any) -> Any:
    """Convert NumPy scalars / arrays and tuples inside ``value`` into plain JSON types."""
    if isinstance(value, Mapping):
        return {str(k): jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return jsonable(value.tolist())
    if isinstance(value, np.bool_):
        return bool(value)
    if isinstance(value, np.integer):
        return int(value)
    if isinstance(value, np.floating):
        return float(value)
    return value


@dataclass
class EpisodeRecord:
    """Outcome of one evaluation episode (SI units; angles in radians)."""

    policy: str
    env_id: str
    family: str
    difficulty: float | None
    level_seed: int | None
    terrain: dict[str, Any]
    success: bool
    termination_reason: str | None
    truncated: bool
    progress: float
    time_to_goal_s: float | None
    max_abs_roll_rad: float
    max_abs_pitch_rad: float
    flipper_collisions: int
    energy_j: float | None
    energy_source: str | None
    episode_return: float
    steps: int
    duration_s: float
    suite: str = ""
    entry_id: str = ""
    run: int = 0  # training seed (or other independent run) of the policy, for bootstrap over runs
    cell: str = ""  # the suite's factorial cell of the level ("" in records written before cells)
    # Costs (module docstring): None where the env did not report them or the record predates them.
    flipper_wall_contact_s: float | None = None
    distance_driven_m: float | None = None
    progress_m: float | None = None
    max_abs_roll_over_terrain_rad: float | None = None
    rms_roll_over_terrain_rad: float | None = None
    max_abs_pitch_over_terrain_rad: float | None = None
    rms_pitch_over_terrain_rad: float | None = None
    rms_angular_rate_radps: float | None = None
    rms_flipper_jerk_radps3: float | None = None
    stall_time_s: float | None = None
    time_budget_s: float | None = None  # the outcome's time budget; None: the registered time limit
    # Derived from the fields above, never given: always consistent with them, and a record
    # written before they existed gets them too (a mean power from its energy and duration).
    flipper_collisions_per_m: float | None = field(default=None, init=False)
    flipper_wall_contact_s_per_m: float | None = field(default=None, init=False)
    energy_j_per_m: float | None = field(default=None, init=False)
    mean_flipper_power_w: float | None = field(default=None, init=False)

    def __post_init__(self) -> None:
        distance = self.distance_driven_m
        if distance is not None and distance >= MIN_DISTANCE_FOR_RATES_M:
            self.flipper_collisions_per_m = self.flipper_collisions / distance
            if self.flipper_wall_contact_s is not None:
                self.flipper_wall_contact_s_per_m = self.flipper_wall_contact_s / distance
            if self.energy_j is not None:
                self.energy_j_per_m = self.energy_j / distance
        if self.energy_j is not None and self.duration_s > 0:
            self.mean_flipper_power_w = self.energy_j / self.duration_s

    @property
    def tipped_over(self) -> bool:
        """Whether the episode ended by tipping over."""
        return self.termination_reason == "tipped_over"

    @property
    def end_reason(self) -> str:
        """Termination reason, or ``"time_limit"`` for a truncated episode without one."""
        if self.termination_reason is not None:
            return self.termination_reason
        return TRUNCATED_REASON if self.truncated else "none"

    def to_dict(self) -> dict[str, Any]:
        """JSON form; the return is stored under ``"return"``."""
        data = jsonable(asdict(self))
        data["return"] = data.pop("episode_return")
        return data

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> EpisodeRecord:
        """Inverse of :meth:`to_dict`; unknown keys are an error naming the allowed ones, and the
        fields with defaults (the costs, added later) may be missing: results files and caches
        written before them still load, with ``None`` costs."""
        data = dict(data)
        if "return" in data:
            data["episode_return"] = data.pop("return")
        for name in DERIVED_FIELDS:  # recomputed from the stored fields
            data.pop(name, None)
        names = {f.name for f in fields(cls) if f.init}
        unknown = sorted(set(data) - names)
        if unknown:
            allowed = sorted((names | set(DERIVED_FIELDS)) - {"episode_return"}) + ["return"]
            raise ValueError(f"unknown episode record keys {unknown}; allowed: {allowed}")
        return cls(**data)


@dataclass
class EpisodeRecorder:
    """Accumulates an :class:`EpisodeRecord` from the Gymnasium loop of one episode.

    ``dt_s`` is the env's control period (simulated seconds per ``step``).
    """

    policy: str
    env_id: str
    family: str
    dt_s: float
    difficulty: float | None = None
    level_seed: int | None = None
    suite: str = ""
    entry_id: str = ""
    run: int = 0
    cell: str = ""
    _terrain: dict[str, Any] = field(default_factory=dict, init=False)
    _steps: int = field(default=0, init=False)
    _return: float = field(default=0.0, init=False)
    _max_roll: float = field(default=0.0, init=False)
    _max_pitch: float = field(default=0.0, init=False)
    _time_to_goal_s: float | None = field(default=None, init=False)
    _energy_j: float = field(default=0.0, init=False)
    _energy_source: str | None = field(default=None, init=False)
    _last_info: dict[str, Any] | None = field(default=None, init=False)
    _terminated: bool = field(default=False, init=False)
    _truncated: bool = field(default=False, init=False)
    _started: bool = field(default=False, init=False)

    def __post_init__(self) -> None:
        if not (math.isfinite(self.dt_s) and self.dt_s > 0.0):
            raise ValueError(f"dt_s must be a positive number of seconds, got {self.dt_s!r}")

    @property
    def done(self) -> bool:
        """Whether the episode has ended (terminated or truncated)."""
        return self._terminated or self._truncated

    def reset(self, obs: Any, info: Mapping[str, Any]) -> None:
        """Start the episode from ``env.reset``'s return."""
        del obs  # records are built from info only; obs is accepted to mirror the loop
        self._check_info(info)
        self._terrain = dict(jsonable(info.get("terrain") or {}))
        if self.level_seed is None and info.get("level_seed") is not None:
            self.level_seed = int(info["level_seed"])
        self._steps, self._return = 0, 0.0
        self._max_roll = self._max_pitch = 0.0
        self._time_to_goal_s, self._energy_j, self._energy_source = None, 0.0, None
        self._terminated = self._truncated = False
        self._started = True
        self._observe_pose(info)
        self._last_info = dict(info)

    def step(self, obs: Any, reward: float, terminated: bool, truncated: bool, info: Mapping[str, Any]) -> None:
        """Add one ``env.step`` return."""
        del obs
        if not self._started:
            raise RuntimeError("EpisodeRecorder.step called before reset")
        if self.done:
            raise RuntimeError("EpisodeRecorder.step called after the episode ended; call reset first")
        self._check_info(info)
        self._steps += 1
        self._return += float(reward)
        self._observe_pose(info)
        self._add_energy(info)
        if bool(info["success"]) and self._time_to_goal_s is None:
            self._time_to_goal_s = float(info["time_s"]) if "time_s" in info else self._steps * self.dt_s
        self._terminated, self._truncated = bool(terminated), bool(truncated)
        self._last_info = dict(info)

    def finish(self) -> EpisodeRecord:
        """The record of the episode so far (normally called once ``done``)."""
        if self._last_info is None:
            raise RuntimeError("EpisodeRecorder.finish called before reset")
        info = self._last_info
        duration_s = float(info["time_s"]) if "time_s" in info else self._steps * self.dt_s
        reason = info["termination_reason"]
        return EpisodeRecord(
            policy=self.policy,
            env_id=self.env_id,
            family=self.family,
            difficulty=None if self.difficulty is None else float(self.difficulty),
            level_seed=self.level_seed,
            terrain=self._terrain,
            success=bool(info["success"]),
            termination_reason=None if reason is None else str(reason),
            truncated=self._truncated,
            progress=float(info["progress"]),
            time_to_goal_s=self._time_to_goal_s if bool(info["success"]) else None,
            max_abs_roll_rad=self._max_roll,
            max_abs_pitch_rad=self._max_pitch,
            flipper_collisions=int(info["flipper_collisions"]),
            energy_j=self._energy_j if self._energy_source is not None else None,
            energy_source=self._energy_source,
            episode_return=self._return,
            steps=self._steps,
            duration_s=duration_s,
            suite=self.suite,
            entry_id=self.entry_id,
            run=self.run,
            cell=self.cell,
            **self._costs(info),
        )

    def _costs(self, info: Mapping[str, Any]) -> dict[str, float | None]:
        """The cost keys of ``info`` as numbers, None for those it lacks; a value that is no
        finite number >= 0 is the env's error, reported as such."""
        out: dict[str, float | None] = {}
        for key in (*INFO_COST_KEYS, *INFO_OUTCOME_KEYS):
            value = info.get(key)
            if value is not None:
                ok = isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(
                    value, (bool, np.bool_)
                )
                if not (ok and math.isfinite(value) and value >= 0):
                    raise ValueError(
                        f"info[{key!r}] = {value!r} (env {self.env_id!r}) must be a finite number >= 0 or absent"
                    )
                value = float(value)
            out[key] = value
        return out

    def _check_info(self, info: Mapping[str, Any]) -> None:
        missing = [key for key in REQUIRED_INFO_KEYS if key not in info]
        if missing:
            raise KeyError(
                f"info lacks the contract keys {missing} (env {self.env_id!r}); every info needs {list(REQUIRED_INFO_KEYS)}"
            )
        reason = info["termination_reason"]
        if reason not in TERMINATION_REASONS:
            raise ValueError(f"info['termination_reason'] = {reason!r} is not one of {list(TERMINATION_REASONS)}")

    def _observe_pose(self, info: Mapping[str, Any]) -> None:
        roll, pitch = abs(float(info["roll_rad"])), abs(float(info["pitch_rad"]))
        # A physics error can leave NaN angles: skip them rather than poison the maximum.
        if math.isfinite(roll):
            self._max_roll = max(self._max_roll, roll)
        if math.isfinite(pitch):
            self._max_pitch = max(self._max_pitch, pitch)

    def _add_energy(self, info: Mapping[str, Any]) -> None:
        if "flipper_energy_j" in info:
            self._energy_j, self._energy_source = float(info["flipper_energy_j"]), "info_energy"
        elif "flipper_power_w" in info:
            self._energy_j += abs(float(info["flipper_power_w"])) * self.dt_s
            self._energy_source = "info_power"
        elif "flipper_torques_nm" in info and "flipper_speeds_radps" in info:
            torque = np.asarray(info["flipper_torques_nm"], dtype=np.float64)
            speed = np.asarray(info["flipper_speeds_radps"], dtype=np.float64)
            if torque.shape != speed.shape:
                raise ValueError(
                    f"flipper_torques_nm {torque.shape} and flipper_speeds_radps {speed.shape} differ in shape"
                )
            self._energy_j += float(np.sum(np.abs(torque * speed))) * self.dt_s
            self._energy_source = "torque_speed"


@dataclass(frozen=True)
class CostMean:
    """Mean of one cost over the episodes that report it, with its percentile-bootstrap interval."""

    mean: Interval
    episodes: int


def cost_means(records: Sequence[EpisodeRecord], confidence: float = 0.95) -> dict[str, CostMean | None]:
    """Each of :data:`COST_FIELDS`: its mean over the ``records`` where it is not None (episodes
    resampled with replacement, :data:`COST_BOOTSTRAP_REPS` times from ``stats.bootstrap_rng()``, one
    fresh generator per cost); None where no record has it."""
    out: dict[str, CostMean | None] = {}
    for name in COST_FIELDS:
        values = [float(v) for v in (getattr(r, name) for r in records) if v is not None]
        if not values:
            out[name] = None
            continue
        rng = bootstrap_rng()
        interval = mean_interval(np.asarray(values)[:, None], rng, COST_BOOTSTRAP_REPS, confidence)
        out[name] = CostMean(mean=interval, episodes=len(values))
    return out


@dataclass(frozen=True)
class GroupSummary:
    """Aggregate of the episodes sharing one key (e.g. family and difficulty bucket)."""

    key: dict[str, Any]
    episodes: int
    successes: int
    success: Interval
    mean_progress: float
    tip_overs: int
    tip_over_rate: float
    termination_counts: dict[str, int]
    flipper_collisions: int
    mean_flipper_collisions: float
    mean_time_to_goal_s: float | None
    mean_energy_j: float | None
    mean_max_abs_roll_rad: float
    mean_max_abs_pitch_rad: float
    costs: dict[str, CostMean | None] = field(default_factory=dict)  # over every episode (cost_means)
    costs_of_success: dict[str, CostMean | None] = field(default_factory=dict)  # over the successful ones

    def to_dict(self) -> dict[str, Any]:
        """JSON form."""
        data = asdict(self)
        data["success"] = self.success.as_dict()
        return jsonable(data)


GROUP_FIELDS: tuple[str, ...] = ("policy", "env_id", "family", "bucket", "suite", "run")


def _group_value(record: EpisodeRecord, name: str, edges: Sequence[float]) -> Any:
    if name == "bucket":
        return difficulty_bucket(record.difficulty, edges)
    if name not in GROUP_FIELDS:
        raise ValueError(f"cannot group by {name!r}; allowed: {list(GROUP_FIELDS)}")
    return getattr(record, name)


def summarise_group(key: Mapping[str, Any], records: Sequence[EpisodeRecord], confidence: float = 0.95) -> GroupSummary:
    """Success rate with a Wilson interval and the other aggregates of ``records``."""
    if not records:
        raise ValueError(f"no episodes to summarise for {dict(key)}")
    n = len(records)
    successes = sum(r.success for r in records)
    tip_overs = sum(r.tipped_over for r in records)
    collisions = sum(r.flipper_collisions for r in records)
    times = [r.time_to_goal_s for r in records if r.time_to_goal_s is not None]
    energies = [r.energy_j for r in records if r.energy_j is not None]
    counts = Counter(r.end_reason for r in records)
    return GroupSummary(
        key=dict(key),
        episodes=n,
        successes=successes,
        success=wilson_interval(successes, n, confidence),
        mean_progress=float(np.mean([r.progress for r in records])),
        tip_overs=tip_overs,
        tip_over_rate=tip_overs / n,
        termination_counts=dict(sorted(counts.items())),
        flipper_collisions=collisions,
        mean_flipper_collisions=collisions / n,
        mean_time_to_goal_s=float(np.mean(times)) if times else None,
        mean_energy_j=float(np.mean(energies)) if energies else None,
        mean_max_abs_roll_rad=float(np.mean([r.max_abs_roll_rad for r in records])),
        mean_max_abs_pitch_rad=float(np.mean([r.max_abs_pitch_rad for r in records])),
        costs=cost_means(records, confidence),
        costs_of_success=cost_means([r for r in records if r.success], confidence),
    )


def aggregate(
    records: Iterable[EpisodeRecord],
    by: Sequence[str] = ("family", "bucket"),
    bucket_edges: Sequence[float] = DEFAULT_BUCKET_EDGES,
    confidence: float = 0.95,
) -> list[GroupSummary]:
    """Summaries grouped by the record fields ``by`` (``"bucket"`` = difficulty bucket), sorted by key.

    ``by=()`` gives one summary over every record.
    """
    groups: dict[tuple[Any, ...], list[EpisodeRecord]] = {}
    for record in records:
        key = tuple(_group_value(record, name, bucket_edges) for name in by)
        groups.setdefault(key, []).append(record)
    return [
        summarise_group(dict(zip(by, key)), groups[key], confidence)
        for key in sorted(groups, key=lambda k: tuple(str(v) for v in k))
    ]
