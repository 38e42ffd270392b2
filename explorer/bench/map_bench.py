"""map-bench: our occupancy map against OctoMap on the same recorded scans, plus frontier update cost.

Scans are recorded once along a fixed flight through the `mine` scene (junction a -> junction b ->
chamber c -> b -> junction e -> dead end d), then inserted into a fresh `VoxelMap` and a fresh
`pyoctomap.OcTree` at the same resolution, sensor model and max range, `repeats` times; throughput is
the median. `speedup` times each map over the whole flight on its own (as it runs in a mission): per
repeat, OctoMap's flight against the mean of ours just before and just after it (so that a change of
machine load between the two does not decide the ratio), the median over repeats;
`speedup_interleaved_per_scan` alternates the two maps scan by scan (same machine load for both, but
each evicts the other's data from the caches between scans). OctoMap runs
at its fastest settings: `insertPointCloud(discretize=True, lazy_eval=True)` and one timed
`updateInnerOccupancy()` after the flight (15-20 % faster than updating inner nodes per scan);
max-range rays are handed to it as
points beyond the max range, so it clears them to max range and marks nothing, as our map does.
Agreement = share of voxels, among those known to either map, that both classify the same
(unknown / free / occupied). Numba compile time is excluded (a warm-up insertion first).
"""

from __future__ import annotations

import statistics
import time
from dataclasses import dataclass

import numpy as np

from explorer.common.scan import Scan
from explorer.log import get_logger
from explorer.mapping import FREE, OCCUPIED, UNKNOWN, FrontierTracker, OccupancyParams, VoxelMap

log = get_logger(__name__)

# inside the mine, away from the portals (a portal looks out into unbounded open space, which is not
# what the map is for): junction a -> junction b -> the chamber c -> back to b -> junction e -> dead end d
FLIGHT_WAYPOINTS = np.array(
    [[12.0, 0.0, 1.3], [30.0, 0.0, 1.3], [30.0, 16.0, 1.3], [30.0, 0.0, 1.3], [46.0, 0.0, 1.3], [46.0, 10.0, 1.3]]
)


@dataclass
class RecordedFlight:
    scans: list[Scan]
    bounds_min: np.ndarray
    bounds_max: np.ndarray
    max_range_m: float


def record_flight(n_scans: int = 40, scene_name: str = "mine", seed: int = 0) -> RecordedFlight:
    """`n_scans` scans evenly spaced along FLIGHT_WAYPOINTS through the scene, with its hazards removed:
    fog and dust shorten rays without a return, which OctoMap's point-cloud insertion cannot express
    (it knows only returns and one max range), so they would not compare like with like."""
    from dataclasses import replace

    from explorer.scene import load_scene
    from explorer.sim import ToFSensor

    scene = replace(load_scene(scene_name), hazards=())
    sensor = ToFSensor(scene, seed=seed)
    seg = np.linalg.norm(np.diff(FLIGHT_WAYPOINTS, axis=0), axis=1)
    along = np.concatenate([[0.0], np.cumsum(seg)])
    at = np.linspace(0.0, along[-1], max(1, n_scans))
    points = np.stack([np.interp(at, along, FLIGHT_WAYPOINTS[:, k]) for k in range(3)], axis=1)
    scans = [sensor.scan(p, time_s=float(i)) for i, p in enumerate(points)]
    return RecordedFlight(scans, scene.bounds_min, scene.bounds_max, float(sensor.spec.range_m))


def aligned_map(flight: RecordedFlight, params: OccupancyParams) -> VoxelMap:
    """A map whose voxel boundaries sit on multiples of the resolution, as OctoMap's keys do, grown by
    the max range so that rays leaving the scene through a portal are traversed in full, as OctoMap
    (unbounded) does."""
    res = params.resolution_m
    lo = np.floor((flight.bounds_min - flight.max_range_m) / res) * res - res
    hi = np.ceil((flight.bounds_max + flight.max_range_m) / res) * res + res
    return VoxelMap(lo, hi, params)


