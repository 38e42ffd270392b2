"""VoxelMap: insertion with known answers (closed box, max-range rays, one update per scan), queries,
PLY round trip, and memory that follows the explored space."""

from __future__ import annotations

import numpy as np
import pytest

from explorer.common.scan import Scan
from explorer.mapping import FREE, OCCUPIED, UNKNOWN, OccupancyParams, VoxelMap

BOX_MIN, BOX_MAX = np.array([0.0, 0.0, 0.0]), np.array([6.0, 4.0, 3.0])


def sphere_directions(step_deg: float = 1.5) -> np.ndarray:
    """(n, 3) unit vectors over the whole sphere (Fibonacci lattice, about 4*pi/step^2 of them)."""
    n = int(4 * np.pi / np.radians(step_deg) ** 2)
    k = np.arange(n) + 0.5
    z = 1 - 2 * k / n
    phi = np.pi * (1 + 5**0.5) * k
    r = np.sqrt(1 - z * z)
    return np.stack([r * np.cos(phi), r * np.sin(phi), z], 1)


def box_scan(origin, bmin=BOX_MIN, bmax=BOX_MAX, max_range=10.0, dirs=None) -> Scan:
    """Analytic scan from inside an axis-aligned box: every ray hits a wall (or stops at max range)."""
    o = np.asarray(origin, float)
    d = sphere_directions() if dirs is None else dirs
    with np.errstate(divide="ignore", invalid="ignore"):
        t_far = np.maximum((bmin - o) / d, (bmax - o) / d)
    t = np.nanmin(np.where(t_far > 0, t_far, np.inf), axis=1)
    hit = t <= max_range
    t = np.minimum(t, max_range)
    return Scan(origin=o, endpoints=(o + d * t[:, None]).astype(np.float32), hit=hit)


def box_map() -> VoxelMap:
    """Map whose voxel grid puts the box walls through voxel centres (origin half a voxel off)."""
    return VoxelMap(BOX_MIN - 1.1, BOX_MAX + 1.1)


def test_closed_box_fills_to_its_volume():
    vmap = box_map()
    for o in [(3, 2, 1.5), (1, 1, 1), (5, 3, 2), (1, 3, 2.2), (5, 1, 0.8)]:
        vmap.insert_scan(box_scan(o))
    # the walls run through voxel centres, so the wall voxels straddle them: the free space a 0.2 m map
    # can hold is the box shrunk by half a voxel on every face
    true_volume = float(np.prod(BOX_MAX - BOX_MIN - 0.2))
    assert vmap.free_volume_m3 == pytest.approx(true_volume, rel=0.03)
    # free voxels all lie inside the box, occupied ones on its walls
    free_c = vmap.index_to_world(vmap.free_voxel_indices())
    assert np.all((free_c > BOX_MIN) & (free_c < BOX_MAX))
    occ = vmap.occupied_points()
    wall_dist = np.min(np.concatenate([np.abs(occ - BOX_MIN), np.abs(occ - BOX_MAX)], 1), axis=1)
    assert np.all(wall_dist <= 0.1 + 1e-4)
    # counters equal a recount
    assert len(vmap.free_voxel_indices()) == vmap.free_voxel_count
    assert len(vmap.occupied_voxel_indices()) == vmap.occupied_voxel_count


def test_max_range_rays_mark_nothing_occupied():
    vmap = box_map()
    scan = box_scan((3, 2, 1.5), max_range=1.0)  # walls are >= 1.5 m away: nothing returns
    assert not scan.hit.any()
    update = vmap.insert_scan(scan)
    assert vmap.occupied_volume_m3 == 0.0
    assert update.newly_occupied == 0 and update.newly_free > 0
    # cleared up to (not including) the voxel at max range
    assert vmap.states_at([[3.0, 2.0, 1.5], [3.7, 2.0, 1.5]]).tolist() == [FREE, FREE]
    assert vmap.states_at([[4.3, 2.0, 1.5]]).tolist() == [UNKNOWN]


def test_second_identical_scan_does_not_double_count():
    vmap = box_map()
    scan = box_scan((3, 2, 1.5))
    vmap.insert_scan(scan)
    free, occ = vmap.free_volume_m3, vmap.occupied_volume_m3
    lo_before = vmap.logodds_at_index(vmap.free_voxel_indices())
    update = vmap.insert_scan(scan)
    assert update.changed_voxels == 0 and update.empty
    assert (vmap.free_volume_m3, vmap.occupied_volume_m3) == (free, occ)
    # each voxel got exactly one miss this scan, however many rays crossed it
    lo_after = vmap.logodds_at_index(vmap.free_voxel_indices())
    expected = np.maximum(lo_before + np.log(0.4 / 0.6), np.log(0.12 / 0.88))
    assert np.allclose(lo_after, expected, atol=1e-5)


