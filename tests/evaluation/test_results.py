"""Results files are checked on load (field types, duplicates, coverage of the suite, one file a name)
and written atomically by any number of concurrent writers."""

from __future__ import annotations

import hashlib
import json
import lzma
import os
import re
import stat
import threading
from pathlib import Path
from typing import Any

import pytest

from crawler_gym.evaluation import protocol
from crawler_gym.evaluation.leaderboard import (
    ResultsError,
    load_results_dir,
    make_metadata,
    read_results,
    results_path,
    write_results,
)
from crawler_gym.evaluation.metrics import EpisodeRecord
from crawler_gym.evaluation.results import (
    PLAIN_RESULTS_FORMAT,
    _write_pair,
    episodes_path,
    read_stored,
    rewrite_results,
)
from crawler_gym.evaluation.suites import load_suite
from evaluate.board.render import readme_section, render_leaderboard

SMOKE = load_suite("smoke")  # 24 entries, built in: the authority a results file is checked against


def _records(policy: str, entries: Any = None, run: int = 0, succeed_every: int = 2) -> list[EpisodeRecord]:
    out = []
    for i, entry in enumerate(SMOKE.entries if entries is None else entries):
        ok = i % succeed_every == 0
        out.append(
            EpisodeRecord(
                policy=policy,
                env_id=entry.env_id,
                family=entry.family if entry.family != "mixed" else "step",
                difficulty=entry.difficulty,
                level_seed=entry.level_seed,
                terrain={},
                success=ok,
                termination_reason="goal" if ok else "stuck",
                truncated=False,
                progress=1.0 if ok else 0.5,
                time_to_goal_s=10.0 if ok else None,
                max_abs_roll_rad=0.1,
                max_abs_pitch_rad=0.2,
                flipper_collisions=0,
                energy_j=None,
                energy_source=None,
                episode_return=0.0,
                steps=100,
                duration_s=5.0,
                suite="smoke",
                entry_id=entry.entry_id,
                run=run,
            )
        )
    return out


def _write(
    folder: Path,
    policy: str,
    records: list[EpisodeRecord],
    kind: str = "agent",
    seeds: tuple[int, ...] = (0,),
    file_stem: str | None = None,
) -> Path:
    meta = make_metadata(policy, kind, "smoke", list(seeds), f"crawler-gym eval --policy {policy}", commit="abc1234")
    path = folder / f"{file_stem}.json" if file_stem else results_path(folder, policy, "smoke")
    return write_results(path, records, meta)


def _tampered(tmp_path: Path, change: Any, layout: str = "current") -> Path:
    """A results file whose stored form ``change`` edited (as a format-1 dict), in either layout."""
    path = _write(tmp_path, "agent", _records("agent"))
    stored, raw_records = read_stored(path)
    data = {"format": PLAIN_RESULTS_FORMAT, "metadata": stored["metadata"], "records": raw_records}
    change(data)
    if layout == "plain":  # one JSON file, as written before the episodes moved beside the header
        episodes_path(path).unlink()
        path.write_text(json.dumps(data))
    else:
        _write_pair(path, data["metadata"], data["records"])
    return path


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (
            lambda d: d["records"][3].update(success="yes"),
            r"record 3 \(entry '[^']+', run 0\): 'success' is 'yes' \(str\); expected bool",
        ),
        (lambda d: d["records"][0].update(steps=10.5), r"record 0 .*'steps' is 10.5 \(float\); expected int"),
        (lambda d: d["records"][0].update(steps=True), r"'steps' is True \(bool\); expected int"),
        (
            lambda d: d["records"][1].update(difficulty="hard"),
            r"'difficulty' is 'hard' \(str\); expected float \| None",
        ),
        (lambda d: d["records"][1].update(terrain=[1, 2]), r"'terrain' is \[1, 2\] \(list\); expected dict"),
        (lambda d: d["records"][2].pop("progress"), r"record 2 \(entry '[^']+', run 0\) lacks \['progress'\]"),
        (lambda d: d["records"][2].update(speed=3), r"unknown episode record keys \['speed'\]"),
        (lambda d: d["records"][4].update(run=2), r"record 4 .*run 2, which is not one of the file's seeds \[0\]"),
        (lambda d: d["records"][4].update(policy="other"), r"record 4 .*policy 'other'.*metadata says 'agent'"),
        (
            lambda d: d["metadata"].update(seeds=["0"]),
            r"metadata 'seeds' is \['0'\] \(list\); expected a list of distinct int",
        ),
        (lambda d: d["metadata"].update(policy=""), r"metadata 'policy' is '' \(str\); expected a non-empty str"),
        (
            lambda d: d["metadata"].update(bucket_edges=[0.5, 0.1]),
            r"metadata 'bucket_edges' is \[0.5, 0.1\].*increasing",
        ),
        (lambda d: d["metadata"].update(command=None), r"metadata 'command' is None \(NoneType\); expected str"),
    ],
)
@pytest.mark.parametrize("layout", ["current", "plain"])
def test_every_field_is_type_checked_on_load(tmp_path: Path, change: Any, message: str, layout: str) -> None:
    path = _tampered(tmp_path, change, layout)
    with pytest.raises(ResultsError, match=message) as error:
        read_results(path)
    assert str(path) in str(error.value)


