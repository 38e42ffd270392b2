"""Windowed scan insertion (the fast path): the same map as the per-voxel-stamp kernel it replaced, on
random scans that exercise every branch (duplicate end voxels, max-range ends, rays leaving the grid,
a sensor outside the grid), and known answers for single rays."""

from __future__ import annotations

import numpy as np
import pytest

import explorer.mapping.voxel_map as vm_module
from explorer.mapping import FREE, OCCUPIED, UNKNOWN, VoxelMap
from explorer.mapping.voxel_map import logodds


def random_scan(rng: np.random.Generator, origin, n: int = 3000, spread: float = 4.0):
    """(origin, endpoints (n, 3) float32, hit (n,) bool): endpoints around the origin, a third of them
    snapped to a few voxels (many rays per end voxel, as in a tunnel), a fifth max-range misses."""
    o = np.asarray(origin, float)
    ends = o + rng.normal(0.0, spread, (n, 3))
    snap = rng.random(n) < 0.33
    ends[snap] = np.round(ends[snap] / 0.6) * 0.6 + 0.05
    hit = rng.random(n) > 0.2
    return o, ends.astype(np.float32), hit


def both_maps(scans, lo=(-5.0, -5.0, -3.0), hi=(5.0, 6.0, 4.0), monkeypatch=None):
    """The same scans into a map on the windowed path and one on the stamp path."""
    maps, updates = [], []
    for shift in (vm_module.WINDOW_MAX_SHIFT, -1):
        monkeypatch.setattr(vm_module, "WINDOW_MAX_SHIFT", shift)
        m = VoxelMap(lo, hi)
        updates.append([m.insert_rays(o, e, h) for o, e, h in scans])
        maps.append(m)
    return maps, updates


def assert_same(a: VoxelMap, b: VoxelMap) -> None:
    lo, hi = np.zeros(3, np.int64), a.shape - 1
    assert np.array_equal(a.dense_states(lo, hi), b.dense_states(lo, hi))
    assert np.array_equal(a.dense(a._logodds, lo, hi, 0), b.dense(b._logodds, lo, hi, 0))
    assert (a.free_voxel_count, a.occupied_voxel_count) == (b.free_voxel_count, b.occupied_voxel_count)
    assert np.array_equal(a.known_index_box()[0], b.known_index_box()[0])
    assert np.array_equal(a.known_index_box()[1], b.known_index_box()[1])


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_windowed_insertion_equals_stamp_kernel(seed, monkeypatch):
    rng = np.random.default_rng(seed)
    # origins inside, near the edge (rays leave the grid), and outside the grid (only hits count)
    origins = [(0.3, 0.2, 0.1), (0.3, 0.5, 0.1), (4.5, 5.5, 3.5), (-4.9, 0.0, 0.0), (7.0, 0.0, 0.0)]
    scans = [random_scan(rng, o) for o in origins for _ in range(2)]
    (win, ref), (uw, ur) = both_maps(scans, monkeypatch=monkeypatch)
    assert_same(win, ref)
    for a, b in zip(uw, ur, strict=True):
        assert (a.changed_voxels, a.newly_free, a.newly_occupied, a.rays) == (
            b.changed_voxels, b.newly_free, b.newly_occupied, b.rays)
        assert np.array_equal(a.lo, b.lo) and np.array_equal(a.hi, b.hi)
    assert win.free_voxel_count > 1000 and win.occupied_voxel_count > 1000


def test_sensor_outside_grid_marks_hits_but_clears_nothing():
    m = VoxelMap([0.0, 0.0, 0.0], [2.0, 2.0, 2.0])
    u = m.insert_rays([-1.0, 1.0, 1.0], np.array([[1.05, 1.05, 1.05]], np.float32), np.array([True]))
    assert u.newly_occupied == 1 and m.free_voxel_count == 0
    assert m.states_at([[1.05, 1.05, 1.05]])[0] == OCCUPIED


def test_one_ray_known_answer_and_hit_wins_over_free():
    """A ray along x from voxel 0 to voxel 9: voxels 0..8 free with one miss each, voxel 9 occupied with
    one hit; a second ray of the same scan crossing voxel 9 does not clear it (hit wins), and one
    running past it to a max-range end leaves its own end voxel unknown."""
    m = VoxelMap([0.0, 0.0, 0.0], [4.0, 0.2, 0.2])
    o = np.array([0.1, 0.1, 0.1])
    ends = np.array([[1.9, 0.1, 0.1], [3.1, 0.1, 0.1]], np.float32)
    u = m.insert_rays(o, ends, np.array([True, False]))
    idx = np.stack([np.arange(20), np.zeros(20, int), np.zeros(20, int)], 1)
    states = m.states(idx)
    assert list(states[:9]) == [FREE] * 9 and states[9] == OCCUPIED
    assert list(states[10:15]) == [FREE] * 5 and states[15] == UNKNOWN
    lo = m.logodds_at_index(idx)
    assert np.allclose(lo[:9], logodds(0.4)) and np.isclose(lo[9], logodds(0.7))
    assert u.newly_free == 14 and u.newly_occupied == 1 and u.rays == 2
    assert list(u.lo) == [0, 0, 0] and list(u.hi) == [14, 0, 0]


def test_many_scans_clamp_and_window_is_left_clean():
    m = VoxelMap([0.0, 0.0, 0.0], [4.0, 0.2, 0.2])
    o = np.array([0.1, 0.1, 0.1])
    for _ in range(30):
        m.insert_rays(o, np.array([[1.9, 0.1, 0.1]], np.float32), np.array([True]))
    lo = m.logodds_at_index([[0, 0, 0], [9, 0, 0]])
    assert np.isclose(lo[0], logodds(0.12)) and np.isclose(lo[1], logodds(0.97))
    assert not m._window.any()
