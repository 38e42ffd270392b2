"""The per-scan pipeline of a mission (sensor, map insertion, clearance, frontiers, validity), timed stage
by stage on a fixed scripted flight through a scene, and the real-time factor it implies.

The flight (benchmark scaffolding, not a mission): a depth-first walk over the scene's tunnel network
from the start, a scan every `--step` metres (0.2 m: 1 m/s at the sensor's 5 Hz, as Navigate flies),
the first `--scans` of them. Per scan, as `expand_map` / `_execute` do:

- sensor: `ToFSensor.scan` (shared by both code paths: the same scan goes into both maps);
- insert: `VoxelMap.insert_rays` (occupancy);
- clearance: `ClearanceField.update` of the changed box (`new`: marks blocks dirty, the reads below
  recompute what they need);
- frontiers: `new` notes the update (lazy) and reads the clusters once per simulated second (the
  FrontiersEvent's rate) and before each "plan" (every `--plan-every` scans); `before` updates eagerly
  every scan, as Navigate did;
- validity: `note_update`, the planner's snapshot before each "plan", and CheckCollision of the
  remaining path (the next `--lookahead-m` of the flight), as `_execute` does before every move;
- total: the sum, and the real-time factor = flight seconds per scan (step / speed) / total.

With `--compare` the map, clearance, frontier and validity modules of git commit `--before` are loaded
into a temporary package and run side by side on the same scans (`--before-lazy`: its tracker on the
same lazy schedule as the new one, to compare two lazy trackers like for like), interleaved scan by scan (so machine
load hits both alike). Prints medians (ms) and ratios as JSON; CPU time medians too (steadier on a
loaded machine).

    .venv/bin/python benchmarks/bench_pipeline.py [--scene mine] [--scans 600] [--compare]
"""

from __future__ import annotations

import argparse
import importlib
import json
import time

import numpy as np
from git_tree import revision_packages  # benchmarks/git_tree.py (this script's folder)
from network_flight import flight_positions  # benchmarks/network_flight.py (this script's folder)

from explorer.mapping import FrontierTracker, VoxelMap
from explorer.planning.validity import ValidityChecker
from explorer.scene import load_scene
from explorer.sim.sensor import ToFSensor

STAGES = ("insert", "clearance", "frontiers", "validity")


def load_before(commit: str) -> dict:
    """The voxel map, frontier and validity modules of `commit` (its explorer/mapping/ and
    explorer/planning/validity.py, copied under /tmp by `revision_packages`), by role."""
    name = revision_packages(commit, "bench_pipeline", ("mapping", "planning/validity.py"))
    return {"voxel_map": importlib.import_module(f"{name}.mapping.voxel_map"),
            "frontiers": importlib.import_module(f"{name}.mapping.frontiers"),
            "validity": importlib.import_module(f"{name}.planning.validity")}


class Pipeline:
    """One code path: its own map, frontier tracker and validity checker."""

    def __init__(self, scene, vmap_cls, tracker_cls, validity_cls, lazy: bool) -> None:
        self.vmap = vmap_cls(scene.bounds_min, scene.bounds_max)
        self.frontiers = tracker_cls(self.vmap)
        self.validity = validity_cls(self.vmap, scene.robot.radius_m)
        self.lazy = lazy and hasattr(self.frontiers, "note")
        self.wall: dict[str, list[float]] = {s: [] for s in STAGES}
        self.cpu: dict[str, list[float]] = {s: [] for s in STAGES}

    def _timed(self, stage: str, fn, *args):
        t0, c0 = time.perf_counter(), time.process_time()
        out = fn(*args)
        self.wall[stage].append(time.perf_counter() - t0)
        self.cpu[stage].append(time.process_time() - c0)
        return out

    def step(self, scan, read_frontiers: bool, plan: bool, remaining: np.ndarray) -> None:
        update = self._timed("insert", self.vmap.insert_rays, scan.origin, scan.endpoints, scan.hit)
        self._timed("clearance", self._clearance, update)
        self._timed("frontiers", self._frontiers, update, read_frontiers or plan)
        self._timed("validity", self._validity, update, plan, remaining)

    def _clearance(self, update) -> None:
        if not update.empty:
            self.vmap.clearance.update(update.lo, update.hi)

    def _frontiers(self, update, read: bool) -> None:
        if self.lazy:
            self.frontiers.note(update)
            if read:
                _ = self.frontiers.clusters
        elif not update.empty:
            self.frontiers.update(update)

    def _validity(self, update, plan: bool, remaining: np.ndarray) -> None:
        self.validity.note_update(update)
        if plan:
            self.validity.snapshot()  # what the motion planner reads
        self.validity.first_invalid(remaining)

    def finish(self) -> list:
        return self.frontiers.clusters

    def summary(self, sensor_ms: np.ndarray, flight_s_per_scan: float) -> dict:
        out: dict = {}
        total = sensor_ms.copy()
        cpu_total = sensor_ms.copy()
        for s in STAGES:
            w = np.asarray(self.wall[s]) * 1e3
            c = np.asarray(self.cpu[s]) * 1e3
            total += w
            cpu_total += c
            out[s] = {"median_ms": round(float(np.median(w)), 2), "mean_ms": round(float(w.mean()), 2),
                      "cpu_mean_ms": round(float(c.mean()), 2)}
        out["total"] = {"median_ms": round(float(np.median(total)), 2), "mean_ms": round(float(total.mean()), 2),
                        "cpu_mean_ms": round(float(cpu_total.mean()), 2)}
        out["real_time_factor_median"] = round(flight_s_per_scan * 1e3 / float(np.median(total)), 1)
        out["real_time_factor_mean"] = round(flight_s_per_scan * 1e3 / float(total.mean()), 1)
        out["real_time_factor_cpu_mean"] = round(flight_s_per_scan * 1e3 / float(cpu_total.mean()), 1)
        return out


