"""Results files: writing them atomically, and reading them with every field checked.

A results file is two files side by side: a JSON header ``<policy>__<suite>.json`` that reads well
in a diff, and its episodes ``<policy>__<suite>.episodes.jsonl.xz``, one
:meth:`EpisodeRecord.to_dict` a line, xz-compressed (a quarter of gzip's size less: gzip's 32 KB
window misses an entry's repeats, which come a whole run of records later). Read one with
``xz -dc ppo__standard.episodes.jsonl.xz | head``. The header::

    {
      "format": "crawler_gym.results/2",
      "summary": {"episodes": 2184, "successes": 1795},
      "episodes": {"file": "ppo__standard.episodes.jsonl.xz", "sha256": "..."},
      "metadata": {...}                   # as below
    }

The same records always give the same bytes (no time stamp or file name in the xz stream), and the
header names its episodes' hash, so an episodes file from another write is an error, not a silent
mix. Files of the first format (one JSON file, the records in it under ``"records"``) are read
too; :func:`rewrite_results` turns one into the current format.

Format 1 (``"crawler_gym.results/1"``), and the metadata of both::

    {
      "format": "crawler_gym.results/1",
      "metadata": {
        "policy": "geometric",            # the row's name
        "policy_specs": ["geometric"],    # what was evaluated, one spec per run (training seed)
        "kind": "reference",              # reference | baseline | agent
        "suite": "standard", "suite_source": "...", "split": "test",
        "suite_entries": ["..."],         # the ids of every entry of the suite (for its coverage)
        "bucket_edges": [0.0, 0.2, 0.4, 0.6, 0.8, 1.0],
        "env": "5 envs",                  # the env(s) the policy was trained for / evaluated on
        "seeds": [0],                     # run ids (training seeds) in the records' "run" field
        "git_commit": "abc1234", "command": "crawler-gym eval ...",
        "code_fingerprint": "1a2b3c4d5e6f",  # the hash of the code that ran the episodes (fingerprint.code_fingerprint)
        "crawler_gym_version": "0.1.0", "created": "2025-01-01T00:00:00+00:00"
      },
      "records": [ {EpisodeRecord.to_dict()}, ... ]
    }

What :func:`read_results` checks (a :class:`ResultsError` names the file, the record and the field):

* the type of every metadata field above and of every field of every record (``EpisodeRecord``'s
  annotations: ``success`` a bool, ``steps`` an int, ``difficulty`` a number or null, ...);
* each record belongs to the file: its ``policy`` and ``suite`` are the metadata's, its ``run`` one of
  the ``seeds``; an episode (suite entry and run) appears once;
* against the suite: for a built-in suite name (``smoke``, ``standard``, ...) the records' entries
  must be entries of *that* suite with its env id and level seed, whatever suite file the run used;
  other suites are checked against the file's own ``suite_entries``.

Coverage is not an error but a status (:class:`Coverage`): a file that misses entries of its suite
for one of its seeds (an ``--env`` subset, an interrupted run) is *partial*; the leaderboard lists
it apart and ranks it nowhere, neither in the table nor as the reference. A file of a suite that is
not built in and that lists no ``suite_entries`` (older files) is *unchecked* and ranked.
"""

from __future__ import annotations

import datetime as _dt
import functools
import hashlib
import itertools
import json
import lzma
import os
import re
import subprocess
import types
import typing
from collections.abc import Mapping, Sequence
from dataclasses import MISSING, dataclass, field, fields
from pathlib import Path
from typing import Any

from crawler_gym.evaluation.fingerprint import code_fingerprint
from crawler_gym.evaluation.metrics import DEFAULT_BUCKET_EDGES, EpisodeRecord, jsonable

