"""Evaluation suites: fixed lists of scenarios (env id, difficulty, level seed, terrain overrides).

A suite file is YAML (the built-in ones are package data, ``crawler_gym/data/suites/``)::

    name: smoke                      # required, [A-Za-z0-9_-]+
    description: ...                 # optional
    split: test                      # level-seed split the envs are made with (default "test")
    bucket_edges: [0, 0.2, 0.4, 0.6, 0.8, 1.0]   # optional, for aggregation by difficulty
    defaults:                        # optional, merged into every entry (entries win)
      env_kwargs: {}                 #   extra gym.make kwargs (e.g. action_mode, speed_range_mps)
      max_episode_steps: null        #   overrides the registered time limit
    groups:                          # compact form: one env, fixed seeds per difficulty
      - env_id: CrawlerStep-v0
        family: step                 #   optional; derived from the id when omitted
        cell: step-up0.30-a45        #   optional: the factorial cell its levels belong to
        terrain: {}                  #   optional overrides shared by the group
        levels:
          - {difficulty: 0.1, level_seeds: [2147483648, ...]}
    entries:                         # explicit scenarios
      - {id: step_h030_a45, env_id: CrawlerStep-v0, difficulty: 0.5, level_seed: 2147483648,
         terrain: {height_m: 0.3, approach_deg: 45}}

A *cell* is a set of levels that differ only by their seed (one point of a factorial grid: a step
height and approach; by default the family and difficulty). The leaderboard leaves out of its
headline the cells where every policy has the same outcome.

Each expanded :class:`SuiteEntry` is one episode: ``gym.make(env_id, split=split, **env_kwargs)``
then ``reset(seed=level_seed, options={"level_seed": level_seed, "difficulty": difficulty,
"terrain": terrain})``.
"""

from __future__ import annotations

import hashlib
import json
import math
import re
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from crawler_gym.contract import SPLITS
from crawler_gym.evaluation.metrics import DEFAULT_BUCKET_EDGES, family_of, jsonable

SUITE_NAMES: tuple[str, ...] = ("smoke", "standard", "validation", "robustness", "paper")
_NAME_RE = re.compile(r"^[A-Za-z0-9_.-]+$")
_SUITE_KEYS = {"name", "description", "split", "bucket_edges", "defaults", "groups", "entries"}
_DEFAULT_KEYS = {"env_kwargs", "max_episode_steps"}
_GROUP_KEYS = {"env_id", "family", "cell", "terrain", "levels", "env_kwargs", "max_episode_steps", "tags"}
_LEVEL_KEYS = {"difficulty", "level_seeds"}
_ENTRY_KEYS = {
    "id",
    "env_id",
    "family",
    "cell",
    "difficulty",
    "level_seed",
    "terrain",
    "env_kwargs",
    "max_episode_steps",
    "tags",
}
# Gym kwargs the protocol sets itself; a suite must not override them.
_RESERVED_ENV_KWARGS = {"split", "render_mode"}


class SuiteError(ValueError):
    """A suite file or entry that does not follow the format (the message says where and why)."""


@dataclass(frozen=True)
class SuiteEntry:
    """One scenario of a suite (one evaluation episode)."""

    entry_id: str
    env_id: str
    family: str
    difficulty: float | None
    level_seed: int
    terrain: dict[str, Any] = field(default_factory=dict)
    env_kwargs: dict[str, Any] = field(default_factory=dict)
    max_episode_steps: int | None = None
    tags: tuple[str, ...] = ()
    cell: str = ""  # the factorial cell (see the module docstring); set by the parser, never empty there

    def reset_options(self) -> dict[str, Any]:
        """The ``options`` of ``env.reset`` that place this exact scenario."""
        options: dict[str, Any] = {"level_seed": self.level_seed, "terrain": dict(self.terrain)}
        if self.difficulty is not None:
            options["difficulty"] = self.difficulty
        return options

    def content_hash(self) -> str:
        """Short hash of everything that defines the episode (a changed entry is not a cache hit)."""
        text = json.dumps(jsonable(asdict(self)), sort_keys=True)
        return hashlib.sha256(text.encode()).hexdigest()[:12]


