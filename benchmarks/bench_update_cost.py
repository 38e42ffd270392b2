"""Update cost against known volume over a long flight: does a frontier or region update cost as much at
the end of a big mission as at its start?

The flight (benchmark scaffolding, not a mission): a depth-first walk over the tunnel network of a large
generated mine (`explorer scene generate --size large`), flying back along every dead end as a drone
would, a scan every `--step` metres. After each scan the frontier tracker is brought up to date; every
`--every` scans (a mission re-segments once a flight, not once a scan) the region tracker updates. Each
update is timed (wall and CPU of the process) with the map's known volume (free + occupied) then.

Prints JSON: per part (`frontiers`, `regions`, and with `--full` the region tracker recomputing
everything, `RegionParams(incremental=False)`) the median cost of the updates made while the known
volume was within +-5 % of 10 %, 50 % and 100 % of the final known volume, the ratio of the last to the
first, and (`--curve FILE`) every update as CSV rows `part,scan,known_m3,wall_ms,cpu_ms`.

    .venv/bin/python benchmarks/bench_update_cost.py [--seed 303] [--size large] [--step 1.0] [--every 5]
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path

import numpy as np
from network_flight import flight_positions  # benchmarks/network_flight.py (this script's folder)

from explorer.mapping import FrontierTracker, VoxelMap
from explorer.regions import RegionParams, RegionTracker
from explorer.scene import load_scene
from explorer.scene.generator import generate_scene, write_scene
from explorer.sim.sensor import ToFSensor

FRACTIONS = (0.1, 0.5, 1.0)
WINDOW = 0.05  # an update counts for a fraction f when its known volume is within f +- WINDOW of the final


def _timed(fn) -> tuple[float, float]:
    t0, c0 = time.perf_counter(), time.process_time()
    fn()
    return (time.perf_counter() - t0) * 1e3, (time.process_time() - c0) * 1e3


def run(seed: int, size: str, step_m: float, every: int, full: bool, limit: int | None) -> dict:
    with tempfile.TemporaryDirectory() as tmp:
        scene = load_scene(write_scene(generate_scene(seed, size), Path(tmp) / f"generated-{size}-{seed}"))
    vmap = VoxelMap(scene.bounds_min, scene.bounds_max)
    sensor = ToFSensor(scene, seed=0)
    frontiers = FrontierTracker(vmap)
    trackers = {"regions": RegionTracker(vmap, scene.robot.radius_m, scene.sensor.range_m)}
    if full:
        trackers["regions_full"] = RegionTracker(vmap, scene.robot.radius_m, scene.sensor.range_m,
                                                 RegionParams(incremental=False))
    rows: list[tuple[str, int, float, float, float]] = []
    positions = flight_positions(scene, step_m, fly_back=True)
    if limit is not None:
        positions = positions[:limit]
    for i, p in enumerate(positions):
        update = vmap.insert_scan(sensor.scan(p, time_s=float(i)))
        wall, cpu = _timed(lambda u=update: (frontiers.note(u), frontiers.flush()))
        known = vmap.free_volume_m3 + vmap.occupied_volume_m3
        rows.append(("frontiers", i, known, wall, cpu))
        if i % every == 0 or i == len(positions) - 1:
            clusters = frontiers.all_clusters
            for part, tracker in trackers.items():
                wall, cpu = _timed(lambda t=tracker, q=p, c=clusters, k=i: t.update(q, c, float(k)))
                rows.append((part, i, known, wall, cpu))
    final = rows[-1][2]
    out: dict = {"scene": scene.name, "scans": len(positions), "region_updates": sum(r[0] == "regions" for r in rows),
                 "final_known_m3": round(final, 1), "step_m": step_m, "every": every}
    for part in ("frontiers", *trackers):
        mine = [r for r in rows if r[0] == part]
        summary: dict = {}
        for f in FRACTIONS:
            near = [r for r in mine if abs(r[2] / final - f) <= WINDOW]
            if f == 1.0:
                near = [r for r in mine if r[2] / final >= 1.0 - 2 * WINDOW]
            summary[f"at_{int(f * 100)}pct"] = {
                "updates": len(near), "known_m3": round(float(np.median([r[2] for r in near])), 1) if near else None,
                "wall_ms": round(float(np.median([r[3] for r in near])), 2) if near else None,
                "cpu_ms": round(float(np.median([r[4] for r in near])), 2) if near else None}
        first, last = summary["at_10pct"]["cpu_ms"], summary["at_100pct"]["cpu_ms"]
        summary["cpu_ratio_100_over_10"] = round(last / first, 2) if first and last else None
        out[part] = summary
    out["rows"] = rows
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--seed", type=int, default=303)
    parser.add_argument("--size", default="large", choices=("small", "medium", "large"))
    parser.add_argument("--step", type=float, default=1.0, help="metres between scans")
    parser.add_argument("--every", type=int, default=5, help="scans between region updates")
    parser.add_argument("--full", action="store_true", help="also time a region tracker recomputing everything")
    parser.add_argument("--limit", type=int, default=None, help="stop after this many scans")
    parser.add_argument("--curve", default=None, help="write every update as CSV to this file")
    args = parser.parse_args()
    out = run(args.seed, args.size, args.step, args.every, args.full, args.limit)
    rows = out.pop("rows")
    if args.curve:
        lines = ["part,scan,known_m3,wall_ms,cpu_ms", *(f"{p},{i},{k:.1f},{w:.3f},{c:.3f}" for p, i, k, w, c in rows)]
        Path(args.curve).write_text("\n".join(lines) + "\n")
    print(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