RESULTS_FORMAT = "crawler_gym.results/2"  # a JSON header beside its episodes (jsonl.xz)
PLAIN_RESULTS_FORMAT = "crawler_gym.results/1"  # one JSON file holding its records (read, no longer written)
EPISODES_SUFFIX = ".episodes.jsonl.xz"
KINDS: tuple[str, ...] = ("reference", "baseline", "agent")
_SAFE_RE = re.compile(r"[^A-Za-z0-9_.-]+")
_REQUIRED_METADATA = ("policy", "kind", "suite", "seeds", "command")
_TEXT_METADATA = (
    "suite_source",
    "split",
    "env",
    "git_commit",
    "code_fingerprint",
    "command",
    "crawler_gym_version",
    "created",
)


class ResultsError(ValueError):
    """A results file that cannot be read or does not follow the format."""


def safe_name(text: str) -> str:
    """``text`` reduced to characters safe in a file name."""
    cleaned = _SAFE_RE.sub("_", text).strip("._")
    if not cleaned:
        raise ValueError(f"cannot make a file name from {text!r}")
    return cleaned


def results_path(results_dir: str | Path, policy: str, suite: str) -> Path:
    """``<results_dir>/<policy>__<suite>.json``."""
    return Path(results_dir) / f"{safe_name(policy)}__{safe_name(suite)}.json"


def episodes_path(header: str | Path) -> Path:
    """The episodes file beside a results header: ``x/ppo__standard.json`` -> ``x/ppo__standard.episodes.jsonl.xz``."""
    header = Path(header)
    return header.with_name(header.name.removesuffix(".json") + EPISODES_SUFFIX)


def atomic_write_text(path: str | Path, text: str) -> Path:
    """Write ``text`` (UTF-8) as :func:`atomic_write_bytes` writes bytes."""
    return atomic_write_bytes(path, text.encode("utf-8"))


