"""The oracle's disk cache: a cached tour equals a fresh one, is keyed by what the tour depends on, and a
damaged or foreign file is never used."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from explorer.oracle import OracleParams, compute_oracle
from explorer.oracle import cache as oracle_cache
from explorer.oracle import oracle as oracle_module
from explorer.scene import load_scene


@pytest.fixture
def corridor(monkeypatch, tmp_path):
    """The corridor, its caches in a fresh folder, the in-memory oracle cache empty."""
    monkeypatch.setenv("EXPLORER_CACHE_DIR", str(tmp_path))
    monkeypatch.setattr(oracle_module, "_MEMORY", {})
    return load_scene("corridor")


def _files(tmp_path) -> list:
    return sorted((tmp_path / "oracle").glob("oracle-*.json"))


def _same(a, b) -> None:
    assert a.tour_m == b.tour_m and a.coverage == b.coverage and a.n_viewpoints == b.n_viewpoints
    assert np.array_equal(a.viewpoints, b.viewpoints) and np.array_equal(a.curve_m, b.curve_m)
    assert np.array_equal(a.path, b.path)


def test_a_cached_tour_equals_the_computed_one_and_is_not_computed_again(corridor, tmp_path, monkeypatch) -> None:
    first = compute_oracle(corridor)
    assert len(_files(tmp_path)) == 1
    oracle_module._MEMORY.clear()

    def fail(*args, **kwargs):
        raise AssertionError("computed again")

    monkeypatch.setattr(oracle_module, "_compute", fail)
    loaded = compute_oracle(corridor)
    assert loaded is not first
    _same(loaded, first)


def test_the_time_follows_the_scenes_speed_without_a_new_tour(corridor, tmp_path) -> None:
    slow = compute_oracle(corridor)
    fast_scene = dataclasses.replace(corridor, robot=dataclasses.replace(corridor.robot, max_speed_mps=2.0))
    fast = compute_oracle(fast_scene)
    assert fast.tour_m == slow.tour_m and fast.time_s == pytest.approx(slow.time_s / 2)
    assert fast.coverage_curve()[-1][0] == pytest.approx(slow.coverage_curve()[-1][0] / 2)
    assert len(_files(tmp_path)) == 1


def test_other_parameters_or_another_sensor_are_another_tour(corridor, tmp_path) -> None:
    compute_oracle(corridor)
    compute_oracle(corridor, OracleParams(coverage_goal=0.9))
    short_sight = dataclasses.replace(corridor, sensor=dataclasses.replace(corridor.sensor, range_m=6.0))
    near = compute_oracle(short_sight)
    assert len(_files(tmp_path)) == 3
    assert near.tour_m > compute_oracle(corridor).tour_m  # it must fly deeper into the dead end


def test_a_damaged_or_foreign_file_is_recomputed(corridor, tmp_path) -> None:
    first = compute_oracle(corridor)
    (path,) = _files(tmp_path)
    path.write_text(path.read_text()[:50])  # truncated
    oracle_module._MEMORY.clear()
    _same(compute_oracle(corridor), first)
    key = oracle_module.oracle_key(corridor, 0.2, OracleParams())
    assert oracle_cache.load(key) is not None  # written again, whole
    assert oracle_cache.load("another scene") is None
    foreign = oracle_cache.cache_path(key)
    foreign.write_text(foreign.read_text().replace(key, "another scene"))
    assert oracle_cache.load(key) is None


def test_an_unwritable_cache_costs_only_the_recomputation(monkeypatch, tmp_path) -> None:
    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    monkeypatch.setenv("EXPLORER_CACHE_DIR", str(blocker))
    monkeypatch.setattr(oracle_module, "_MEMORY", {})
    assert compute_oracle(load_scene("corridor")) is not None
    assert oracle_cache.prune(tmp_path) == 0
