"""``backend="ray"`` against a local Ray instance this module starts (2 CPUs): the local pool's records
and cache files, a cache shared both ways, results written by the driver as they finish, workers
that die, workers that run other code, and ``crawler-gym eval --backend ray`` through ``RAY_ADDRESS``."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import pytest

from crawler_gym.evaluation import protocol
from crawler_gym.evaluation.backends import RAY_TASK_RETRIES, BackendError, RayBackend
from crawler_gym.evaluation.leaderboard import read_results
from crawler_gym.evaluation.protocol import EvaluationError, PolicyError, evaluate
from crawler_gym.evaluation.suites import load_suite, parse_suite
from tests.fakes import FAKE_SUITE_ENTRIES

ray = pytest.importorskip("ray")
pytestmark = pytest.mark.slow  # starts Ray (~7 s) and Ray workers (~1.5 s each): ~40 s in all on 2 busy cores

LEVEL = "tests.fakes:level_policy"
RAISE = "tests.fakes:raise_front_policy"
ENTRIES = list(FAKE_SUITE_ENTRIES)
# Policies that kill the Ray worker running them, as a crashed process or a lost node does. The
# module lives in a folder only this module's Ray workers have on their path.
DYING_POLICIES = '''
import os
from tests.fakes import raise_front_policy

MARKER = {marker!r}


def die_once(env):
    """Kills the first worker that runs it; the retry climbs like raise_front_policy."""
    if not os.path.exists(MARKER):
        open(MARKER, "w").close()
        os._exit(1)
    return raise_front_policy(env)


def always_die(env):
    os._exit(1)
'''


def _suite(name: str = "fake") -> Any:
    return parse_suite({"name": name, "split": "test", "entries": ENTRIES})


@pytest.fixture(scope="module")
def cluster(tmp_path_factory: pytest.TempPathFactory) -> Iterator[SimpleNamespace]:
    """A local Ray instance of 2 CPUs for this module (``address="local"``: never a cluster that
    RAY_ADDRESS names), shut down after its last test."""
    helpers = tmp_path_factory.mktemp("ray_policies")
    (helpers / "dying_policies.py").write_text(DYING_POLICIES.format(marker=str(helpers / "died_once")))
    pythonpath = os.pathsep.join(p for p in (str(helpers), os.environ.get("PYTHONPATH", "")) if p)
    context = ray.init(
        address="local", num_cpus=2, logging_level="WARNING", runtime_env={"env_vars": {"PYTHONPATH": pythonpath}}
    )
    sys.path.insert(0, str(helpers))  # the driver too: it hashes a factory's source for the cache key
    try:
        yield SimpleNamespace(address=context.address_info["gcs_address"], marker=helpers / "died_once")
    finally:
        sys.path.remove(str(helpers))
        ray.shutdown()


class WatchedRayBackend(RayBackend):
    """The Ray backend, noting how many jobs each evaluation sends it, and whether each result it
    hands over is in the cache before the next one arrives."""

    def __init__(self, cache_dir: Path | None = None, max_in_flight: int | None = None) -> None:
        super().__init__(max_in_flight=max_in_flight)
        self.cache_dir = cache_dir
        self.job_counts: list[int] = []
        self.cached_on_arrival: list[bool] = []

    def run(self, function, jobs, describe=repr):  # type: ignore[no-untyped-def]
        self.job_counts.append(len(jobs))
        for task, result in super().run(function, jobs, describe):
            yield task, result
            if self.cache_dir is not None:
                pattern = f"*/code-*/*/{task.entry.entry_id}__*__r{task.run}.json"
                self.cached_on_arrival.append(len(list(self.cache_dir.glob(pattern))) == 1)


def _cache_contents(cache_dir: Path) -> dict[str, Any]:
    """Every cache file, by its path below ``cache_dir`` (the cache key), with its JSON."""
    return {
        str(p.relative_to(cache_dir)): json.loads(p.read_text()) for p in sorted(cache_dir.rglob("*")) if p.is_file()
    }


def test_ray_gives_the_local_pools_records_and_cache_files(cluster: SimpleNamespace, tmp_path: Path) -> None:
    local_cache, ray_cache = tmp_path / "local", tmp_path / "ray"
    local = evaluate([RAISE, LEVEL], _suite(), n_workers=2, progress=False, cache_dir=local_cache, name="fake")
    on_ray = WatchedRayBackend(ray_cache)
    records = evaluate([RAISE, LEVEL], _suite(), progress=False, cache_dir=ray_cache, name="fake", backend=on_ray)
    assert len(records) == 6 and on_ray.job_counts == [6]
    assert [r.to_dict() for r in records] == [r.to_dict() for r in local]  # field by field (no wall-clock fields)
    assert [(r.entry_id, r.run, r.success) for r in records] == [
        ("low", 0, True),
        ("high", 0, True),
        ("short", 0, False),
        ("low", 1, True),
        ("high", 1, False),
        ("short", 1, False),
    ]
    # The same keys and contents: either backend resumes the other's cache.
    assert _cache_contents(ray_cache) == _cache_contents(local_cache) and len(_cache_contents(local_cache)) == 6
    # The driver wrote each episode as it arrived, before the next one came.
    assert on_ray.cached_on_arrival == [True] * 6
    next(local_cache.rglob("high__*__r1.json")).unlink()
    assert (
        evaluate([RAISE, LEVEL], _suite(), progress=False, cache_dir=local_cache, name="fake", backend=on_ray) == local
    )
    assert on_ray.job_counts == [6, 1]  # only the missing episode ran
    assert _cache_contents(local_cache) == _cache_contents(ray_cache)


def test_ray_gives_the_local_pools_records_on_the_real_envs(cluster: SimpleNamespace) -> None:
    suite = load_suite("smoke")
    picked = {"step-d0.50-s2147983748", "slope-d0.80-s2148003848"}
    assert picked <= {e.entry_id for e in suite.entries}
    local = evaluate("geometric", suite, n_workers=2, progress=False, entries=lambda e: e.entry_id in picked)
    on_ray = evaluate("geometric", suite, progress=False, entries=lambda e: e.entry_id in picked, backend="ray")
    assert [r.to_dict() for r in on_ray] == [r.to_dict() for r in local] and len(on_ray) == 2
    assert all(r.steps > 0 for r in on_ray)


def test_a_worker_that_dies_is_retried_and_gives_the_same_record(cluster: SimpleNamespace) -> None:
    high = lambda e: e.entry_id == "high"  # noqa: E731
    records = evaluate("dying_policies:die_once", _suite(), progress=False, name="raise", entries=high, backend="ray")
    assert cluster.marker.exists()  # the first worker did die
    assert records == evaluate(RAISE, _suite(), n_workers=1, progress=False, name="raise", entries=high)


def test_a_worker_that_keeps_dying_stops_the_evaluation_and_keeps_what_finished(
    cluster: SimpleNamespace, tmp_path: Path
) -> None:
    on_ray = WatchedRayBackend(tmp_path, max_in_flight=1)  # one at a time: the healthy episode first
    high = lambda e: e.entry_id == "high"  # noqa: E731
    message = rf"suite 'fake' entry 'high' \(run 1\) with policy 'dying_policies:always_die': Ray could not run it \(WorkerCrashedError: .*\), a lost worker retried {RAY_TASK_RETRIES} times.*run again to resume"
    with pytest.raises(BackendError, match=message):
        evaluate(
            [RAISE, "dying_policies:always_die"],
            _suite(),
            progress=False,
            cache_dir=tmp_path,
            entries=high,
            backend=on_ray,
        )
    # What finished before the failure is cached, whole, and nothing else is there.
    ((name, data),) = _cache_contents(tmp_path).items()
    assert name.endswith("__r0.json") and data["policy_spec"] == RAISE and data["record"]["success"]
    assert on_ray.job_counts == [2] and on_ray.cached_on_arrival == [True]


def test_workers_refuse_episodes_where_their_code_or_model_is_not_the_drivers(
    cluster: SimpleNamespace, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    real = protocol.code_fingerprint()
    with monkeypatch.context() as patch:  # the driver runs other code than the workers
        patch.setattr(protocol, "code_fingerprint", lambda: "0123456789ab")
        with pytest.raises(
            EvaluationError,
            match=rf"crawler_gym on .* \(code {real}\) is not the driver's \(code 0123456789ab\): install the same version",
        ):
            evaluate(RAISE, _suite(), progress=False, cache_dir=tmp_path, backend="ray")
    with monkeypatch.context() as patch:  # the driver's model file differs from the one the workers find
        patch.setattr(protocol, "policy_cache_id", lambda spec: "agent-0000000000000000")
        with pytest.raises(
            PolicyError,
            match=r"on .* is not the driver's \(agent-0000000000000000\): every node must see the same model files",
        ):
            evaluate(RAISE, _suite(), progress=False, cache_dir=tmp_path, backend="ray")
    assert _cache_contents(tmp_path) == {}  # nothing cached under a key the episodes do not belong to


def test_a_job_that_the_workers_cannot_load_names_the_entry_and_the_remedy(
    cluster: SimpleNamespace, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    # As where a node runs an older crawler_gym: the job refers to code the worker does not have.
    (tmp_path / "driver_only_module.py").write_text("class Setting:\n    pass\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    import driver_only_module

    message = r"entry 'low' \(run 0\).*: a Ray worker could not load it \(RaySystemError: .*driver_only_module.*\); its node runs other code"
    with pytest.raises(BackendError, match=message):
        evaluate(
            RAISE,
            _suite(),
            progress=False,
            env_kwargs={"setting": driver_only_module.Setting()},
            backend="ray",
            entries=lambda e: e.entry_id == "low",
        )


def test_the_command_line_joins_the_cluster_that_ray_address_names(cluster: SimpleNamespace, tmp_path: Path) -> None:
    suite_file = tmp_path / "fake.yaml"
    suite_file.write_text(json.dumps({"name": "fake", "split": "test", "entries": ENTRIES}))  # JSON is YAML
    argv = [
        "eval",
        "--backend",
        "ray",
        "--policy",
        RAISE,
        "--name",
        "raise",
        "--suite",
        str(suite_file),
        "--out",
        str(tmp_path / "out"),
        "--cache-dir",
        str(tmp_path / "cache"),
        "--no-plots",
    ]
    command = [
        sys.executable,
        "-c",
        "import sys; from crawler_gym.cli import main; sys.exit(main(sys.argv[1:]))",
        *argv,
    ]
    env = {**os.environ, "RAY_ADDRESS": cluster.address}
    result = subprocess.run(command, env=env, capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stderr[-3000:]
    assert f"ray: 2 CPUs on 1 node at {cluster.address} (from RAY_ADDRESS)" in result.stderr
    written = read_results(tmp_path / "out" / "raise__fake.json").records
    assert written == evaluate(RAISE, _suite(), n_workers=1, progress=False, name="raise")
    assert len(_cache_contents(tmp_path / "cache")) == 3
    assert ray.cluster_resources().get("CPU") == 2  # the command disconnected; the cluster it joined runs on
