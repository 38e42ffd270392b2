"""Frontiers: incremental updates equal a full recomputation, clusters split, exclusion and re-admission,
stable ids, the cluster attributes on a tunnel end with a known opening, and the spatial hash and integer
boxes staying consistent with the clusters."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from explorer.common.scan import Scan
from explorer.mapping import FrontierTracker, OccupancyParams, VoxelMap
from explorer.mapping.frontiers import _HASH_CELL, frontier_voxels_in_box

T_MIN, T_MAX = np.array([0.0, 0.0, 0.0]), np.array([30.0, 3.0, 2.4])


def tunnel_scan(origin, max_range=5.0, n=6000, bmin=T_MIN, bmax=T_MAX) -> Scan:
    k = np.arange(n) + 0.5
    z = 1 - 2 * k / n
    phi = np.pi * (1 + 5**0.5) * k
    d = np.stack([np.sqrt(1 - z * z) * np.cos(phi), np.sqrt(1 - z * z) * np.sin(phi), z], 1)
    o = np.asarray(origin, float)
    with np.errstate(divide="ignore", invalid="ignore"):
        t_far = np.maximum((bmin - o) / d, (bmax - o) / d)
    t = np.nanmin(np.where(t_far > 0, t_far, np.inf), axis=1)
    hit = t <= max_range
    t = np.minimum(t, max_range)
    return Scan(origin=o, endpoints=(o + d * t[:, None]).astype(np.float32), hit=hit)


def new_map() -> VoxelMap:
    return VoxelMap(T_MIN - 0.3, T_MAX + 0.3, OccupancyParams(clearance_cap_m=1.0))


def full_frontier_set(vmap: VoxelMap) -> np.ndarray:
    v = frontier_voxels_in_box(vmap, np.zeros(3, np.int64), vmap.shape - 1)
    return v[np.lexsort((v[:, 2], v[:, 1], v[:, 0]))]


def test_incremental_frontiers_equal_full_recomputation():
    vmap = new_map()
    tracker = FrontierTracker(vmap, min_cluster_voxels=4)
    for x in (2.0, 3.5, 6.0, 5.0, 9.0, 12.5):
        tracker.update(vmap.insert_scan(tunnel_scan((x, 1.5, 1.2))))
        assert np.array_equal(tracker.frontier_voxel_indices(), full_frontier_set(vmap))
    reference = FrontierTracker(vmap, min_cluster_voxels=4)
    reference.recompute_all()
    assert np.array_equal(reference.frontier_voxel_indices(), tracker.frontier_voxel_indices())
    assert len(tracker.clusters) >= 1


def test_tunnel_end_frontier_attributes():
    """After one scan in the middle of a 3.0 x 2.4 m tunnel with 5 m range, the frontier at the far end
    faces +x, spans the tunnel's cross-section, and touches the walls."""
    vmap = new_map()
    tracker = FrontierTracker(vmap, min_cluster_voxels=10, max_cluster_extent_m=4.0)
    clusters = tracker.update(vmap.insert_scan(tunnel_scan((15.0, 1.5, 1.2))))
    ahead = [c for c in clusters if c.centroid[0] > 17.0]
    behind = [c for c in clusters if c.centroid[0] < 13.0]
    assert ahead and behind
    big = max(ahead, key=lambda c: c.size)
    assert big.direction[0] > 0.9
    assert max(c.direction[0] for c in behind) < -0.9
    assert 2.0 <= big.opening_width_m <= 3.6
    assert big.minor_width_m <= big.opening_width_m
    assert big.obstacle_distance_m <= 1.0
    assert np.isclose(np.linalg.norm(big.direction), 1.0)
    assert big.size == len(big.voxels)


def test_clusters_split_when_larger_than_extent():
    vmap = new_map()
    wide = FrontierTracker(vmap, min_cluster_voxels=1, max_cluster_extent_m=10.0)
    narrow = FrontierTracker(vmap, min_cluster_voxels=1, max_cluster_extent_m=1.0)
    update = vmap.insert_scan(tunnel_scan((15.0, 1.5, 1.2)))
    wide.update(update)
    narrow.update(update)
    res = vmap.resolution_m
    for c in narrow.all_clusters:
        assert (np.max(c.voxels.max(axis=0) - c.voxels.min(axis=0)) + 1) * res <= 1.0 + 1e-9
    assert len(narrow.all_clusters) > len(wide.all_clusters)
    assert sum(c.size for c in narrow.all_clusters) == sum(c.size for c in wide.all_clusters)


