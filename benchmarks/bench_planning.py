"""Planning speed in the mapped `mine`: median planning time of one query (target < 50 ms), validity
checks per second (OMPL callback alone, while planning, vectorised on the live map), geodesic
way-home field and nearest-valid-state search. Prints JSON.

    .venv/bin/python benchmarks/bench_planning.py [--queries 30] [--planner RRTConnect] [--scene mine]
"""

from __future__ import annotations

import argparse
import json

from explorer.bench.plan_bench import run_plan_bench

if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--queries", type=int, default=30)
    parser.add_argument("--planner", default="RRTConnect")
    parser.add_argument("--scene", default="mine")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    print(json.dumps(run_plan_bench(args.scene, args.queries, args.planner, args.seed), indent=2))
