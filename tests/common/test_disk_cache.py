"""The caches' shared folder: where it is, and eviction of the least recently used files beyond its cap."""

from __future__ import annotations

import os
import time
from pathlib import Path

import pytest

from explorer.common import disk_cache


@pytest.fixture(autouse=True)
def _unconfigured():
    disk_cache.configure(None)
    yield
    disk_cache.configure(None)


def _file(path: Path, size: int, age_s: float) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_bytes(b"x" * size)
    stamp = time.time() - age_s
    os.utime(path, (stamp, stamp))
    return path


def test_the_configured_folder_wins_over_the_environment(tmp_path, monkeypatch):
    monkeypatch.setenv("EXPLORER_CACHE_DIR", str(tmp_path / "env"))
    assert disk_cache.cache_root() == tmp_path / "env"
    disk_cache.configure(tmp_path / "data" / "cache", 1000)
    assert disk_cache.cache_root() == tmp_path / "data" / "cache" and disk_cache.max_bytes() == 1000
    disk_cache.configure(None)
    assert disk_cache.cache_root() == tmp_path / "env"
    monkeypatch.delenv("EXPLORER_CACHE_DIR")
    assert disk_cache.cache_root() == Path.home() / ".cache" / "mine-explorer"


def test_eviction_removes_the_least_recently_used_first(tmp_path):
    old = _file(tmp_path / "meshes" / "a.ply", 400, age_s=300)
    used = _file(tmp_path / "ground-truth" / "b.npz", 400, age_s=200)
    new = _file(tmp_path / "c.png", 400, age_s=100)
    disk_cache.touch(used)  # a hit: now the most recent
    assert disk_cache.evict(tmp_path, limit_bytes=900) == 1
    assert not old.exists() and used.exists() and new.exists()
    assert disk_cache.evict(tmp_path, limit_bytes=500) == 1
    assert used.exists() and not new.exists()
    assert disk_cache.used_bytes(tmp_path) == 400


def test_temporary_files_are_kept_while_young_and_removed_when_stale(tmp_path):
    young = _file(tmp_path / "x.123.tmp", 10_000, age_s=5)
    stale = _file(tmp_path / "y.456.tmp.npz", 10, age_s=disk_cache.TMP_MAX_AGE_S + 60)
    assert disk_cache.evict(tmp_path, limit_bytes=1) == 1
    assert young.exists() and not stale.exists()


def test_a_missing_folder_evicts_nothing(tmp_path):
    assert disk_cache.evict(tmp_path / "none", limit_bytes=1) == 0
    with pytest.raises(ValueError, match="max_bytes"):
        disk_cache.configure(tmp_path, 0)
