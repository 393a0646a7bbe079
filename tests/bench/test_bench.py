"""`crawler-gym bench`: every section runs briefly and returns rows; table, JSON, progress, room for more."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from crawler_gym import bench
from crawler_gym.cli import main
from tests.paths import REPO_ROOT


def test_bench_prints_a_table_and_writes_json(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "bench.json"
    assert main(["bench", "--sections", "physics", "--seconds", "0.2", "--out", str(out)]) == 0
    captured = capsys.readouterr()
    printed = captured.out
    assert "flat" in printed and "step_0.30m" in printed and "substeps/s" in printed
    # progress on stderr, a line as each case starts and one as it ends
    assert captured.err.count("bench: physics / flat") == 2 and captured.err.count("bench: physics / step_0.30m") == 2
    payload = json.loads(out.read_text())
    rows = {row["case"]: row for row in payload["rows"]}
    assert set(rows) == {"flat", "step_0.30m"}
    for row in rows.values():
        assert row["section"] == "physics" and row["unit"] == "substeps/s"
        assert row["rate"] > 100
        d = row["details"]
        # the split adds up to the measured CPU time per substep
        assert d["bullet_us"] + d["belt_us"] == pytest.approx(d["cpu_us_per_substep"], rel=1e-6)
        assert d["substeps"] > 0
    assert "machine" in payload


def test_sections_are_extensible(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(bench, "SECTIONS", dict(bench.SECTIONS))
    bench.register_section("mine", lambda seconds: [bench.Row("mine", "CrawlerStep-v0", 1234.0, "env steps/s")])
    out = tmp_path / "b.json"
    assert main(["bench", "--sections", "mine", "--out", str(out)]) == 0
    assert json.loads(out.read_text())["rows"][0]["rate"] == 1234.0


def test_the_training_section_runs_only_when_named(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    ran = []
    fake = {name: (lambda seconds, name=name: ran.append(name) or []) for name in ("physics", "training")}
    monkeypatch.setattr(bench, "SECTIONS", fake)
    assert main(["bench", "--out", "-"]) == 0
    assert ran == ["physics"]
    assert main(["bench", "--sections", "training", "--out", "-"]) == 0
    assert ran == ["physics", "training"]


def test_bad_arguments_fail_cleanly(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["bench", "--sections", "nope", "--out", "-"]) == 2
    assert "unknown section" in capsys.readouterr().err
    assert main(["bench", "--seconds", "0", "--out", "-"]) == 2


def test_bench_module_does_not_import_pybullet() -> None:
    """`crawler-gym --help` builds the bench's parser: that must stay light."""
    import subprocess
    import sys

    code = "import sys, argparse, crawler_gym.bench as b; b.add_arguments(argparse.ArgumentParser()); print('pybullet' in sys.modules)"
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert result.stdout.strip().splitlines()[-1] == "False"


def test_env_and_control_sections_cover_every_id_with_a_consistent_split(tmp_path: Path) -> None:
    from crawler_gym import ENV_IDS

    out = tmp_path / "env.json"
    assert main(["bench", "--sections", "envs", "control", "--seconds", "0.3", "--out", str(out)]) == 0
    rows = json.loads(out.read_text())["rows"]
    env_rows = {r["case"]: r for r in rows if r["section"] == "envs"}
    assert set(env_rows) == set(ENV_IDS)
    for row in env_rows.values():
        assert row["rate"] > 0
        d = row["details"]
        parts = d["bullet_us"] + d["belt_us"] + d["observation_us"] + d["other_us"]
        assert parts == pytest.approx(d["us_per_step"], rel=1e-6)
        assert d["step_over_physics"] > 1.0  # a step runs its substeps and more
    control = {r["case"]: r for r in rows if r["section"] == "control"}
    assert set(control) == {
        "geometric: predict on the level map, 1 obs",
        "geometric: geometry after the layers, 1 obs",
        "geometric: predict on the patch, 1 obs",
        "geometric: predict on the patch, batch of 8",
    }
    for row in control.values():
        assert row["rate"] > 0 and row["details"]["us_per_obs"] > 0 and row["details"]["fraction_of_env_step"] > 0
    # the controller's share is of the envs section's own CrawlerStep-v0 step: one measurement, not two
    step_us = env_rows["CrawlerStep-v0"]["details"]["us_per_step"]
    predict = control["geometric: predict on the level map, 1 obs"]["details"]
    assert predict["fraction_of_env_step"] == pytest.approx(predict["us_per_obs"] / step_us, rel=1e-9)
    # the level map's layers are computed once per level, the patch's on every call: the level's predict is cheaper
    assert predict["us_per_obs"] < control["geometric: predict on the patch, 1 obs"]["details"]["us_per_obs"]