def octomap_points(scan: Scan, max_range_m: float, resolution_m: float) -> np.ndarray:
    """(n, 3) float64 cloud for OctoMap: returns as they are, max-range rays pushed one voxel beyond the
    max range (so that even after discretisation to a voxel centre they stay beyond it)."""
    pts = scan.endpoints.astype(np.float64)
    miss = ~scan.hit
    if miss.any():
        d = pts[miss] - scan.origin
        far = (max_range_m + resolution_m) / np.maximum(np.linalg.norm(d, axis=1), 1e-9)
        pts[miss] = scan.origin + d * far[:, None]
    return pts


def _new_octree(params: OccupancyParams):
    import pyoctomap

    tree = pyoctomap.OcTree(params.resolution_m)
    tree.setProbHit(params.prob_hit)
    tree.setProbMiss(params.prob_miss)
    tree.setClampingThresMin(params.clamp_min)
    tree.setClampingThresMax(params.clamp_max)
    tree.setOccupancyThres(0.5)
    return tree


def _time_ours(flight: RecordedFlight, params: OccupancyParams) -> tuple[float, VoxelMap]:
    vmap = aligned_map(flight, params)
    t0 = time.perf_counter()
    for s in flight.scans:
        vmap.insert_rays(s.origin, s.endpoints, s.hit)
    return time.perf_counter() - t0, vmap


def _octree_insert(tree, scan: Scan, pts: np.ndarray, max_range_m: float) -> None:
    """OctoMap's fastest insertion: discretised, inner nodes not updated per scan (lazy_eval; the
    caller runs one updateInnerOccupancy at the end, timed with the rest)."""
    tree.insertPointCloud(pts, np.asarray(scan.origin, np.float64), max_range=max_range_m, lazy_eval=True,
                          discretize=True)


def _time_octomap(flight: RecordedFlight, params: OccupancyParams, clouds: list[np.ndarray]):
    tree = _new_octree(params)
    t0 = time.perf_counter()
    for s, pts in zip(flight.scans, clouds, strict=True):
        _octree_insert(tree, s, pts, flight.max_range_m)
    tree.updateInnerOccupancy()
    return time.perf_counter() - t0, tree


def _race(flight: RecordedFlight, params: OccupancyParams, clouds: list[np.ndarray]):
    """Insert every scan into a fresh map and a fresh octree, alternating scan by scan so that both see
    the same machine load; returns (our seconds, OctoMap seconds, map, octree)."""
    vmap = aligned_map(flight, params)
    tree = _new_octree(params)
    ours = theirs = 0.0
    for s, pts in zip(flight.scans, clouds, strict=True):
        t0 = time.perf_counter()
        vmap.insert_rays(s.origin, s.endpoints, s.hit)
        t1 = time.perf_counter()
        _octree_insert(tree, s, pts, flight.max_range_m)
        t2 = time.perf_counter()
        ours += t1 - t0
        theirs += t2 - t1
    t0 = time.perf_counter()
    tree.updateInnerOccupancy()
    theirs += time.perf_counter() - t0
    return ours, theirs, vmap, tree


def octree_voxels(tree, resolution_m: float) -> tuple[np.ndarray, np.ndarray]:
    """Every known OctoMap voxel at the finest resolution: (centres (k, 3) float64, occupied (k,) bool).
    Pruned leaves (larger cubes) are expanded. (pyoctomap's extractPointCloud misplaces the centres.)"""
    centres, occupied = [], []
    for leaf in tree.begin_leafs():
        c = np.asarray(leaf.getCoordinate(), np.float64)
        occ = bool(tree.isNodeOccupied(leaf))
        n = max(1, int(round(leaf.getSize() / resolution_m)))
        if n == 1:
            centres.append(c[None])
        else:
            g = (np.arange(n) - (n - 1) / 2.0) * resolution_m
            centres.append(c + np.stack(np.meshgrid(g, g, g, indexing="ij"), -1).reshape(-1, 3))
        occupied.append(np.full(len(centres[-1]), occ))
    if not centres:
        return np.zeros((0, 3)), np.zeros(0, bool)
    return np.concatenate(centres), np.concatenate(occupied)