def test_records_of_a_plain_file_must_be_a_list(tmp_path: Path) -> None:
    path = _tampered(tmp_path, lambda d: d.update(records={}), "plain")
    with pytest.raises(ResultsError, match=rf"{path}: 'records' must be a list of episode records, got dict"):
        read_results(path)


def test_an_episode_run_twice_is_an_error(tmp_path: Path) -> None:
    records = _records("agent")
    path = _write(tmp_path, "agent", records + [records[5]])
    with pytest.raises(
        ResultsError, match=rf"record 24 \(entry '{records[5].entry_id}', run 0\): the same episode as record 5"
    ):
        read_results(path)


def test_records_must_be_of_the_suite_they_claim(tmp_path: Path) -> None:
    records = _records("agent")
    records[0].entry_id = "no-such-entry"
    with pytest.raises(
        ResultsError, match=r"record 0 \(entry 'no-such-entry', run 0\): not an entry of the built-in suite 'smoke'"
    ):
        read_results(_write(tmp_path, "agent", records))
    records = _records("agent")
    records[1].level_seed += 1
    with pytest.raises(
        ResultsError,
        match=rf"record 1 \(entry '{records[1].entry_id}', run 0\): level_seed {records[1].level_seed}, the suite's entry has {records[1].level_seed - 1}",
    ):
        read_results(_write(tmp_path, "agent", records))


def test_partial_results_are_reported_and_left_out_of_the_ranking(tmp_path: Path) -> None:
    _write(tmp_path, "geometric", _records("geometric"), kind="reference")
    _write(tmp_path, "complete", _records("complete", succeed_every=1))
    _write(tmp_path, "partial", _records("partial", SMOKE.entries[:20], succeed_every=1))
    # every entry for run 0, none for run 1 of the two seeds the file claims
    _write(tmp_path, "one-seed-short", _records("one-seed-short", succeed_every=1), seeds=(0, 1))
    by_name = {r.policy: r for r in load_results_dir(tmp_path)}
    assert by_name["complete"].coverage.complete and by_name["geometric"].coverage.complete
    partial = by_name["partial"].coverage
    assert not partial.complete and partial.expected == 24
    assert partial.missing == {0: tuple(e.entry_id for e in SMOKE.entries[20:])}
    assert by_name["one-seed-short"].coverage.missing == {1: tuple(e.entry_id for e in SMOKE.entries)}

    text = render_leaderboard(tmp_path, reps=200)
    ranked = [
        line.split(" | ")[0].strip("| ")
        for line in text.splitlines()
        if " | agent | " in line or " | reference | " in line
    ]
    assert ranked == ["complete", "geometric"]  # the 100 % and 50 % rows; neither partial one
    assert "### Partial results, not ranked (`smoke`)" in text
    assert f"| partial | `partial__smoke.json` | 20 of 24 entries | {SMOKE.entries[20].entry_id}, " in text
    assert (
        "| one-seed-short | `one-seed-short__smoke.json` | run 0: 24 of 24 entries; run 1: 0 of 24 entries | " in text
    )
    section = readme_section(tmp_path, suite="smoke")
    assert "| complete | agent |" in section and "partial" not in section


