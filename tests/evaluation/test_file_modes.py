"""Results and cache files get the mode a plain open() would give them: 0o666 less the umask."""

from __future__ import annotations

import os
import stat

import pytest

from crawler_gym.evaluation import results


@pytest.fixture
def umask():
    previous = os.umask(0o022)
    yield lambda mask: os.umask(mask)
    os.umask(previous)


@pytest.mark.parametrize(("mask", "mode"), [(0o022, 0o644), (0o002, 0o664), (0o077, 0o600)])
def test_atomic_write_text_honours_the_umask(tmp_path, umask, mask, mode):
    umask(mask)
    path = results.atomic_write_text(tmp_path / "sub" / "results.json", "{}")
    assert stat.S_IMODE(path.stat().st_mode) == mode
    assert path.read_text() == "{}"
    assert [p.name for p in path.parent.iterdir()] == ["results.json"]  # no temporary file left


def test_writing_leaves_the_umask_as_it_was(tmp_path, umask):
    umask(0o027)
    results.atomic_write_text(tmp_path / "results.json", "{}")
    assert os.umask(0o027) == 0o027  # still set


def test_replacing_a_file_gives_it_the_umask_mode_not_the_old_one(tmp_path, umask):
    umask(0o022)
    path = tmp_path / "cache.json"
    path.write_text("old")
    path.chmod(0o600)
    results.atomic_write_text(path, "new")
    assert stat.S_IMODE(path.stat().st_mode) == 0o644 and path.read_text() == "new"