def test_exclusion_until_the_map_changes_nearby():
    vmap = new_map()
    tracker = FrontierTracker(vmap, min_cluster_voxels=10)
    tracker.update(vmap.insert_scan(tunnel_scan((15.0, 1.5, 1.2))))
    ahead = max((c for c in tracker.clusters if c.centroid[0] > 17.0), key=lambda c: c.size)
    back = [c for c in tracker.clusters if c.centroid[0] < 13.0]
    tracker.exclude(ahead.id)
    assert ahead.id not in [c.id for c in tracker.clusters]
    assert ahead.id in [c.id for c in tracker.all_clusters]
    # a change far away (the other end of the tunnel) keeps it excluded; the one behind keeps its id
    tracker.update(vmap.insert_scan(tunnel_scan((11.5, 1.5, 1.2), max_range=4.0)))
    assert ahead.id in tracker.excluded_ids
    assert ahead.id not in [c.id for c in tracker.clusters]
    assert all(c.id != back[0].id or c.centroid[0] < 13.0 for c in tracker.all_clusters)
    # flying towards it changes the map around it: re-admitted (its id may move on with the frontier)
    tracker.update(vmap.insert_scan(tunnel_scan((17.0, 1.5, 1.2))))
    assert ahead.id not in tracker.excluded_ids


def test_ids_persist_when_the_map_does_not_touch_a_cluster():
    vmap = new_map()
    tracker = FrontierTracker(vmap, min_cluster_voxels=10)
    tracker.update(vmap.insert_scan(tunnel_scan((15.0, 1.5, 1.2))))
    before = {c.id: c.size for c in tracker.clusters if c.centroid[0] > 17.0}
    tracker.update(vmap.insert_scan(tunnel_scan((12.0, 1.5, 1.2), max_range=2.5)))
    after = {c.id: c.size for c in tracker.clusters if c.centroid[0] > 17.0}
    assert before == after


@pytest.mark.parametrize("shift", [0.0, 0.1])
def test_out_of_bounds_is_not_unknown(shift):
    """A free voxel on the grid border with no unknown neighbour inside the grid is no frontier."""
    vmap = VoxelMap([0.0 + shift, 0, 0], [2.0 + shift, 2.0, 2.0])
    idx = np.argwhere(np.ones(tuple(vmap.shape), bool))
    vmap.set_voxels(idx, np.full(len(idx), -1.0))
    assert len(full_frontier_set(vmap)) == 0


def test_update_cost_follows_the_scan_not_the_map():
    """Flying down a 40 m hall wider than the sensor range leaves frontiers along both sides; an update
    re-checks only the scan's box and re-clusters only the clusters next to it, however many there are."""
    hall_min, hall_max = np.array([0.0, 0.0, 0.0]), np.array([40.0, 16.0, 2.4])
    vmap = VoxelMap(hall_min - 0.3, hall_max + 0.3, OccupancyParams(clearance_cap_m=1.0))
    tracker = FrontierTracker(vmap, min_cluster_voxels=4, max_cluster_extent_m=2.0)
    rechecked, touched = [], []
    for x in np.arange(2.0, 38.5, 1.5):
        scan = tunnel_scan((x, 8.0, 1.2), max_range=4.0, bmin=hall_min, bmax=hall_max)
        tracker.update(vmap.insert_scan(scan))
        rechecked.append(tracker.last_rechecked_voxels)
        touched.append(tracker.last_touched_clusters)
    lo, hi = vmap.known_index_box()
    assert max(rechecked) < 0.35 * int(np.prod(hi - lo + 1))
    assert len(tracker.all_clusters) >= 20
    assert max(touched[-5:]) < 0.5 * len(tracker.all_clusters)
    assert np.array_equal(tracker.frontier_voxel_indices(), full_frontier_set(vmap))


def test_lazy_notes_merge_and_equal_eager_updates():
    """`note` only records the change boxes (overlapping ones merged); the first read applies them, and
    the frontier voxels then equal an eager tracker's and a full recomputation's."""
    vmap = new_map()
    lazy = FrontierTracker(vmap, min_cluster_voxels=4)
    eager = FrontierTracker(vmap, min_cluster_voxels=4)
    for x in np.arange(2.0, 6.0, 0.2):
        update = vmap.insert_scan(tunnel_scan((x, 1.5, 1.2)))
        lazy.note(update)
        eager.update(update)
    assert lazy.pending == 1  # 20 scans 0.2 m apart: one merged box
    clusters = lazy.clusters
    assert lazy.pending == 0 and clusters
    assert np.array_equal(lazy.frontier_voxel_indices(), eager.frontier_voxel_indices())
    assert np.array_equal(lazy.frontier_voxel_indices(), full_frontier_set(vmap))
    far = vmap.insert_scan(tunnel_scan((25.0, 1.5, 1.2), max_range=2.0))
    near = vmap.insert_scan(tunnel_scan((6.5, 1.5, 1.2)))
    lazy.note(far)
    lazy.note(near)
    assert lazy.pending == 2  # far apart: not merged
    assert np.array_equal(lazy.frontier_voxel_indices(), full_frontier_set(vmap))