def test_a_suite_of_partial_results_only_has_no_table(tmp_path: Path) -> None:
    _write(tmp_path, "partial", _records("partial", SMOKE.entries[:6]))
    text = render_leaderboard(tmp_path, reps=200)
    assert "No complete results on this suite: the files below are partial." in text
    assert "| partial | `partial__smoke.json` | 6 of 24 entries |" in text
    assert "| policy | kind |" not in text and "### Success by family" not in text


def test_a_partial_reference_gives_no_scores(tmp_path: Path) -> None:
    _write(tmp_path, "geometric", _records("geometric", SMOKE.entries[:-1]), kind="reference")
    _write(tmp_path, "complete", _records("complete"))
    text = render_leaderboard(tmp_path, reps=200)
    assert "| complete | agent |" in text and "n/a" in text
    assert (
        "No normalised score: results for `geometric` on this suite are needed (its file is partial, see below)."
        in text
    )


def test_a_second_file_claiming_a_loaded_name_is_an_error_naming_both(tmp_path: Path) -> None:
    first = _write(tmp_path, "geometric", _records("geometric"), kind="reference")
    second = _write(
        tmp_path, "geometric", _records("geometric", succeed_every=1), kind="reference", file_stem="zz-better-geometric"
    )
    with pytest.raises(ResultsError, match="policy 'geometric' on suite 'smoke'") as error:
        load_results_dir(tmp_path)
    assert str(first) in str(error.value) and str(second) in str(error.value)
    with pytest.raises(ResultsError, match="geometric"):
        render_leaderboard(tmp_path)