def test_terrain_section_builds_every_family_and_times_both_layers(tmp_path: Path) -> None:
    from crawler_gym.terrain import FAMILIES

    out = tmp_path / "terrain.json"
    assert main(["bench", "--sections", "terrain", "--seconds", "0.05", "--out", str(out)]) == 0
    rows = {r["case"]: r for r in json.loads(out.read_text())["rows"]}
    assert all(r["section"] == "terrain" and r["rate"] > 0 for r in rows.values())
    for family in FAMILIES:
        d = rows[family]["details"]
        assert d["levels"] >= 3 and d["build_and_load_ms"] > 0 and d["build_max_ms"] >= d["build_ms"]
    layers = [case for case in rows if "layer" in case]
    assert sorted(layers) == sorted(
        f"{layer} layer, {patch}"
        for layer in ("expansion", "smoothed")
        for patch in ("observation patch 64x48", "2x2 m patch 50x50")
    )
    assert all(rows[case]["details"]["us_per_call"] > 0 for case in layers)


@pytest.mark.slow
def test_scaling_section_runs_two_processes(tmp_path: Path) -> None:
    out = tmp_path / "scaling.json"
    assert main(["bench", "--sections", "scaling", "--seconds", "0.5", "--out", str(out)]) == 0
    (row,) = json.loads(out.read_text())["rows"]
    assert row["details"]["one_process"] > 0 and row["details"]["speedup"] > 0


def test_the_substep_cost_script_compares_trees_with_one_output_line() -> None:
    """tools/substep_cost.py (the old-vs-new ratio of docs/traction.md) runs and prints both workloads."""
    script = REPO_ROOT / "tools" / "substep_cost.py"
    out = subprocess.run(
        [sys.executable, str(script), "probe"], capture_output=True, text=True, timeout=120, check=True
    ).stdout
    line = next(line for line in out.splitlines() if line.startswith("probe "))
    costs = [float(part.split("us/substep")[0].split(":")[-1]) for part in line.split(" | ")]
    assert len(costs) == 2 and all(0 < c < 10_000 for c in costs), line