def run(args) -> dict:
    scene = load_scene(args.scene)
    sensor = ToFSensor(scene, seed=0)
    points = flight_positions(scene, args.step)[: args.scans]
    pipelines = {"new": Pipeline(scene, VoxelMap, FrontierTracker, ValidityChecker, lazy=True)}
    if args.compare:
        old = load_before(args.before)
        pipelines["before"] = Pipeline(scene, old["voxel_map"].VoxelMap, old["frontiers"].FrontierTracker,
                                       old["validity"].ValidityChecker, lazy=args.before_lazy)
    speed = float(scene.robot.max_speed_mps)
    flight_s = args.step / speed
    read_every = max(1, int(round(1.0 / flight_s)))  # the FrontiersEvent: once per simulated second
    look = max(1, int(round(args.lookahead_m / args.step)))
    warm = sensor.scan(points[0], time_s=0.0)  # compile / warm every code path on a throw-away map
    for p in pipelines.values():
        Pipeline(scene, type(p.vmap), type(p.frontiers), type(p.validity), p.lazy).step(warm, True, True,
                                                                                        points[:5])
    sensor_ms = []
    for i, q in enumerate(points):
        t0 = time.perf_counter()
        scan = sensor.scan(q, time_s=i * flight_s)
        sensor_ms.append((time.perf_counter() - t0) * 1e3)
        read = i % read_every == 0 or i == len(points) - 1
        plan = i % args.plan_every == 0
        for p in pipelines.values():
            p.step(scan, read, plan, points[i : i + look])
    sensor_arr = np.asarray(sensor_ms)
    out: dict = {"scene": args.scene, "scans": len(points), "step_m": args.step,
                 "flight_s_per_scan": flight_s, "free_m3": round(pipelines["new"].vmap.free_volume_m3, 1),
                 "sensor": {"median_ms": round(float(np.median(sensor_arr)), 2),
                            "mean_ms": round(float(sensor_arr.mean()), 2)}}
    clusters = {}
    for name, p in pipelines.items():
        clusters[name] = p.finish()
        out[name] = p.summary(sensor_arr, flight_s)
        out[name]["clusters"] = len(clusters[name])
    if "before" in pipelines:
        a, b = pipelines["new"], pipelines["before"]
        out["same_frontier_voxels"] = bool(np.array_equal(a.frontiers.frontier_voxel_indices(),
                                                          b.frontiers.frontier_voxel_indices()))
        lo, hi = a.vmap.known_index_box()
        out["same_clearance"] = bool(np.array_equal(a.vmap.dense_clearance(lo, hi), b.vmap.dense_clearance(lo, hi)))
        out["same_clusters"] = bool(len(clusters["new"]) == len(clusters["before"]) and all(
            x.id == y.id and np.array_equal(x.voxels, y.voxels) and np.array_equal(x.centroid, y.centroid)
            for x, y in zip(clusters["new"], clusters["before"], strict=False)))
        out["same_states"] = bool(np.array_equal(a.vmap.dense_states(lo, hi), b.vmap.dense_states(lo, hi)))
        out["ratio_before_over_new"] = {
            s: round(out["before"][s]["mean_ms"] / max(out["new"][s]["mean_ms"], 1e-6), 2) for s in (*STAGES, "total")
        }
    return out


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--scene", default="mine")
    parser.add_argument("--scans", type=int, default=600)
    parser.add_argument("--step", type=float, default=0.2, help="metres between scans")
    parser.add_argument("--plan-every", type=int, default=50, help="scans between two planner calls")
    parser.add_argument("--lookahead-m", type=float, default=10.0, help="remaining path CheckCollision checks")
    parser.add_argument("--compare", action="store_true", help="also the code of git commit --before")
    parser.add_argument("--before", default="d3edbd04614176b3247451a7fd384bed98eef0b9")
    parser.add_argument("--before-lazy", action="store_true",
                        help="the --before tracker notes and reads on the same schedule as the new one (compare "
                             "two lazy trackers like for like) instead of updating every scan")
    print(json.dumps(run(parser.parse_args()), indent=2))
