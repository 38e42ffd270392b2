"""The on-disk ground-truth cache: a cached result equals a fresh one, and a damaged, foreign or stale
file is never used."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from explorer.scene import scene_from_mesh
from explorer.sim import ground_truth as gt_module
from explorer.sim import truth_cache
from explorer.sim.ground_truth import compute_ground_truth


@pytest.fixture
def box(monkeypatch, tmp_path):
    """A 6 x 4 x 2.5 m closed box, its cache in a fresh folder, the in-memory cache empty."""
    monkeypatch.setenv("EXPLORER_CACHE_DIR", str(tmp_path))
    monkeypatch.setattr(gt_module, "_CACHE", {})
    ext = np.array([6.0, 4.0, 2.5])
    mesh = trimesh.creation.box(extents=ext)
    mesh.apply_translation(ext / 2)
    return scene_from_mesh("box", mesh.vertices, mesh.faces, ext / 2, bounds_min=np.zeros(3), bounds_max=ext)


def _same(a, b) -> None:
    for name in gt_module._FIELDS:
        x, y = getattr(a, name), getattr(b, name)
        if isinstance(x, np.ndarray):
            assert x.dtype == y.dtype and np.array_equal(x, y), name
        else:
            assert x == y, name


def _files(tmp_path) -> list:
    return sorted((tmp_path / "ground-truth").glob("truth-*.npz"))


def test_a_cached_ground_truth_equals_a_fresh_one(box, tmp_path) -> None:
    first = compute_ground_truth(box)
    assert len(_files(tmp_path)) == 1
    gt_module._CACHE.clear()
    loaded = compute_ground_truth(box)
    assert loaded is not first
    _same(loaded, first)
    _same(loaded, compute_ground_truth(box, disk_cache=False))


def test_a_damaged_file_is_recomputed_and_rewritten(box, tmp_path) -> None:
    first = compute_ground_truth(box)
    (path,) = _files(tmp_path)
    path.write_bytes(path.read_bytes()[:200])  # truncated
    gt_module._CACHE.clear()
    _same(compute_ground_truth(box), first)
    gt_module._CACHE.clear()
    assert truth_cache.load(gt_module.scene_key(box, 0.2)) is not None  # written again, whole


def test_a_file_of_another_scene_is_not_used(box, tmp_path) -> None:
    compute_ground_truth(box)
    key = gt_module.scene_key(box, 0.2)
    fields = truth_cache.load(key)
    assert fields is not None
    fields["interior_volume_m3"] = -1.0
    truth_cache.store("another scene", fields)
    truth_cache.cache_path("another scene").replace(truth_cache.cache_path(key))
    assert truth_cache.load(key) is None
    gt_module._CACHE.clear()
    assert compute_ground_truth(box).interior_volume_m3 > 0


def test_other_code_or_parameters_use_other_files(box, tmp_path, monkeypatch) -> None:
    compute_ground_truth(box)
    compute_ground_truth(box, 0.25)
    assert len(_files(tmp_path)) == 2
    path = truth_cache.cache_path(gt_module.scene_key(box, 0.2))
    monkeypatch.setattr(truth_cache, "FORMAT_VERSION", truth_cache.FORMAT_VERSION + 1)
    assert truth_cache.cache_path(gt_module.scene_key(box, 0.2)) != path
    assert truth_cache.load(gt_module.scene_key(box, 0.2)) is None


def test_an_unwritable_cache_only_costs_the_computation(box, tmp_path, monkeypatch) -> None:
    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    monkeypatch.setenv("EXPLORER_CACHE_DIR", str(blocker))
    assert compute_ground_truth(box).reachable_free_volume_m3 == pytest.approx(6 * 4 * 2.5, rel=0.03)


def test_the_cache_keeps_only_the_newest_files(tmp_path) -> None:
    import os

    from explorer.sim.truth_cache import prune

    for n in range(5):
        f = tmp_path / f"truth-{n}.npz"
        f.write_bytes(b"x")
        os.utime(f, (1000 + n, 1000 + n))
    (tmp_path / "other.txt").write_text("not ours")
    assert prune(tmp_path, keep=2) == 3
    assert sorted(p.name for p in tmp_path.iterdir()) == ["other.txt", "truth-3.npz", "truth-4.npz"]
