"""Occupancy map vs OctoMap (pyoctomap) on the same scans of a fixed flight through `mine`, and the
incremental frontier update vs a full recomputation. Prints medians and ratios as JSON.

    .venv/bin/python benchmarks/bench_map.py [--scans 40] [--repeats 3]
"""

from __future__ import annotations

import argparse
import json

from explorer.mapping.map_bench import run_map_bench

if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--scans", type=int, default=40)
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    print(json.dumps(run_map_bench(args.scans, args.repeats), indent=2))
