"""`explorer planners` (the OMPL planners selectable by name) and `explorer plan-bench` (planning
speed in a mapped scene: median time of one query, validity checks per second; see
benchmarks/bench_planning.py)."""

from __future__ import annotations

import argparse

from explorer.cli.args import dumps, int_in
from explorer.planning import PLANNERS, planner_class


def register(subparsers: argparse._SubParsersAction) -> None:
    listing = subparsers.add_parser("planners", help="list the OMPL planners selectable by name")
    listing.add_argument("--json", action="store_true", help="print the names as a JSON list")
    listing.set_defaults(handler=planners_command)
    bench = subparsers.add_parser("plan-bench", help="median planning time and validity checks/s in a scene")
    bench.add_argument("--scene", default="mine", help="scene with a tunnel network (default: mine)")
    bench.add_argument("--queries", type=int_in(1, 10_000), default=30, help="number of planning queries (default 30)")
    bench.add_argument("--planner", default="RRTConnect", help="OMPL planner name (see `explorer planners`)")
    bench.add_argument("--seed", type=int_in(0, 2**32 - 1), default=0)
    bench.add_argument("--json", action="store_true", help="print the full result as JSON")
    bench.set_defaults(handler=plan_bench_command)


def planners_command(args: argparse.Namespace) -> int:
    names = list(PLANNERS)
    print(dumps(names) if args.json else "\n".join(names))
    return 0


def plan_bench_command(args: argparse.Namespace) -> int:
    from explorer.bench.plan_bench import run_plan_bench

    planner_class(args.planner)  # UnknownNameError (a UserError) before any work
    result = run_plan_bench(args.scene, max(int(args.queries), 1), args.planner, args.seed)
    if args.json:
        print(dumps(result, indent=2))
    else:
        ms, checks = result["planning_ms"], result["validity_checks"]
        print(f"{result['scene']} / {result['planner']}: {result['queries']} queries, median {ms['median']:.1f} ms "
              f"(p90 {ms['p90']:.1f}, target < {result['target_median_ms']:.0f}), success {result['success']:.0%}")
        print(f"validity checks/s: callback {checks['per_s_callback_alone']:,}, while planning "
              f"{checks['per_s_while_planning']:,}, vectorised {checks['per_s_vectorised_live_map']:,}")
    return 0