@dataclass(frozen=True)
class Suite:
    """A named, ordered list of scenarios."""

    name: str
    entries: tuple[SuiteEntry, ...]
    split: str = "test"
    description: str = ""
    bucket_edges: tuple[float, ...] = DEFAULT_BUCKET_EDGES
    source: str = ""

    def __len__(self) -> int:
        return len(self.entries)

    @property
    def env_ids(self) -> list[str]:
        """Env ids in order of first appearance."""
        return list(dict.fromkeys(e.env_id for e in self.entries))

    @property
    def families(self) -> list[str]:
        """Families in order of first appearance."""
        return list(dict.fromkeys(e.family for e in self.entries))


def suites_dir() -> Path:
    """The built-in suites: package data (``crawler_gym/data/suites``), found in an installed wheel too."""
    return Path(__file__).resolve().parent.parent / "data" / "suites"


def resolve_suite_path(name_or_path: str | Path) -> Path:
    """A built-in suite name (:data:`SUITE_NAMES`) or a path to a YAML file."""
    text = str(name_or_path)
    if text in SUITE_NAMES or (_NAME_RE.match(text) and not text.endswith((".yaml", ".yml")) and "/" not in text):
        path = suites_dir() / f"{text}.yaml"
        if not path.is_file():
            available = sorted(p.stem for p in suites_dir().glob("*.yaml")) if suites_dir().is_dir() else []
            raise SuiteError(
                f"no built-in suite named {text!r} (looked for {path}); available: {available}, or give a .yaml path"
            )
        return path
    path = Path(text).expanduser()
    if not path.is_file():
        raise SuiteError(
            f"suite file {str(path)!r} does not exist; give one of {list(SUITE_NAMES)} or a path to a .yaml file"
        )
    return path


def load_suite(name_or_path: str | Path) -> Suite:
    """Load and validate a suite by built-in name or path."""
    import yaml

    path = resolve_suite_path(name_or_path)
    try:
        data = yaml.safe_load(path.read_text())
    except yaml.YAMLError as error:
        raise SuiteError(f"{path}: not valid YAML: {error}") from error
    return parse_suite(data, source=str(path))


def parse_suite(data: Any, source: str = "<dict>") -> Suite:
    """Validate a suite given as a mapping (the YAML document) and expand its groups."""
    where = source
    if not isinstance(data, Mapping):
        raise SuiteError(
            f"{where}: a suite must be a mapping with keys {sorted(_SUITE_KEYS)}, got {type(data).__name__}"
        )
    _check_keys(data, _SUITE_KEYS, where)
    name = data.get("name")
    if not isinstance(name, str) or not _NAME_RE.match(name):
        raise SuiteError(f"{where}: 'name' must be a string of letters, digits, '_', '-', '.', got {name!r}")
    split = data.get("split", "test")
    if split not in SPLITS:
        raise SuiteError(f"{where}: split={split!r} is not one of {list(SPLITS)}")
    edges = tuple(float(e) for e in data.get("bucket_edges", DEFAULT_BUCKET_EDGES))
    if len(edges) < 2 or list(edges) != sorted(set(edges)) or edges[0] < 0.0 or edges[-1] > 1.0:
        raise SuiteError(f"{where}: bucket_edges must be >= 2 strictly increasing numbers in [0, 1], got {list(edges)}")
    defaults = data.get("defaults") or {}
    if not isinstance(defaults, Mapping):
        raise SuiteError(f"{where}: 'defaults' must be a mapping, got {defaults!r}")
    _check_keys(defaults, _DEFAULT_KEYS, f"{where}: defaults")

    entries: list[SuiteEntry] = []
    for g_index, group in enumerate(_as_list(data.get("groups"), f"{where}: groups")):
        entries.extend(_expand_group(group, defaults, f"{where}: groups[{g_index}]"))
    for e_index, raw in enumerate(_as_list(data.get("entries"), f"{where}: entries")):
        entries.append(_parse_entry(raw, defaults, f"{where}: entries[{e_index}]"))
    if not entries:
        raise SuiteError(f"{where}: the suite has no scenarios; add 'groups' or 'entries'")
    _check_unique(entries, where)
    for entry in entries:
        _check_seed_split(entry, split, where)
        _check_terrain(entry, where)  # every entry before the first episode, not at its turn
    return Suite(
        name=name,
        entries=tuple(entries),
        split=split,
        description=str(data.get("description", "")),
        bucket_edges=edges,
        source=source,
    )