def atomic_write_bytes(path: str | Path, data: bytes) -> Path:
    """Write ``data`` so that a reader sees the old file or the new one, never half of one.

    The data goes to a temporary file of a name no other writer uses, in the same folder (a rename
    across file systems is not atomic), which then replaces ``path``; concurrent writers of one path
    each finish, the last rename wins. The temporary file is created by ``os.open`` with mode 0o666,
    which the umask trims as for any file a user creates (``tempfile.mkstemp`` would make it 0600,
    unreadable by a CI user or a colleague sharing the folder).
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.{os.urandom(6).hex()}.tmp")  # no other writer's name
    handle = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)
    try:
        with os.fdopen(handle, "wb") as out:
            out.write(data)
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    return path


def git_commit(repo_dir: str | Path | None = None) -> str:
    """Short hash of HEAD of the repository holding ``repo_dir`` (``"unknown"`` outside git)."""
    cwd = Path(repo_dir) if repo_dir is not None else Path(__file__).resolve().parent
    try:
        out = subprocess.run(
            ["git", "rev-parse", "--short", "HEAD"], cwd=cwd, capture_output=True, text=True, timeout=10, check=True
        )
    except (OSError, subprocess.SubprocessError):
        return "unknown"
    return out.stdout.strip() or "unknown"


def make_metadata(
    policy: str,
    kind: str,
    suite: str,
    seeds: Sequence[int],
    command: str,
    policy_specs: Sequence[str] = (),
    env: str = "",
    split: str = "test",
    suite_source: str = "",
    commit: str | None = None,
    bucket_edges: Sequence[float] = DEFAULT_BUCKET_EDGES,
    suite_entries: Sequence[str] | None = None,
) -> dict[str, Any]:
    """The metadata block of a results file (``suite_entries``: the ids of all the suite's entries)."""
    from crawler_gym import __version__

    if kind not in KINDS:
        raise ValueError(f"kind={kind!r} is not one of {list(KINDS)}")
    meta = {
        "policy": policy,
        "policy_specs": list(policy_specs) or [policy],
        "kind": kind,
        "suite": suite,
        "suite_source": suite_source,
        "split": split,
        "bucket_edges": [float(e) for e in bucket_edges],
        "env": env,
        "seeds": [int(s) for s in seeds],
        "git_commit": commit if commit is not None else git_commit(),
        "code_fingerprint": code_fingerprint(),
        "command": command,
        "crawler_gym_version": __version__,
        "created": _dt.datetime.now(_dt.timezone.utc).replace(microsecond=0).isoformat(),
    }
    if suite_entries is not None:
        meta["suite_entries"] = [str(e) for e in suite_entries]
    return meta


@dataclass(frozen=True)
class Coverage:
    """Which of its suite's entries a results file holds, per run.

    ``expected``: the suite's number of entries, ``None`` when the suite is unknown here (unchecked);
    ``missing``: run -> the ids of the entries without a record, for each run that misses any.
    """

    expected: int | None
    missing: dict[int, tuple[str, ...]] = field(default_factory=dict)

    @property
    def checked(self) -> bool:
        return self.expected is not None

    @property
    def complete(self) -> bool:
        """Every entry for every run (False for an unchecked file: nothing says so)."""
        return self.expected is not None and not self.missing

    @property
    def partial(self) -> bool:
        return self.expected is not None and bool(self.missing)


@dataclass
class Results:
    """One results file: metadata and episode records (``path`` and ``coverage`` as read)."""

    metadata: dict[str, Any]
    records: list[EpisodeRecord] = field(default_factory=list)
    path: Path | None = None
    coverage: Coverage = field(default_factory=lambda: Coverage(None))

    @property
    def policy(self) -> str:
        return str(self.metadata["policy"])

    @property
    def suite(self) -> str:
        return str(self.metadata["suite"])

    @property
    def kind(self) -> str:
        return str(self.metadata["kind"])


def write_results(path: str | Path, records: Sequence[EpisodeRecord], metadata: Mapping[str, Any]) -> Path:
    """Write a results file, its header at ``path`` and its episodes beside it (:func:`episodes_path`).

    Each of the two is written atomically, the episodes first: a reader sees the old pair, the new
    pair, or (between the two renames) a header whose hash its episodes do not match, an error.
    """
    missing = [k for k in _REQUIRED_METADATA if k not in metadata]
    if missing:
        raise ValueError(f"results metadata lacks {missing}; build it with make_metadata()")
    return _write_pair(Path(path), jsonable(dict(metadata)), [r.to_dict() for r in records])


def _write_pair(path: Path, metadata: dict[str, Any], raw_records: list[dict[str, Any]]) -> Path:
    """The current format's two files from a metadata block and records in their JSON form."""
    lines = "".join(json.dumps(raw, separators=(",", ":")) + "\n" for raw in raw_records)
    packed = lzma.compress(lines.encode("utf-8"), format=lzma.FORMAT_XZ, check=lzma.CHECK_CRC64, preset=6)
    episodes = atomic_write_bytes(episodes_path(path), packed)
    header = {  # the short blocks first: a diff of two evaluations shows them at the top
        "format": RESULTS_FORMAT,
        "summary": {"episodes": len(raw_records), "successes": sum(raw.get("success") is True for raw in raw_records)},
        "episodes": {"file": episodes.name, "sha256": hashlib.sha256(packed).hexdigest()},
        "metadata": metadata,
    }
    return atomic_write_text(path, json.dumps(header, indent=1, sort_keys=False) + "\n")


def rewrite_results(path: str | Path) -> Path:
    """Rewrite a results file of either format in the current one, records and metadata unchanged.

    A first-format file ``x.json`` becomes the header ``x.json`` and ``x.episodes.jsonl.xz``. The
    records are carried over as stored (their JSON form, not re-derived), after the file is read
    and checked as :func:`read_results` does.
    """
    path = Path(path)
    read_results(path)  # refuse a file that does not check out, before replacing anything
    data, raw_records = read_stored(path)
    return _write_pair(path, data["metadata"], raw_records)


def read_results(path: str | Path) -> Results:
    """Read a results file and check it (see the module docstring); raises :class:`ResultsError`."""
    path = Path(path)
    data, raw_records = read_stored(path)
    metadata = data["metadata"]
    try:
        _check_metadata(metadata)
        records = [_record(i, raw, metadata) for i, raw in enumerate(raw_records)]
        if data["format"] == RESULTS_FORMAT:
            _check_summary(data, records)
        coverage = _coverage(records, metadata)
    except ResultsError as error:
        raise ResultsError(f"{path}: {error}") from None
    return Results(metadata=metadata, records=records, path=path, coverage=coverage)


def read_stored(path: Path) -> tuple[dict[str, Any], list[Any]]:
    """A results file's JSON (its ``metadata`` a mapping) and its records as stored, of either format."""
    if path.name.endswith(EPISODES_SUFFIX):
        raise ResultsError(
            f"{path} holds the episodes of a results file; read its header {path.name.removesuffix(EPISODES_SUFFIX)}.json"
        )
    try:
        data = json.loads(path.read_text())
    except FileNotFoundError:
        raise ResultsError(f"results file {str(path)!r} does not exist") from None
    except (json.JSONDecodeError, UnicodeDecodeError) as error:
        raise ResultsError(f"{path}: not valid JSON ({error})") from None
    formats = (RESULTS_FORMAT, PLAIN_RESULTS_FORMAT)
    if not isinstance(data, dict) or data.get("format") not in formats:
        raise ResultsError(
            f"{path}: not a crawler_gym results file (expected format {' or '.join(map(repr, formats))})"
        )
    if not isinstance(data.get("metadata"), dict):
        raise ResultsError(f"{path}: 'metadata' must be a mapping")
    if data["format"] == PLAIN_RESULTS_FORMAT:
        raw_records = data.get("records", [])
        if not isinstance(raw_records, list):
            raise ResultsError(f"{path}: 'records' must be a list of episode records, got {type(raw_records).__name__}")
        return data, raw_records
    return data, _read_episodes(path, data)


def _read_episodes(header_path: Path, header: Mapping[str, Any]) -> list[Any]:
    """The records of a current-format file, from the episodes file its header names and hashes."""
    listed = header.get("episodes")
    if not isinstance(listed, dict) or not all(isinstance(listed.get(k), str) for k in ("file", "sha256")):
        raise ResultsError(f"{header_path}: 'episodes' must be a mapping with the episodes' 'file' name and 'sha256'")
    if Path(listed["file"]).name != listed["file"]:
        raise ResultsError(
            f"{header_path}: episodes file {listed['file']!r} must be a bare file name (beside the header)"
        )
    path = header_path.with_name(listed["file"])
    try:
        packed = path.read_bytes()
    except FileNotFoundError:
        raise ResultsError(
            f"{header_path}: its episodes file {str(path)!r} does not exist (a results file is both)"
        ) from None
    try:
        text = lzma.decompress(packed, format=lzma.FORMAT_XZ).decode("utf-8")
    except (lzma.LZMAError, UnicodeDecodeError) as error:
        raise ResultsError(f"{path}: not a readable xz file of JSON lines ({error})") from None
    digest = hashlib.sha256(packed).hexdigest()
    if digest != listed["sha256"]:
        raise ResultsError(
            f"{path} has sha256 {digest}, but its header {header_path} says {listed['sha256']}: "
            "the episodes changed or come from another write; write both again (crawler-gym eval) or restore both"
        )
    raw_records = []
    for number, line in enumerate(text.splitlines(), start=1):
        try:
            raw_records.append(json.loads(line))
        except json.JSONDecodeError as error:
            raise ResultsError(f"{path}: line {number} is not valid JSON ({error})") from None
    return raw_records


def _check_summary(data: Mapping[str, Any], records: Sequence[EpisodeRecord]) -> None:
    """A current-format header's summary counts what its (checked) episodes hold."""
    counted = {"episodes": len(records), "successes": sum(r.success for r in records)}
    summary = data.get("summary")
    if not isinstance(summary, dict) or any(summary.get(k) != v for k, v in counted.items()):
        raise ResultsError(f"'summary' is {summary!r}, but the episodes hold {counted}")


def load_results_dir(results_dir: str | Path) -> list[Results]:
    """Every ``*.json`` results file of a folder, in name order; two files of one (policy, suite) are an error."""
    folder = Path(results_dir)
    if not folder.is_dir():
        raise ResultsError(f"results folder {str(folder)!r} does not exist")
    loaded: list[Results] = []
    seen: dict[tuple[str, str], Path] = {}
    for path in sorted(folder.glob("*.json")):
        result = read_results(path)
        key = (result.policy, result.suite)
        if key in seen:
            # Scoring keeps one file a name: a second would silently replace the first (the reference too).
            raise ResultsError(
                f"{path} and {seen[key]} both hold policy {result.policy!r} on suite {result.suite!r}; "
                "keep one (re-run with --name to give the other its own name)"
            )
        seen[key] = path
        loaded.append(result)
    return loaded


# --- checks ------------------------------------------------------------------------------------------


def _describe(value: Any) -> str:
    return f"{value!r} ({type(value).__name__})"


def _check_metadata(meta: Mapping[str, Any]) -> None:
    missing = [k for k in _REQUIRED_METADATA if k not in meta]
    if missing:
        raise ResultsError(f"metadata lacks {missing}")
    for key in ("policy", "suite"):
        if not isinstance(meta[key], str) or not meta[key]:
            raise ResultsError(f"metadata {key!r} is {_describe(meta[key])}; expected a non-empty str")
    if meta["kind"] not in KINDS:
        raise ResultsError(f"kind={meta['kind']!r} is not one of {list(KINDS)}")
    for key in _TEXT_METADATA:
        if key in meta and not isinstance(meta[key], str):
            raise ResultsError(f"metadata {key!r} is {_describe(meta[key])}; expected str")
    seeds = meta["seeds"]
    if not _list_of(seeds, int) or len(set(seeds)) != len(seeds):
        raise ResultsError(f"metadata 'seeds' is {_describe(seeds)}; expected a list of distinct int (the runs' ids)")
    for key in ("policy_specs", "suite_entries"):
        if key in meta and not _list_of(meta[key], str):
            raise ResultsError(f"metadata {key!r} is {_describe(meta[key])}; expected a list of str")
    edges = meta.get("bucket_edges", list(DEFAULT_BUCKET_EDGES))
    if not _list_of(edges, float) or len(edges) < 2 or any(b <= a for a, b in itertools.pairwise(edges)):
        raise ResultsError(f"metadata 'bucket_edges' is {_describe(edges)}; expected at least two increasing numbers")


def _list_of(value: Any, kind: type) -> bool:
    return isinstance(value, list) and all(_matches(v, kind) for v in value)


@functools.cache
def _record_fields() -> tuple[dict[str, Any], frozenset[str]]:
    """EpisodeRecord's field types, and the fields a record must give (those without a default)."""
    hints = typing.get_type_hints(EpisodeRecord)
    required = frozenset(f.name for f in fields(EpisodeRecord) if f.default is MISSING and f.default_factory is MISSING)
    return {f.name: hints[f.name] for f in fields(EpisodeRecord)}, required


def _matches(value: Any, hint: Any) -> bool:
    """Whether a JSON value fits a field annotation (an int is a float; a bool is neither)."""
    origin = typing.get_origin(hint)
    if origin is typing.Union or origin is types.UnionType:
        return any(_matches(value, arg) for arg in typing.get_args(hint))
    if hint is Any:
        return True
    if hint is type(None):
        return value is None
    if hint is bool:
        return isinstance(value, bool)
    if hint is int:
        return isinstance(value, int) and not isinstance(value, bool)
    if hint is float:
        return isinstance(value, (int, float)) and not isinstance(value, bool)
    base = origin or hint
    if base is dict:
        return isinstance(value, dict) and all(isinstance(k, str) for k in value)
    if base in (list, tuple):
        args = typing.get_args(hint)
        return isinstance(value, list) and (not args or all(_matches(v, args[0]) for v in value))
    return isinstance(value, base) if isinstance(base, type) else True


def _hint_text(hint: Any) -> str:
    return getattr(hint, "__name__", None) if isinstance(hint, type) else str(hint).replace("typing.", "")


def _record(index: int, raw: Any, meta: Mapping[str, Any]) -> EpisodeRecord:
    if not isinstance(raw, dict):
        raise ResultsError(f"record {index} is {_describe(raw)}; expected a mapping")
    where = f"record {index} (entry {raw.get('entry_id', '')!r}, run {raw.get('run', 0)!r})"
    data = dict(raw)
    if "return" in data:
        data["episode_return"] = data.pop("return")
    types_of, required = _record_fields()
    missing = sorted(n if n != "episode_return" else "return" for n in required - set(data))
    if missing:
        raise ResultsError(f"{where} lacks {missing}")
    for name, value in data.items():
        if name in types_of and not _matches(value, types_of[name]):
            shown = "return" if name == "episode_return" else name
            raise ResultsError(f"{where}: {shown!r} is {_describe(value)}; expected {_hint_text(types_of[name])}")
    try:
        record = EpisodeRecord.from_dict(raw)
    except (TypeError, ValueError) as error:
        raise ResultsError(f"{where}: {error}") from None
    if record.policy != meta["policy"]:
        raise ResultsError(f"{where}: policy {record.policy!r}, but the file's metadata says {meta['policy']!r}")
    if record.suite and record.suite != meta["suite"]:
        raise ResultsError(f"{where}: suite {record.suite!r}, but the file's metadata says {meta['suite']!r}")
    if record.run not in meta["seeds"]:
        raise ResultsError(f"{where}: run {record.run}, which is not one of the file's seeds {meta['seeds']}")
    return record


@functools.lru_cache(maxsize=8)
def _builtin_suite(name: str) -> Any:
    """The built-in suite of that name, or None (a suite file of the package data, not a path)."""
    from crawler_gym.evaluation.suites import load_suite, suites_dir

    path = suites_dir() / f"{name}.yaml"
    if not re.fullmatch(r"[A-Za-z0-9_-]+", name) or not path.is_file():
        return None
    suite = load_suite(path)
    return suite if suite.name == name else None


def _episode_key(record: EpisodeRecord) -> tuple[Any, ...]:
    if record.entry_id:
        return (record.entry_id, record.run)
    # records made outside a suite: the level itself is the episode
    return (record.env_id, record.level_seed, record.difficulty, json.dumps(record.terrain, sort_keys=True), record.run)


def _coverage(records: Sequence[EpisodeRecord], meta: Mapping[str, Any]) -> Coverage:
    seen: dict[tuple[Any, ...], int] = {}
    for i, record in enumerate(records):
        key = _episode_key(record)
        if key in seen:
            raise ResultsError(
                f"record {i} (entry {record.entry_id!r}, run {record.run}): the same episode as record {seen[key]} "
                "(each suite entry runs once a run)"
            )
        seen[key] = i
    builtin = _builtin_suite(str(meta["suite"]))
    if builtin is not None:
        by_id = {e.entry_id: e for e in builtin.entries}
        for i, record in enumerate(records):
            where = f"record {i} (entry {record.entry_id!r}, run {record.run})"
            entry = by_id.get(record.entry_id)
            if entry is None:
                raise ResultsError(
                    f"{where}: not an entry of the built-in suite {builtin.name!r} (was it run with another suite file?)"
                )
            for name in ("env_id", "level_seed"):
                if getattr(record, name) != getattr(entry, name):
                    raise ResultsError(
                        f"{where}: {name} {getattr(record, name)!r}, the suite's entry has {getattr(entry, name)!r}"
                    )
        expected: Sequence[str] | None = list(by_id)
    else:
        expected = meta.get("suite_entries")
    if expected is None:
        return Coverage(None)
    missing: dict[int, tuple[str, ...]] = {}
    for run in meta["seeds"]:
        have = {r.entry_id for r in records if r.run == run}
        lacking = tuple(e for e in expected if e not in have)
        if lacking:
            missing[run] = lacking
    return Coverage(len(expected), missing)