def check_consistent(tracker: FrontierTracker) -> None:
    expected: dict[tuple[int, int, int], set[int]] = {}
    for cid, (lo, hi) in tracker._boxes.items():
        assert tracker._box_ints[cid] == (*map(int, lo), *map(int, hi))
        v = tracker._voxels[cid]
        assert np.array_equal(lo, v.min(axis=0)) and np.array_equal(hi, v.max(axis=0))
        a, b = lo // _HASH_CELL, hi // _HASH_CELL
        cells = list(itertools.product(*(range(int(a[i]), int(b[i]) + 1) for i in range(3))))
        assert tracker._cells_of[cid] == cells
        for c in cells:
            expected.setdefault(c, set()).add(cid)
    assert tracker._hash == expected
    assert set(tracker._cells_of) == set(tracker._box_ints) == set(tracker._boxes)


def test_hash_and_boxes_follow_the_clusters():
    vmap = new_map()
    tracker = FrontierTracker(vmap, min_cluster_voxels=4, max_cluster_extent_m=1.5)
    rng = np.random.default_rng(0)
    for x in (2.0, 3.0, 5.5, 4.0, 8.0, 12.0, 11.0, 16.0):
        tracker.note(vmap.insert_scan(tunnel_scan((x, 1.5, 1.2), max_range=float(rng.uniform(3.0, 6.0)), n=5000)))
        tracker.flush()
        check_consistent(tracker)
        assert len(tracker._boxes) > 1
        # the hash lookup equals a brute-force overlap test over every cluster box
        for _ in range(20):
            qlo = rng.integers(0, vmap.shape)
            qhi = qlo + rng.integers(0, 40, 3)
            brute = sorted(c for c, (lo, hi) in tracker._boxes.items() if np.all(lo <= qhi) and np.all(qlo <= hi))
            assert tracker._clusters_touching(qlo, qhi) == brute


def test_frontier_kernel_equals_the_shifted_mask_reference():
    """The compiled frontier test equals the six shifted boolean masks + argwhere it replaced."""
    from explorer.mapping import FREE, UNKNOWN
    from explorer.mapping.frontier_kernels import _frontier_indices_kernel
    from explorer.mapping.frontiers import _OUTSIDE

    rng = np.random.default_rng(3)
    for shape in [(1, 1, 1), (5, 1, 7), (12, 9, 6), (30, 20, 10)]:
        st = rng.choice(np.array([0, 1, 2, _OUTSIDE], np.int8), size=tuple(n + 2 for n in shape))
        st = st.astype(np.int8)
        unk = st == UNKNOWN
        near = (unk[:-2, 1:-1, 1:-1] | unk[2:, 1:-1, 1:-1] | unk[1:-1, :-2, 1:-1]
                | unk[1:-1, 2:, 1:-1] | unk[1:-1, 1:-1, :-2] | unk[1:-1, 1:-1, 2:])
        lo = np.array([4, -2, 9], np.int64)
        expected = np.argwhere((st[1:-1, 1:-1, 1:-1] == FREE) & near).astype(np.int64) + lo
        got = _frontier_indices_kernel(st, lo, np.int8(FREE), np.int8(UNKNOWN))
        assert got.dtype == np.int64 and np.array_equal(got, expected)


def test_unchanged_specks_kept_as_filed_give_the_same_tracker_as_refiling_them(monkeypatch):
    """Skipping the re-filing of small clusters that came back voxel for voxel changes nothing: ids,
    voxels (in order), boxes, hash cells and the reported clusters equal those of a tracker that re-files
    every cluster it re-clusters."""
    rng = np.random.default_rng(3)
    scans = [tunnel_scan((x, 1.5, 1.2), max_range=float(rng.uniform(3.0, 6.0)), n=4000)
             for x in (2.0, 3.0, 5.5, 4.0, 8.0, 12.0, 11.0, 16.0, 15.0)]
    trackers = []
    skipped = []
    for skip in (True, False):
        vmap = new_map()
        tracker = FrontierTracker(vmap, min_cluster_voxels=12, max_cluster_extent_m=1.5)
        if not skip:
            monkeypatch.setattr(tracker, "_unchanged_small", lambda *args: set())
        else:
            def counted(*args, original=tracker._unchanged_small):
                out = original(*args)
                skipped.append(len(out))
                return out

            monkeypatch.setattr(tracker, "_unchanged_small", counted)
        for scan in scans:
            tracker.note(vmap.insert_scan(scan))
            tracker.flush()
        trackers.append(tracker)
    kept, refiled = trackers
    assert sum(skipped) > 0  # the shortcut was taken
    assert kept._voxels.keys() == refiled._voxels.keys()
    for cid, v in kept._voxels.items():
        assert np.array_equal(v, refiled._voxels[cid])
        assert kept._box_ints[cid] == refiled._box_ints[cid]
        assert sorted(kept._cells_of[cid]) == sorted(refiled._cells_of[cid])
    assert kept._hash == refiled._hash
    assert [(c.id, c.size, c.centroid.tolist(), c.opening_width_m) for c in kept.all_clusters] == \
        [(c.id, c.size, c.centroid.tolist(), c.opening_width_m) for c in refiled.all_clusters]
    check_consistent(kept)
