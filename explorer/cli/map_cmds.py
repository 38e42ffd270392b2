"""`explorer map-bench [--json] [--scans N]`: our occupancy map against OctoMap on the same scans of a
fixed flight through `mine` (throughput, speedup, agreement) and the cost of an incremental frontier
update against a full recomputation at the end of the flight."""

from __future__ import annotations

import argparse

from explorer.cli.args import dumps, int_in, number_in
from explorer.errors import UserError


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser("map-bench", help="benchmark the occupancy map against OctoMap")
    parser.add_argument("--json", action="store_true", help="print the figures as JSON")
    parser.add_argument("--scans", type=int_in(2, 10_000), default=40, help="scans along the fixed flight (default 40)")
    parser.add_argument("--repeats", type=int_in(1, 1000), default=5,
                        help="timed repetitions; medians are reported (default 5)")
    parser.add_argument("--resolution", type=number_in(0.02, 2.0, unit=" of metres"), default=0.2,
                        help="voxel size, metres (default 0.2)")
    parser.set_defaults(handler=map_bench_command)


def map_bench_command(args: argparse.Namespace) -> int:
    if args.scans < 2:
        raise UserError(f"--scans: need at least 2 scans, got {args.scans}")
    if args.repeats < 1:
        raise UserError(f"--repeats: need at least 1, got {args.repeats}")
    if not 0.02 <= args.resolution <= 2.0:
        raise UserError(f"--resolution: expected 0.02 .. 2.0 metres, got {args.resolution}")
    try:
        import pyoctomap  # noqa: F401
    except ImportError:
        raise UserError("map-bench needs the optional benchmark dependency pyoctomap (pip install pyoctomap)") from None
    from explorer.bench.map_bench import run_map_bench
    from explorer.mapping import OccupancyParams

    result = run_map_bench(args.scans, args.repeats, OccupancyParams(resolution_m=args.resolution))
    if args.json:
        print(dumps(result, indent=2))
    else:
        width = max(len(k) for k in result)
        for key, value in result.items():
            print(f"{key:<{width}}  {value}")
    return 0
