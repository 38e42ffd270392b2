"""Occupancy map vs OctoMap (pyoctomap) on the same scans of a fixed flight through `mine`, and the
incremental frontier update vs a full recomputation. Prints medians and ratios as JSON. With
`--tunnel-km`, also maps a straight 1 km tunnel in a mine-sized bounding box and reports memory.

    .venv/bin/python benchmarks/bench_map.py [--scans 40] [--repeats 3] [--tunnel-km]
"""

from __future__ import annotations

import argparse
import json

from explorer.bench.map_bench import long_tunnel_memory, run_map_bench

if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--scans", type=int, default=40)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--tunnel-km", action="store_true", help="also the 1 km tunnel memory figure")
    args = parser.parse_args()
    result = run_map_bench(args.scans, args.repeats)
    if args.tunnel_km:
        result.update(long_tunnel_memory())
    print(json.dumps(result, indent=2))