def test_occupied_wins_and_log_odds_follow_octomap():
    vmap = VoxelMap([0, 0, 0], [4, 4, 4])
    origin = np.array([0.5, 2.1, 2.1])
    # ray 1 ends at x=3.1 (hit); ray 2 crosses the same voxel towards x=3.9 in the same scan
    ends = np.array([[3.1, 2.1, 2.1], [3.9, 2.1, 2.1]], np.float32)
    vmap.insert_rays(origin, ends, np.array([True, True]))
    idx, _ = vmap.world_to_index([[3.1, 2.1, 2.1], [3.9, 2.1, 2.1], [2.0, 2.1, 2.1]])
    assert vmap.states(idx).tolist() == [OCCUPIED, OCCUPIED, FREE]
    assert vmap.logodds_at_index(idx[:1])[0] == pytest.approx(np.log(0.7 / 0.3), abs=1e-6)
    for _ in range(20):
        vmap.insert_rays(origin, ends[:1], np.array([True]))
    assert vmap.logodds_at_index(idx[:1])[0] == pytest.approx(np.log(0.97 / 0.03), abs=1e-5)


def test_index_transforms_and_bounds():
    vmap = VoxelMap([-1.0, 0.0, 0.0], [1.0, 1.0, 0.4], OccupancyParams(resolution_m=0.2))
    assert vmap.shape.tolist() == [10, 5, 2]
    idx, inside = vmap.world_to_index([[-1.0, 0.0, 0.0], [0.99, 0.99, 0.39], [1.0, 0.5, 0.2], [-1.01, 0, 0]])
    assert idx[0].tolist() == [0, 0, 0] and idx[1].tolist() == [9, 4, 1]
    assert inside.tolist() == [True, True, False, False]
    assert np.allclose(vmap.index_to_world([[0, 0, 0]]), [[-0.9, 0.1, 0.1]])
    assert vmap.states_at([[5.0, 0, 0]]).tolist() == [OCCUPIED]  # out of bounds: never fly there
    assert vmap.states_at([[0.0, 0.5, 0.2]]).tolist() == [UNKNOWN]


def test_raycast_dense_queries_and_known_box():
    vmap = box_map()
    vmap.insert_scan(box_scan((3, 2, 1.5)))
    dirs = np.array([[1.0, 0, 0], [-1.0, 0, 0], [0, 0, 1.0]])
    dist, state = vmap.raycast([3.0, 2.0, 1.5], dirs, 10.0)
    assert state.tolist() == [OCCUPIED] * 3
    assert np.allclose(dist, [3.0, 3.0, 1.4], atol=0.21)
    dist, state = vmap.raycast([3.0, 2.0, 1.5], dirs, 0.5)
    assert state.tolist() == [FREE] * 3 and np.allclose(dist, 0.5)
    lo, hi = vmap.known_index_box()
    dense = vmap.dense_states(lo, hi)
    assert dense.shape == tuple(hi - lo + 1)
    assert (dense == FREE).sum() == vmap.free_voxel_count
    assert (dense == OCCUPIED).sum() == vmap.occupied_voxel_count
    assert vmap.dense_clearance(lo, hi).shape == dense.shape


def test_ply_round_trip(tmp_path):
    vmap = box_map()
    vmap.insert_scan(box_scan((3, 2, 1.5)))
    vmap.insert_scan(box_scan((1.5, 1, 1)))
    path = tmp_path / "map.ply"
    vmap.export_ply(path)
    head = path.read_bytes()[:600].decode("ascii", "replace")
    assert "comment resolution_m 0.2" in head and "comment bounds_min" in head
    back = VoxelMap.load_ply(path)
    assert np.allclose(back.origin, vmap.origin) and back.shape.tolist() == vmap.shape.tolist()
    lo, hi = vmap.known_index_box()
    assert np.array_equal(back.dense_states(lo, hi), vmap.dense_states(lo, hi))
    assert back.free_volume_m3 == pytest.approx(vmap.free_volume_m3)
    assert np.allclose(back.dense_clearance(lo, hi), vmap.dense_clearance(lo, hi), atol=0.01)
    only_occ = tmp_path / "occ.ply"
    vmap.export_ply(only_occ, include_free=False)
    occ_only = VoxelMap.load_ply(only_occ)
    assert occ_only.occupied_voxel_count == vmap.occupied_voxel_count and occ_only.free_voxel_count == 0


def test_memory_follows_explored_space():
    """A 400 m long bounding box costs only its block table until something is observed there."""
    vmap = VoxelMap([0, 0, 0], [400, 40, 6])
    assert vmap.block_count == 0
    assert vmap.memory_bytes < 20e6
    tunnel = (np.array([0.0, 18.0, 1.0]), np.array([40.0, 22.0, 4.0]))
    vmap.insert_scan(box_scan((5, 20, 2.5), *tunnel))
    first = vmap.block_count
    vmap.insert_scan(box_scan((15, 20, 2.5), *tunnel))
    vmap.insert_scan(box_scan((25, 20, 2.5), *tunnel))
    grown = vmap.block_count
    assert first < grown < 3 * first
    dense_blocks = np.prod(np.ceil(vmap.shape / 8))
    assert grown < 0.02 * dense_blocks
