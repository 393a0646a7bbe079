"""python -m evaluate.replay: committed episodes re-run and compared record by record (on the fake env)."""

from __future__ import annotations

import dataclasses
from pathlib import Path

from crawler_gym.evaluation.protocol import evaluate
from crawler_gym.evaluation.results import make_metadata, read_results, write_results
from evaluate import replay
from tests.evaluation.test_cli import LEVEL, SUITE_YAML


def _results_file(tmp_path: Path) -> Path:
    suite = tmp_path / "fakecli.yaml"
    suite.write_text(SUITE_YAML)
    records = evaluate(LEVEL, suite, n_workers=1, cache_dir=None, progress=False, name="level")
    meta = make_metadata(
        "level",
        "agent",
        "fakecli",
        [0],
        "test",
        policy_specs=[LEVEL],
        suite_source=str(suite),
        bucket_edges=[0.0, 0.5, 1.0],
    )
    return write_results(tmp_path / "level__fakecli.json", records, meta)


def test_identical_episodes_replay_clean_and_a_changed_record_is_named(tmp_path: Path, capsys) -> None:
    path = _results_file(tmp_path)
    assert replay.main([str(path), "--all", "--workers", "1"]) == 0
    assert "3 episodes replayed, 0 differences" in capsys.readouterr().out

    stored = read_results(path)
    changed = [dataclasses.replace(stored.records[1], energy_j=stored.records[1].energy_j + 1.0), *stored.records[::2]]
    write_results(path, changed, stored.metadata)
    assert replay.main([str(path), "--all", "--workers", "1"]) == 1
    out = capsys.readouterr().out
    assert "('mid', 0) differs in energy_j" in out and "1 differences" in out


def test_per_cell_takes_the_first_entries_of_each_cell() -> None:
    Record = dataclasses.make_dataclass("Record", ["entry_id", "cell"])
    records = [Record("a1", "a"), Record("a2", "a"), Record("b1", "b"), Record("a1", "a"), Record("c1", "")]
    assert replay.sampled_entry_ids(records, 1) == {"a1", "b1", "c1"}
    assert replay.sampled_entry_ids(records, None) == {"a1", "a2", "b1", "c1"}
