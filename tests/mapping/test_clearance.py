"""Clearance: equals a brute-force distance to the nearest occupied-or-unknown voxel, and the incremental
store equals a full recomputation after several insertions."""

from __future__ import annotations

import gc
import weakref

import numpy as np
from scipy.spatial import cKDTree

from explorer.common.scan import Scan
from explorer.mapping import FREE, OCCUPIED, UNKNOWN, OccupancyParams, VoxelMap

TUNNEL_MIN, TUNNEL_MAX = np.array([0.0, 0.0, 0.0]), np.array([14.0, 3.0, 2.6])
STEP_M = 2.0 / 250  # storage quantum at the default 2 m cap


def tunnel_scan(origin, max_range=5.0) -> Scan:
    """Analytic scan inside an axis-aligned tunnel, 5 m range (so the far ends stay unknown)."""
    n = 6000
    k = np.arange(n) + 0.5
    z = 1 - 2 * k / n
    phi = np.pi * (1 + 5**0.5) * k
    d = np.stack([np.sqrt(1 - z * z) * np.cos(phi), np.sqrt(1 - z * z) * np.sin(phi), z], 1)
    o = np.asarray(origin, float)
    with np.errstate(divide="ignore", invalid="ignore"):
        t_far = np.maximum((TUNNEL_MIN - o) / d, (TUNNEL_MAX - o) / d)
    t = np.nanmin(np.where(t_far > 0, t_far, np.inf), axis=1)
    hit = t <= max_range
    t = np.minimum(t, max_range)
    return Scan(origin=o, endpoints=(o + d * t[:, None]).astype(np.float32), hit=hit)


def mapped_tunnel(stops=(2.0, 4.5, 7.0)) -> VoxelMap:
    vmap = VoxelMap(TUNNEL_MIN - 0.5, TUNNEL_MAX + 0.5, OccupancyParams(clearance_cap_m=1.0))
    for x in stops:
        vmap.insert_scan(tunnel_scan((x, 1.5, 1.3)))
    return vmap


def brute_force(vmap: VoxelMap, idx: np.ndarray) -> np.ndarray:
    """Distance from voxel centres to the nearest non-free voxel centre (grid padded by obstacles)."""
    lo, hi = np.full(3, -1), vmap.shape
    grid = np.stack(np.meshgrid(*[np.arange(a, b + 1) for a, b in zip(lo, hi, strict=True)], indexing="ij"), -1)
    grid = grid.reshape(-1, 3)
    st = vmap.states(grid)
    obstacles = vmap.index_to_world(grid[st != FREE])
    d, _ = cKDTree(obstacles).query(vmap.index_to_world(idx))
    d = np.minimum(d, vmap.params.clearance_cap_m)
    d[vmap.states(idx) != FREE] = 0.0
    return d


def test_clearance_equals_brute_force_on_random_points():
    vmap = mapped_tunnel()
    rng = np.random.default_rng(3)
    pts = rng.uniform(vmap.origin, vmap.bounds_max, size=(400, 3))
    free = vmap.free_voxel_indices()
    pts = np.concatenate([pts, vmap.index_to_world(free[rng.choice(len(free), 400)])])
    idx, _ = vmap.world_to_index(pts)
    got = vmap.clearance_at(pts)
    want = brute_force(vmap, idx)
    assert np.abs(got - want).max() <= STEP_M
    assert (want > 0).sum() > 300 and (want == 0).sum() > 50
    # the single-point fast path agrees
    for p, g in zip(pts[::37], got[::37], strict=True):
        assert abs(vmap.clearance_at_point(*p) - g) < 1e-6
    # unknown and occupied points have no clearance
    states = vmap.states(idx)
    assert np.all(got[states != FREE] == 0.0)
    assert {UNKNOWN, OCCUPIED, FREE} <= set(states.tolist())


def test_incremental_clearance_equals_full_recomputation():
    vmap = mapped_tunnel(stops=(2.0, 3.0, 5.5, 8.0, 10.5))
    lo, hi = vmap.known_index_box()
    incremental = vmap.dense_clearance(lo, hi)
    full = vmap.clearance.compute(lo, hi)
    assert np.abs(incremental - full).max() <= STEP_M / 2 + 1e-6
    vmap.clearance.recompute_all()
    assert np.array_equal(vmap.dense_clearance(lo, hi), incremental)


def test_clearance_in_the_middle_of_the_tunnel():
    """Tunnel 3.0 m wide, 2.6 m high; walls through voxel centres at 0.2 m: clearance at the centre line
    is capped by the cap (1.0 m) and near a wall it is the distance to the wall voxel."""
    vmap = mapped_tunnel()
    assert vmap.clearance_at([[4.5, 1.5, 1.3]])[0] == np.float32(1.0)
    near_wall = vmap.clearance_at([[4.5, 0.45, 1.3]])[0]
    assert 0.3 <= near_wall <= 0.5


def test_lazy_blocks_and_threshold_queries_equal_the_refreshed_store():
    """Insertions only mark blocks dirty; `clearance_at_least` answers from the states while blocks are
    dirty, and equals the stored clearance compared with the threshold once everything is refreshed."""
    vmap = mapped_tunnel(stops=(2.0, 4.5))
    vmap.clearance.refresh()
    vmap.insert_scan(tunnel_scan((7.0, 1.5, 1.3)))
    assert vmap.clearance.dirty_blocks > 0
    rng = np.random.default_rng(8)
    free = vmap.free_voxel_indices()
    pts = np.concatenate([rng.uniform(vmap.origin, vmap.bounds_max, size=(300, 3)),
                          vmap.index_to_world(free[rng.choice(len(free), 600)])])
    thresholds = (0.199, 0.3, 0.499, 0.8, 1.0, 1.2)
    fast = {t: vmap.clearance_at_least(pts, t) for t in thresholds}
    assert vmap.clearance.dirty_blocks > 0  # answered without refreshing
    stored = vmap.clearance_at(pts)  # refreshes the blocks these points are in
    for t in thresholds:
        assert np.array_equal(fast[t], stored >= t), t
    assert fast[0.499].any() and not fast[0.499].all() and not fast[1.2].any()


def test_a_map_and_its_clearance_are_freed_without_the_cycle_collector():
    """The clearance field refers to its map weakly: dropping the map frees both at once, by reference
    counting. A cycle between them kept each mission's map (MBs of blocks) alive until a full
    collection, which comes only now and then: a long-running server grew by about a map a mission."""
    was_enabled = gc.isenabled()
    gc.disable()
    try:
        vmap = mapped_tunnel(stops=(2.0,))
        vmap.clearance.at_point(2.0, 1.5, 1.3)  # the field reads through the map
        map_ref, field_ref = weakref.ref(vmap), weakref.ref(vmap.clearance)
        del vmap
        assert map_ref() is None and field_ref() is None
    finally:
        if was_enabled:
            gc.enable()