@pytest.mark.slow  # spawns worker processes and trains PPO briefly, both action modes and both layouts
def test_training_section_reports_rates_and_consistent_ratios() -> None:
    pytest.importorskip("stable_baselines3")
    from crawler_gym.bench import training

    sac = {"steps": 64, "learning_starts": 32, "batch_size": 32, "buffer_size": 1000}
    rows = training.section(
        0.3, env_id="CrawlerStep-v0", n_envs=4, sac=sac, scaling=(1, 3), n_steps=32, batch_size=32, n_epochs=1
    )
    by_case = {r.case: r for r in rows}
    assert len(by_case) == len(rows)  # an env-alone row is measured once for every case that shares its layout
    for row in rows:
        assert row.section == "training" and row.rate > 0
    alone = {mode: by_case[f"CrawlerStep-v0 one process, {mode}: env alone"] for mode in training.MODES}
    assert all(row.details["workers"] == 0 and row.details["n_envs"] == 4 for row in alone.values())  # the same envs
    workers = training._default_workers(4)  # train's layout: one worker a usable core, at most one an env
    layout = training._layout(4, workers)
    env = {mode: by_case[f"CrawlerStep-v0 {layout}, {mode}: env alone"] for mode in training.MODES}
    for row in env.values():
        assert row.details["workers"] == workers and row.details["n_envs"] == 4
        # against one process in the windows that alternated with the layout's, a part of all its windows
        assert row.details["over_one_process"] == pytest.approx(row.rate / row.details["one_process"])
        assert row.details["cpu_ms_per_step"] > 0  # this process and the workers (Linux /proc)
    for label, _ in training.LAYOUTS:
        ppo_abs = by_case[f"CrawlerStep-v0 {layout}, absolute: PPO learn ({label})"]
        ppo_res = by_case[f"CrawlerStep-v0 {layout}, residual: PPO learn ({label})"]
        for ppo in (ppo_abs, ppo_res):
            assert ppo.details["timed_steps"] == training.ROLLOUTS * 32 * 4 and ppo.details["workers"] == workers
            # against the workers alone in windows just before and after it
            assert ppo.details["over_env"] == pytest.approx(ppo.rate / ppo.details["env_alone"])
            assert ppo.details["hours_per_10M_steps"] == pytest.approx(1e7 / ppo.rate / 3600)
            assert 0 < ppo.details["update_share"] < 1 and ppo.details["cpu_ms_per_step"] > 0
        assert ppo_res.details["over_absolute_env"] > 0
    # scaling: the same 4 envs over 1 and 3 workers, beside the layout's own row
    for n, name in ((1, "1 worker x 4 envs"), (3, "3 workers, 4 envs")):
        row = by_case[f"CrawlerStep-v0 {name}, absolute: env alone"]
        assert row.details["workers"] == n
        assert row.details["over_one_process"] == pytest.approx(row.rate / row.details["one_process"])
    sac_abs = by_case[f"CrawlerStep-v0 {layout}, absolute: SAC learn"]
    assert sac_abs.details["timed_steps"] == 64
    assert sac_abs.details["over_env"] == pytest.approx(sac_abs.rate / sac_abs.details["env_alone"])
    share = by_case["CrawlerStep-v0: reference predict, share of an env step"].details
    assert share["fraction_of_env_step"] == pytest.approx(share["us_per_predict"] / share["us_per_env_step"])


def test_the_panda_section_steps_both_envs_in_turn(tmp_path: Path, capfd: pytest.CaptureFixture[str]) -> None:
    pytest.importorskip("panda_gym")
    out = tmp_path / "panda.json"
    assert main(["bench", "--sections", "panda", "--seconds", "0.3", "--out", str(out)]) == 0
    printed = capfd.readouterr().out  # fd-level: pybullet prints from C
    assert "argv[0]" not in printed  # pybullet's connect line for panda-gym stays off the table
    (row,) = json.loads(out.read_text())["rows"]
    assert row["section"] == "panda" and row["case"] == "CrawlerStep-v0 / PandaPush-v3" and row["unit"] == "env steps/s"
    d = row["details"]
    assert d["rounds"] == 3 and d["crawler_steps"] >= 3 and d["panda_steps"] >= 3
    assert d["ratio"] == pytest.approx(row["rate"] / d["panda_steps_per_s"], rel=1e-9)
    assert 0 < d["ratio_min"] <= d["ratio_max"] and d["cpu_ratio"] > 0


def test_the_panda_section_is_skipped_without_panda_gym(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.setitem(sys.modules, "panda_gym", None)  # importing it now fails as if it were not installed
    assert main(["bench", "--sections", "panda", "--out", "-"]) == 0
    captured = capsys.readouterr()
    assert (
        'bench: panda skipped: the panda section of crawler-gym bench needs panda_gym, which is not installed: pip install "crawler-gym[bench]"'
        in captured.err
    )
    assert "CrawlerStep-v0 / PandaPush-v3" not in captured.out
