"""RegionTracker.update over a scripted flight through a bundled scene, side by side on the same map
after every scan: `new` the incremental update (the default), `full` the same code recomputing
everything (`RegionParams(incremental=False)`), `before` the tracker as it was at git commit
`--before` (loaded from git into a temporary package). Prints medians, maxima and ratios as JSON: wall
time and CPU time of the process (on a loaded machine the CPU time is the steadier figure).

The flight (benchmark scaffolding, not a mission): a depth-first walk over the scene's tunnel
network from the start, a scan every `--step` metres along each tunnel the drone fits through.

    .venv/bin/python benchmarks/bench_regions.py [--scene mine] [--step 1.0] [--modes new,full,before]
"""

from __future__ import annotations

import argparse
import importlib
import importlib.util
import json
import time

import numpy as np
from git_tree import revision_packages  # benchmarks/git_tree.py (this script's folder)
from network_flight import flight_positions  # benchmarks/network_flight.py (this script's folder)

from explorer.mapping import FrontierTracker, VoxelMap
from explorer.regions import RegionParams, RegionTracker
from explorer.scene import load_scene
from explorer.sim.sensor import ToFSensor


def load_before(commit: str):
    """The RegionTracker/RegionParams of `commit`: its region code (explorer/regions/, or the
    explorer/mapping/region*.py modules and the kernels they used before regions had a package of their
    own) copied under /tmp by `revision_packages`; the map itself is the working tree's."""
    name = revision_packages(commit, "bench_regions", ("regions", "mapping/region*.py", "mapping/_kernels.py"))
    own_package = importlib.util.find_spec(f"{name}.regions") is not None
    mod = importlib.import_module(f"{name}.regions" if own_package else f"{name}.mapping.regions")
    return mod.RegionTracker, mod.RegionParams


def run(scene_name: str, step_m: float, modes_wanted: list[str], before: str) -> dict:
    scene = load_scene(scene_name)
    vmap = VoxelMap(scene.bounds_min, scene.bounds_max)
    sensor = ToFSensor(scene, seed=0)
    frontiers = FrontierTracker(vmap)
    makers = {"new": lambda: RegionTracker(vmap, scene.robot.radius_m, scene.sensor.range_m, RegionParams()),
              "full": lambda: RegionTracker(vmap, scene.robot.radius_m, scene.sensor.range_m,
                                            RegionParams(incremental=False))}
    if "before" in modes_wanted:
        tracker_cls, params_cls = load_before(before)
        makers["before"] = lambda: tracker_cls(vmap, scene.robot.radius_m, scene.sensor.range_m, params_cls())
    modes = [m for m in modes_wanted if m in makers]
    trackers = {m: makers[m]() for m in modes}
    times: dict[str, list[float]] = {m: [] for m in modes}
    cpu: dict[str, list[float]] = {m: [] for m in modes}
    for i, p in enumerate(flight_positions(scene, step_m, fly_back=False)):
        frontiers.update(vmap.insert_scan(sensor.scan(p, time_s=float(i))))
        for m, tr in trackers.items():
            t0, c0 = time.perf_counter(), time.process_time()
            tr.update(p, frontiers.all_clusters, float(i))
            times[m].append(time.perf_counter() - t0)
            cpu[m].append(time.process_time() - c0)
    out: dict = {"scene": scene_name, "scans": len(times[next(iter(modes))]),
                 "known_free_m3": round(vmap.free_volume_m3, 1)}
    for m, tr in trackers.items():
        t = np.asarray(times[m]) * 1e3
        c = np.asarray(cpu[m]) * 1e3
        known = [r for r in tr.regions.values() if r.known]
        out[m] = {"median_ms": round(float(np.median(t)), 1), "max_ms": round(float(t.max()), 1),
                  "cpu_median_ms": round(float(np.median(c)), 1), "cpu_max_ms": round(float(c.max()), 1),
                  "median_last_quarter_ms": round(float(np.median(t[3 * len(t) // 4:])), 1),
                  "cpu_median_last_quarter_ms": round(float(np.median(c[3 * len(c) // 4:])), 1),
                  "total_s": round(float(t.sum()) / 1e3, 2), "regions_known": len(known),
                  "regions_unexplored": len(tr.regions) - len(known), "entrances": len(tr.entrances)}
    for m in modes:
        if m != "new" and "new" in modes:
            out[f"ratio_{m}_over_new"] = {k: round(out[m][k] / max(out["new"][k], 1e-6), 1)
                                          for k in ("median_ms", "max_ms", "cpu_median_ms", "cpu_max_ms",
                                                    "total_s")}
    return out


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--scene", default="mine")
    parser.add_argument("--step", type=float, default=1.0)
    parser.add_argument("--modes", default="new,full,before")
    parser.add_argument("--before", default="540fec2", help="git commit of the `before` tracker")
    args = parser.parse_args()
    print(json.dumps(run(args.scene, args.step, args.modes.split(","), args.before), indent=2))
