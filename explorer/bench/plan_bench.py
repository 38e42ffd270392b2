"""The planning benchmark (benchmarks/bench_planning.py, `explorer plan-bench`): one query's planning
time in a mapped `mine`, validity checks per second, and the cost of the geodesic fields.

The map is built the way a mission would see the mine after flying its tunnels: real ToF scans every
few metres along the scene's tunnel network (tunnels too narrow for the drone are skipped).
"""

from __future__ import annotations

import statistics
import time

import numpy as np
from ompl import base as ob

from explorer.errors import UserError
from explorer.planning.geodesic import GeodesicField
from explorer.planning.motion_planner import MotionPlanner, planner_class


def _network_points(scene, spacing_m: float, min_width_m: float) -> np.ndarray:
    nodes = {k: np.asarray(v, float) for k, v in scene.network.nodes.items()}
    points = []
    for t in scene.network.tunnels:
        if t.width_m < min_width_m:
            continue
        a, b = nodes[t.start], nodes[t.end]
        n = max(int(np.ceil(np.linalg.norm(b - a) / spacing_m)), 1)
        points += [a + (b - a) * i / n for i in range(n + 1)]
    return np.array(points)


def build_mine_map(scene_name: str = "mine", spacing_m: float = 4.0):
    """(scene, vmap, scan points (n, 3), seconds to build) for a scene with a tunnel network."""
    from explorer.mapping import VoxelMap
    from explorer.scene import load_scene
    from explorer.sim.sensor import ToFSensor

    scene = load_scene(scene_name)
    sensor = ToFSensor(scene, seed=0)
    vmap = VoxelMap(scene.bounds_min, scene.bounds_max)
    points = _network_points(scene, spacing_m, min_width_m=4 * scene.robot.radius_m)
    t0 = time.perf_counter()
    for p in points:
        vmap.insert_scan(sensor.scan(p))
    return scene, vmap, points, time.perf_counter() - t0


def _callback_rate(planner: MotionPlanner, points: np.ndarray, repeats: int = 20000) -> float:
    """Validity checks per second of the OMPL callback alone on states in the mapped space."""
    snap = planner.validity.snapshot()
    counter = [0]
    check = snap.make_callback(counter)
    space = ob.RealVectorStateSpace(3)
    states = []
    for p in points[:200]:
        s = space.allocState()
        for a in range(3):
            s[a] = float(p[a])
        states.append(s)
    n = 0
    t0 = time.perf_counter()
    while n < repeats:
        for s in states:
            check(s)
        n += len(states)
    return n / (time.perf_counter() - t0)


def _full_rebuild_ms(scene, vmap, repeats: int = 3) -> float:
    """Median milliseconds of building the planning snapshot from scratch (the known box outgrew it)."""
    times = []
    for _ in range(repeats):
        fresh = MotionPlanner(vmap, scene.robot.radius_m)
        t0 = time.perf_counter()
        fresh.validity.snapshot()
        times.append(time.perf_counter() - t0)
    return 1e3 * statistics.median(times)


def run_plan_bench(scene_name: str = "mine", queries: int = 30, planner: str = "RRTConnect",
                   seed: int = 0) -> dict:
    """Medians over `queries` random queries between connected mapped tunnel points >= 10 m apart."""
    planner_class(planner)  # an unknown name fails before the map is built
    scene, vmap, points, build_s = build_mine_map(scene_name)
    mp = MotionPlanner(vmap, scene.robot.radius_m, planner=planner, time_limit_s=1.0, seed=seed)
    valid_pts = points[mp.is_valid(points)]
    # only pairs the map connects (beyond the narrow passage is mapped but unreachable: no query there)
    if len(valid_pts) < 2:
        raise UserError(f"plan-bench: scene {scene_name!r} has fewer than two valid mapped tunnel points")
    reachable = np.isfinite(GeodesicField(mp.validity, valid_pts[0]).distance_at(valid_pts))
    valid_pts = valid_pts[reachable]
    spread = float(np.linalg.norm(valid_pts.max(axis=0) - valid_pts.min(axis=0)))
    min_separation_m = min(10.0, 0.5 * spread)
    rng = np.random.default_rng(seed)
    times: list[float] = []
    checks: list[int] = []
    lengths: list[float] = []
    statuses: list[str] = []
    direct = 0
    snap_times: list[float] = []
    while len(times) < queries:
        a, b = valid_pts[rng.choice(len(valid_pts), 2, replace=False)]
        if np.linalg.norm(a - b) < min_separation_m:
            continue
        t0 = time.perf_counter()
        mp.validity.snapshot()
        snap_times.append(time.perf_counter() - t0)
        r = mp.plan(a, b)
        times.append(r.planning_time_s)
        checks.append(r.validity_checks)
        statuses.append(r.status.name)
        direct += r.message == "direct"
        if r.ok:
            lengths.append(r.length_m)
    samples = np.concatenate([valid_pts + rng.normal(0, 0.5, valid_pts.shape) for _ in range(50)])
    t0 = time.perf_counter()
    mp.is_valid(samples)
    vector_rate = len(samples) / (time.perf_counter() - t0)
    geo = {}
    for coarsen in (1, 2):
        home = np.asarray(scene.start, float)
        fields = [GeodesicField(mp.validity, home, coarsen=coarsen) for _ in range(3)]
        geo[f"home_field_coarsen{coarsen}_ms"] = 1e3 * statistics.median(f.compute_time_s for f in fields)
    t0 = time.perf_counter()
    for p in valid_pts[:20]:
        mp.validity.nearest_valid_state(p + np.array([0.0, 0.0, 1.2]), toward=p)
    nearest_ms = 1e3 * (time.perf_counter() - t0) / min(len(valid_pts), 20)
    total_checks, total_time = sum(checks), sum(times)
    return {
        "scene": scene_name, "planner": planner, "queries": queries,
        "map": {"scans": int(len(points)), "build_s": round(build_s, 2),
                "free_volume_m3": round(float(vmap.free_volume_m3), 1),
                "known_box_voxels": int(np.prod(np.asarray(vmap.known_index_box()[1]) -
                                                np.asarray(vmap.known_index_box()[0]) + 1))},
        "planning_ms": {"median": round(1e3 * statistics.median(times), 2),
                        "p90": round(1e3 * float(np.percentile(times, 90)), 2),
                        "max": round(1e3 * max(times), 2),
                        "snapshot_median": round(1e3 * statistics.median(snap_times), 2)},
        "target_median_ms": 50.0,
        "min_separation_m": round(min_separation_m, 2),
        "snapshot_full_rebuild_ms": round(_full_rebuild_ms(scene, vmap), 2),
        "success": sum(s == "EXACT" for s in statuses) / len(statuses),
        "direct_paths": direct,
        "median_path_m": round(statistics.median(lengths), 2) if lengths else None,
        "validity_checks": {"median_per_query": int(statistics.median(checks)),
                            "per_s_while_planning": int(total_checks / total_time) if total_time else 0,
                            "per_s_callback_alone": int(_callback_rate(mp, valid_pts)),
                            "per_s_vectorised_live_map": int(vector_rate)},
        "geodesic": {k: round(v, 2) for k, v in geo.items()},
        "nearest_valid_state_ms": round(nearest_ms, 2),
    }