def _as_list(value: Any, where: str) -> list[Any]:
    if value is None:
        return []
    if not isinstance(value, list):
        raise SuiteError(f"{where} must be a list, got {type(value).__name__}")
    return value


def _check_keys(data: Mapping[str, Any], allowed: set[str], where: str) -> None:
    unknown = sorted(set(data) - allowed)
    if unknown:
        raise SuiteError(f"{where}: unknown key(s) {unknown}; allowed: {sorted(allowed)}")


def _expand_group(group: Any, defaults: Mapping[str, Any], where: str) -> list[SuiteEntry]:
    if not isinstance(group, Mapping):
        raise SuiteError(f"{where} must be a mapping with keys {sorted(_GROUP_KEYS)}")
    _check_keys(group, _GROUP_KEYS, where)
    levels = _as_list(group.get("levels"), f"{where}.levels")
    if not levels:
        raise SuiteError(f"{where}: 'levels' must list at least one {{difficulty, level_seeds}}")
    out: list[SuiteEntry] = []
    base = {k: v for k, v in group.items() if k != "levels"}
    family = group.get("family")
    for l_index, level in enumerate(levels):
        l_where = f"{where}.levels[{l_index}]"
        if not isinstance(level, Mapping):
            raise SuiteError(f"{l_where} must be a mapping with keys {sorted(_LEVEL_KEYS)}")
        _check_keys(level, _LEVEL_KEYS, l_where)
        seeds = _as_list(level.get("level_seeds"), f"{l_where}.level_seeds")
        if not seeds:
            raise SuiteError(f"{l_where}: 'level_seeds' must be a non-empty list of integers")
        for seed in seeds:
            difficulty = level.get("difficulty")
            label = group.get("cell") or f"{family or group.get('env_id', '?')}-d{_difficulty_label(difficulty)}"
            entry_id = f"{label}-s{seed}"
            raw = {**base, "id": entry_id, "difficulty": difficulty, "level_seed": seed}
            out.append(_parse_entry(raw, defaults, f"{l_where} seed {seed!r}"))
    return out


def _difficulty_label(difficulty: Any) -> str:
    if difficulty is None:
        return "any"
    try:
        return f"{float(difficulty):.2f}"
    except (TypeError, ValueError):
        return str(difficulty)