def test_concurrent_writers_never_share_a_temporary_file(tmp_path: Path) -> None:
    # Two evaluations writing the same results file or cached episode at once (two shells, two CI
    # jobs on one cache): a shared temporary name made one writer's rename fail.
    records = _records("agent")[:2]
    meta = make_metadata("agent", "agent", "smoke", [0], "cmd", commit="x")
    target = tmp_path / "agent__smoke.json"
    cached = tmp_path / "cache" / "episode.json"
    task = protocol.EpisodeTask("geometric", "geometric", "smoke", "test", SMOKE.entries[0])
    errors: list[str] = []

    def write_many(index: int) -> None:
        for _ in range(150):
            try:
                if index % 2:
                    write_results(target, records, meta)
                else:
                    protocol._write_cache(cached, records[0], task)
            except Exception as error:  # noqa: BLE001 - the test counts every failure
                errors.append(repr(error))

    threads = [threading.Thread(target=write_many, args=(i,)) for i in range(6)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    assert errors == []
    assert read_results(target).records == records
    assert json.loads(cached.read_text())["record"] == records[0].to_dict()
    no_temporary_left = ["agent__smoke.episodes.jsonl.xz", "agent__smoke.json", "episode.json"]
    assert sorted(p.name for p in tmp_path.rglob("*") if p.is_file()) == no_temporary_left


# --- the stored layout: a JSON header beside its episodes (xz JSON lines) ----------------------------


def test_a_results_file_round_trips_as_a_header_beside_its_episodes(tmp_path: Path) -> None:
    records = _records("agent")
    path = _write(tmp_path, "agent", records)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["agent__smoke.episodes.jsonl.xz", "agent__smoke.json"]
    header = json.loads(path.read_text())
    assert header["format"] == "crawler_gym.results/2" and "records" not in header
    assert header["summary"] == {"episodes": 24, "successes": 12}
    assert header["episodes"]["file"] == "agent__smoke.episodes.jsonl.xz"
    assert header["episodes"]["sha256"] == hashlib.sha256(episodes_path(path).read_bytes()).hexdigest()
    lines = lzma.decompress(episodes_path(path).read_bytes()).decode().splitlines()
    assert [json.loads(line) for line in lines] == [r.to_dict() for r in records]  # one record a line, as stored
    loaded = read_results(path)
    assert loaded.records == records and loaded.metadata == header["metadata"] and loaded.coverage.complete


def test_the_same_results_give_the_same_bytes(tmp_path: Path) -> None:
    records = _records("agent")
    meta = make_metadata("agent", "agent", "smoke", [0], "cmd", commit="abc1234")
    first = write_results(tmp_path / "a" / "agent__smoke.json", records, meta)
    second = write_results(tmp_path / "b" / "agent__smoke.json", records, meta)
    assert first.read_bytes() == second.read_bytes()
    assert episodes_path(first).read_bytes() == episodes_path(second).read_bytes()


def test_a_format_1_file_is_read_and_rewritten_unchanged(tmp_path: Path) -> None:
    records = _records("agent")
    meta = make_metadata("agent", "agent", "smoke", [0], "cmd", commit="abc1234")
    path = tmp_path / "agent__smoke.json"
    plain = {"format": PLAIN_RESULTS_FORMAT, "metadata": meta, "records": [r.to_dict() for r in records]}
    path.write_text(json.dumps(plain, indent=1))  # as write_results wrote it before the episodes moved out
    old = read_results(path)
    assert old.records == records and old.metadata == meta
    assert [r.policy for r in load_results_dir(tmp_path)] == ["agent"]
    rewrite_results(path)
    assert json.loads(path.read_text())["format"] == "crawler_gym.results/2" and episodes_path(path).exists()
    assert read_stored(path)[1] == plain["records"] and read_results(path).records == records
    assert path.read_bytes() == write_results(tmp_path / "again" / path.name, records, meta).read_bytes()


def test_a_corrupt_episodes_file_is_an_error_naming_it(tmp_path: Path) -> None:
    path = _write(tmp_path, "agent", _records("agent"))
    episodes = episodes_path(path)
    packed = episodes.read_bytes()
    episodes.write_bytes(packed[: len(packed) // 2])  # a copy cut short
    with pytest.raises(ResultsError, match=rf"^{re.escape(str(episodes))}: not a readable xz file of JSON lines"):
        read_results(path)
    episodes.write_bytes(b"not xz at all")
    with pytest.raises(ResultsError, match=rf"^{re.escape(str(episodes))}: not a readable xz file"):
        read_results(path)
    episodes.unlink()
    with pytest.raises(ResultsError, match=rf"its episodes file '{re.escape(str(episodes))}' does not exist"):
        read_results(path)
    with pytest.raises(ResultsError, match=r"holds the episodes of a results file; read its header agent__smoke.json"):
        read_results(episodes)


def test_episodes_from_another_write_are_an_error_naming_both_files(tmp_path: Path) -> None:
    path = _write(tmp_path, "agent", _records("agent"))
    header = path.read_text()
    _write(tmp_path, "agent", _records("agent", succeed_every=1))  # the episodes of another evaluation
    path.write_text(header)
    with pytest.raises(ResultsError, match="but its header .* says") as error:
        read_results(path)
    assert str(path) in str(error.value) and str(episodes_path(path)) in str(error.value)


def test_a_summary_that_disagrees_with_the_episodes_is_an_error(tmp_path: Path) -> None:
    path = _write(tmp_path, "agent", _records("agent"))
    header = json.loads(path.read_text())
    header["summary"]["successes"] = 24
    path.write_text(json.dumps(header))
    counts = (
        r"'summary' is \{'episodes': 24, 'successes': 24\}, "
        r"but the episodes hold \{'episodes': 24, 'successes': 12\}"
    )
    with pytest.raises(ResultsError, match=counts):
        read_results(path)


def test_the_episodes_file_honours_the_umask(tmp_path: Path) -> None:
    previous = os.umask(0o027)
    try:
        path = _write(tmp_path, "agent", _records("agent"))
    finally:
        os.umask(previous)
    assert stat.S_IMODE(episodes_path(path).stat().st_mode) == 0o640