def agreement(vmap: VoxelMap, tree) -> tuple[float, int]:
    """(share of voxels classified the same, voxels known to either map inside our bounds)."""
    pts, occ = octree_voxels(tree, vmap.resolution_m)
    shape = vmap.shape

    def keys(idx: np.ndarray) -> np.ndarray:
        return (idx[:, 0] * shape[1] + idx[:, 1]) * shape[2] + idx[:, 2]

    idx, inside = vmap.world_to_index(pts)
    octo_keys = keys(idx[inside])
    octo_state = np.where(occ[inside], OCCUPIED, FREE).astype(np.int8)
    ours_idx = np.concatenate([vmap.occupied_voxel_indices(), vmap.free_voxel_indices()])
    union = np.union1d(keys(ours_idx), octo_keys)
    order = np.argsort(octo_keys)
    sk = octo_keys[order]
    pos = np.clip(np.searchsorted(sk, union), 0, max(len(sk) - 1, 0))
    theirs = np.full(len(union), UNKNOWN, np.int8)
    if len(sk):
        found = sk[pos] == union
        theirs[found] = octo_state[order][pos[found]]
    idx = np.stack([union // (shape[1] * shape[2]), (union // shape[2]) % shape[1], union % shape[2]], 1)
    ours = vmap.states(idx)
    confusion = np.zeros((3, 3), np.int64)
    np.add.at(confusion, (ours, theirs), 1)
    log.info("agreement confusion (rows ours U/F/O, cols OctoMap U/F/O):\n%s", confusion)
    return float(np.mean(ours == theirs)) if len(union) else 1.0, int(len(union))


def _frontier_timing(flight: RecordedFlight, params: OccupancyParams) -> dict:
    """Fly the whole flight with clearance and an incremental tracker; time the last update vs a full one."""
    vmap = aligned_map(flight, params)
    tracker = FrontierTracker(vmap)
    insert_s = []
    for s in flight.scans[:-1]:
        t0 = time.perf_counter()
        u = vmap.insert_scan(s)
        insert_s.append(time.perf_counter() - t0)
        tracker.update(u)
    u = vmap.insert_scan(flight.scans[-1])
    t0 = time.perf_counter()
    tracker.update(u)
    inc_ms = (time.perf_counter() - t0) * 1e3
    full = FrontierTracker(vmap)
    t0 = time.perf_counter()
    full.recompute_all()
    full_ms = (time.perf_counter() - t0) * 1e3
    same = np.array_equal(tracker.frontier_voxel_indices(), full.frontier_voxel_indices())
    explored = vmap.free_volume_m3 + vmap.occupied_volume_m3
    return {
        "frontier_update_ms": round(inc_ms, 2),
        "frontier_full_ms": round(full_ms, 2),
        "frontier_sets_equal": bool(same),
        "frontier_clusters": len(tracker.clusters),
        "insert_with_clearance_ms_median": round(statistics.median(insert_s) * 1e3, 2) if insert_s else 0.0,
        "map_blocks": vmap.block_count,
        "map_memory_mb": round(vmap.memory_bytes / 1e6, 2),
        "map_memory_used_mb": round(vmap.used_memory_bytes / 1e6, 2),
        "known_volume_m3": round(explored, 1),
        "used_bytes_per_known_m3": round(vmap.used_memory_bytes / max(explored, 1e-9)),
        "free_volume_m3": round(vmap.free_volume_m3, 1),
    }


def run_map_bench(n_scans: int = 40, repeats: int = 3, params: OccupancyParams | None = None) -> dict:
    """Record the flight, race the two maps, and measure frontier updates; returns a JSON-able dict."""
    params = params or OccupancyParams()
    flight = record_flight(n_scans)
    clouds = [octomap_points(s, flight.max_range_m, params.resolution_m) for s in flight.scans]
    warm = aligned_map(flight, params)
    warm.insert_scan(flight.scans[0])
    FrontierTracker(warm).recompute_all()
    ours_t, oct_t, ratios, ratios_interleaved = [], [], [], []
    vmap = tree = None
    for _ in range(max(1, repeats)):
        # ours just before and just after each OctoMap flight: the ratio sees the load OctoMap saw
        t_before, _ = _time_ours(flight, params)
        t, tree = _time_octomap(flight, params, clouds)
        t_after, vmap = _time_ours(flight, params)
        ours_t.append(0.5 * (t_before + t_after))
        oct_t.append(t)
        ratios.append(t / ours_t[-1])
        t_ours, t_oct, _, _ = _race(flight, params, clouds)
        ratios_interleaved.append(t_oct / t_ours)
    points = int(sum(len(s.endpoints) for s in flight.scans))
    ours_s, oct_s = statistics.median(ours_t), statistics.median(oct_t)
    assert vmap is not None and tree is not None
    agree, n_known = agreement(vmap, tree)
    result = {
        "scans": len(flight.scans),
        "points": points,
        "resolution_m": params.resolution_m,
        "max_range_m": flight.max_range_m,
        "repeats": len(ours_t),
        "ours_points_per_s": round(points / ours_s),
        "octomap_points_per_s": round(points / oct_s),
        "speedup": round(statistics.median(ratios), 2),
        "speedup_interleaved_per_scan": round(statistics.median(ratios_interleaved), 2),
        "speedup_runs": [round(r, 2) for r in ratios],
        "speedup_interleaved_runs": [round(r, 2) for r in ratios_interleaved],
        "ours_threads": 1,
        "agreement": round(agree, 4),
        "voxels_compared": n_known,
    }
    result.update(_frontier_timing(flight, params))
    return result


def long_tunnel_memory(length_m: float = 1000.0, spacing_m: float = 2.0) -> dict:
    """Map a straight `length_m` tunnel (3.0 x 2.6 m, analytic walls, the default ToF sensor) inside a
    mine-sized bounding box (length x 800 m x 25 m) and report what the map holds: memory follows the
    explored tunnel, not the box."""
    from explorer.scene.model import SensorSpec
    from explorer.sim.sensor import ray_directions

    spec = SensorSpec()
    dirs = ray_directions(spec).astype(np.float64)
    t_min, t_max = np.array([0.0, 0.0, 0.0]), np.array([length_m, 3.0, 2.6])
    vmap = VoxelMap([-5.0, -400.0, -5.0], [length_m + 5.0, 400.0, 20.0])
    safe = np.where(np.abs(dirs) < 1e-12, 1e-12, dirs)
    t0 = time.perf_counter()
    for x in np.arange(1.0, length_m, spacing_m):
        o = np.array([x, 1.5, 1.3])
        t_far = np.maximum((t_min - o) / safe, (t_max - o) / safe)
        t = np.min(np.where(t_far > 0, t_far, np.inf), axis=1)
        hit = t <= spec.range_m
        ends = (o + dirs * np.minimum(t, spec.range_m)[:, None]).astype(np.float32)
        vmap.insert_scan(Scan(origin=o, endpoints=ends, hit=hit))
    elapsed = time.perf_counter() - t0
    known = vmap.free_volume_m3 + vmap.occupied_volume_m3
    return {
        "tunnel_length_m": length_m,
        "tunnel_scans": int(len(np.arange(1.0, length_m, spacing_m))),
        "tunnel_seconds_with_clearance": round(elapsed, 1),
        "tunnel_bounding_box_m3": round(float(np.prod(vmap.bounds_max - vmap.origin))),
        "tunnel_known_volume_m3": round(known, 1),
        "tunnel_blocks": vmap.block_count,
        "tunnel_memory_used_mb": round(vmap.used_memory_bytes / 1e6, 1),
        "tunnel_memory_allocated_mb": round(vmap.memory_bytes / 1e6, 1),
        "tunnel_dense_grid_would_be_mb": round(float(np.prod(vmap.shape)) * 10 / 1e6),
    }
