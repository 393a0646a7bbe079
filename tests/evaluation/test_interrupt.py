"""Ctrl-C during ``crawler-gym eval`` ends with one line and exit status 130, the worker processes
terminated and joined before the command exits; the finished episodes stay cached."""

from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

# Far more work than runs before the interrupt lands: a step costs ~0.4 ms and a level's episode ends at
# its goal within a few hundred steps, so 100 episodes keep two workers busy for tens of seconds after the
# first one is cached, even on a loaded machine; the interrupt ends the command within seconds.
SEEDS = [2**31 + 700_000 + k for k in range(100)]
SUITE = "name: hundred\nsplit: test\nentries:\n" + "".join(
    f"  - {{id: e{k}, env_id: CrawlerStep-v0, difficulty: 0.5, level_seed: {seed}, max_episode_steps: 400}}\n"
    for k, seed in enumerate(SEEDS)
)


def _children(pid: int) -> dict[int, str]:
    """The processes whose parent is ``pid``, with their command lines (read from /proc)."""
    found = {}
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            ppid = int(stat.read_text().rsplit(")", 1)[1].split()[1])
            command = (stat.parent / "cmdline").read_bytes().replace(b"\0", b" ").decode()
        except (OSError, IndexError, ValueError):
            continue  # ended while we looked
        if ppid == pid:
            found[int(stat.parent.name)] = command
    return found


def _alive(pids) -> list[int]:
    return [pid for pid in pids if Path(f"/proc/{pid}").exists()]


@pytest.mark.slow  # spawns two workers and runs an episode or two (~10 s)
@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
def test_ctrl_c_ends_with_one_line_status_130_and_no_worker_left(tmp_path: Path) -> None:
    (tmp_path / "hundred.yaml").write_text(SUITE)
    cache = tmp_path / "cache"
    argv = [
        sys.executable,
        "-m",
        "crawler_gym.cli",
        "eval",
        "--suite",
        "hundred.yaml",
        "--workers",
        "2",
        "--no-plots",
        "--no-progress",
        "--out",
        "out",
        "--cache-dir",
        str(cache),
    ]
    # Its own process group, which receives the SIGINT as a terminal's Ctrl-C sends it: to the command and its workers.
    # SIGINT's default disposition restored in the child: a shell's background job inherits it ignored,
    # and Python then installs no KeyboardInterrupt handler (the command would not see the Ctrl-C).
    command = subprocess.Popen(
        argv,
        cwd=tmp_path,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    try:
        deadline = time.monotonic() + 240
        while not list(cache.rglob("*.json")) and command.poll() is None and time.monotonic() < deadline:
            time.sleep(0.05)
        assert command.poll() is None, command.communicate()[1][-3000:]  # still running after its first episode
        children = _children(command.pid)
        workers = [pid for pid, line in children.items() if "spawn_main" in line]
        assert len(workers) == 2, children
        os.killpg(command.pid, signal.SIGINT)
        _, stderr = command.communicate(timeout=60)
    finally:
        if command.poll() is None:
            os.killpg(command.pid, signal.SIGKILL)
    assert _alive(workers) == []  # terminated and joined before the command exited
    assert command.returncode == 130
    # Every line but PyBullet's import banner, which each worker prints.
    lines = [line for line in stderr.splitlines() if not line.startswith("pybullet build time")]
    assert len(lines) == 1, stderr
    match = re.fullmatch(
        rf"crawler-gym eval: interrupted; (\d+) of {len(SEEDS)} episodes finished are cached, rerun to resume", lines[0]
    )
    assert match, lines[0]
    assert 1 <= int(match.group(1)) < len(SEEDS) and int(match.group(1)) == len(list(cache.rglob("*.json")))
    assert not (tmp_path / "out").exists()
    # multiprocessing's resource tracker (not a worker) ends once it sees the command gone.
    deadline = time.monotonic() + 10
    while _alive(children) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert _alive(children) == []
