"""The repository stays light enough to clone: the committed tree outside ``.git`` is at most 40 MB.

What weighs: the baselines' models (1.75 MB a seed) and the per-episode records (xz JSON lines
beside their headers, crawler_gym.evaluation.results). A run's TensorBoard log and validation runs
nobody reads are not committed (.gitignore); a new baseline that does not fit says so here.
"""

from __future__ import annotations

import subprocess
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
LIMIT_BYTES = 40_000_000  # 40 MB


def _tracked_sizes() -> dict[str, int]:
    """Size on disk of every file git tracks (a tracked file deleted in the work tree counts 0)."""
    try:
        listed = subprocess.run(["git", "ls-files", "-z"], cwd=REPO, capture_output=True, check=True, timeout=60).stdout
    except (OSError, subprocess.CalledProcessError) as error:
        pytest.skip(f"not a git checkout ({error}): the weight of a committed tree needs git")
    sizes = {}
    for name in listed.decode("utf-8").split("\0"):
        path = REPO / name
        if name and path.is_file() and not path.is_symlink():
            sizes[name] = path.stat().st_size
    return sizes


def test_the_committed_tree_is_at_most_40_mb() -> None:
    sizes = _tracked_sizes()
    total = sum(sizes.values())
    largest = sorted(sizes.items(), key=lambda item: item[1], reverse=True)[:10]
    listing = "\n".join(f"  {size / 1e6:6.2f} MB  {name}" for name, size in largest)
    assert total <= LIMIT_BYTES, (
        f"the committed tree is {total / 1e6:.2f} MB, over its {LIMIT_BYTES / 1e6:.0f} MB; the ten largest files:\n{listing}"
    )


def test_no_tensorboard_log_or_format_1_results_file_is_committed() -> None:
    # the two kinds of file that made the tree 108 MB: TensorBoard events and one-JSON-file results
    sizes = _tracked_sizes()
    assert [name for name in sizes if "tfevents" in name] == []
    plain = [
        name
        for name in sizes
        if name.endswith(".json") and b'"crawler_gym.results/1"' in (REPO / name).read_bytes()[:100]
    ]
    assert plain == []