def _parse_entry(raw: Any, defaults: Mapping[str, Any], where: str) -> SuiteEntry:
    if not isinstance(raw, Mapping):
        raise SuiteError(f"{where} must be a mapping with keys {sorted(_ENTRY_KEYS)}")
    _check_keys(raw, _ENTRY_KEYS, where)
    env_id = raw.get("env_id")
    if not isinstance(env_id, str) or not env_id:
        raise SuiteError(f"{where}: 'env_id' must be a registered env id such as 'CrawlerStep-v0', got {env_id!r}")
    difficulty = raw.get("difficulty")
    if difficulty is not None:
        if (
            isinstance(difficulty, bool)
            or not isinstance(difficulty, (int, float))
            or not math.isfinite(difficulty)
            or not 0.0 <= difficulty <= 1.0
        ):
            raise SuiteError(f"{where}: difficulty must be a number in [0, 1] or null, got {difficulty!r}")
        difficulty = float(difficulty)
    seed = raw.get("level_seed")
    if isinstance(seed, bool) or not isinstance(seed, int) or not 0 <= seed < 2**32:
        raise SuiteError(f"{where}: level_seed must be an integer in [0, 2**32), got {seed!r}")
    terrain = raw.get("terrain") or {}
    if not isinstance(terrain, Mapping):
        raise SuiteError(f"{where}: 'terrain' must be a mapping of generator parameters, got {terrain!r}")
    env_kwargs = {**dict(defaults.get("env_kwargs") or {}), **dict(raw.get("env_kwargs") or {})}
    reserved = sorted(set(env_kwargs) & (_RESERVED_ENV_KWARGS | {"difficulty", "terrain"}))
    if reserved:
        raise SuiteError(
            f"{where}: env_kwargs may not set {reserved} (the suite's split, the entry's difficulty and terrain set them)"
        )
    steps = raw.get("max_episode_steps", defaults.get("max_episode_steps"))
    if steps is not None and (isinstance(steps, bool) or not isinstance(steps, int) or steps < 1):
        raise SuiteError(f"{where}: max_episode_steps must be a positive integer or null, got {steps!r}")
    try:
        family = raw.get("family") or family_of(env_id)
    except ValueError as error:
        raise SuiteError(f"{where}: {error}") from None
    entry_id = raw.get("id") or f"{family}-d{_difficulty_label(difficulty)}-s{seed}"
    if not isinstance(entry_id, str) or not _NAME_RE.match(entry_id):
        raise SuiteError(f"{where}: id must be letters, digits, '_', '-', '.', got {entry_id!r}")
    tags = raw.get("tags") or ()
    if isinstance(tags, str) or not all(isinstance(t, str) for t in tags):
        raise SuiteError(f"{where}: tags must be a list of strings, got {tags!r}")
    cell = raw.get("cell") or f"{family}-d{_difficulty_label(difficulty)}"
    if not isinstance(cell, str) or not _NAME_RE.match(cell):
        raise SuiteError(f"{where}: cell must be letters, digits, '_', '-', '.', got {cell!r}")
    return SuiteEntry(
        entry_id=entry_id,
        env_id=env_id,
        family=str(family),
        difficulty=difficulty,
        level_seed=int(seed),
        terrain=dict(jsonable(terrain)),
        env_kwargs=dict(jsonable(env_kwargs)),
        max_episode_steps=steps,
        tags=tuple(tags),
        cell=cell,
    )


def _check_unique(entries: Sequence[SuiteEntry], where: str) -> None:
    seen: dict[str, int] = {}
    for index, entry in enumerate(entries):
        if entry.entry_id in seen:
            raise SuiteError(
                f"{where}: entry id {entry.entry_id!r} appears twice (scenarios {seen[entry.entry_id]} and {index}); ids must be unique"
            )
        seen[entry.entry_id] = index


def _check_seed_split(entry: SuiteEntry, split: str, where: str) -> None:
    from crawler_gym.terrain.seeds import split_of

    try:
        actual = split_of(entry.level_seed)
    except ValueError as error:
        raise SuiteError(f"{where}: entry {entry.entry_id!r}: {error}") from None
    if actual != split:
        raise SuiteError(
            f"{where}: entry {entry.entry_id!r} has level_seed {entry.level_seed}, which belongs to the {actual!r} split, "
            f"but the suite evaluates on split {split!r}"
        )


def _check_terrain(entry: SuiteEntry, where: str) -> None:
    """The entry's terrain overrides against its env's family table (an env outside the table is not checked)."""
    from crawler_gym.contract import ENV_TABLE
    from crawler_gym.terrain.registry import check_overrides

    family = {e.env_id: e.family for e in ENV_TABLE}.get(entry.env_id.rpartition(":")[2])
    if family is None or not entry.terrain:
        return
    try:
        check_overrides(family, entry.terrain)
    except ValueError as error:
        raise SuiteError(f"{where}: entry {entry.entry_id!r} ({entry.env_id}): {error}") from None
