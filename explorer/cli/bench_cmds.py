"""`explorer bench`: Problems 1-5 with every strategy (table.md, results.csv, coverage_curves.csv,
Figure 7/8-like plots). The harness lives in `explorer.bench`, outside the core."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from explorer.errors import UserError
from explorer.mission import STRATEGIES
from explorer.mission.metrics import Metrics


def register(subparsers: argparse._SubParsersAction) -> None:
    bench = subparsers.add_parser("bench", help="Problems 1-5 with every strategy: Table I, Figures 7-8")
    bench.add_argument("--out", default="out/bench", help="output folder")
    bench.add_argument("--seeds", type=int, default=1, help="seeds per problem and strategy")
    bench.add_argument("--jobs", type=int, default=1, help="missions in parallel")
    bench.add_argument("--strategies", default=",".join(STRATEGIES), help="comma-separated subset")
    bench.add_argument("--problems", default="", help="comma-separated subset, e.g. problem-1,problem-5")
    bench.set_defaults(handler=bench_command)


def bench_command(args: argparse.Namespace) -> int:
    from explorer.bench.missions import BenchSpec, oracle_tours, run_bench
    from explorer.bench.report import write_bench_outputs

    strategies = [s for s in args.strategies.split(",") if s]
    for s in strategies:
        if s not in STRATEGIES:
            raise UserError(f"--strategies: unknown strategy {s!r}; expected some of {', '.join(STRATEGIES)}")
    problems = [p for p in args.problems.split(",") if p]
    spec = BenchSpec(strategies=tuple(strategies), seeds=args.seeds, problems=tuple(problems))
    oracles = oracle_tours(spec)  # before the missions, whose scoring then finds them in the disk cache
    results: list[Metrics] = run_bench(spec, jobs=args.jobs, progress=lambda m: print(
        f"{m.scene}/{m.preset}/{m.strategy}/seed{m.seed}: coverage {m.coverage:.2f}, "
        f"{m.exploration_time_s:.0f}s, home={m.returned_home}"
        + ("" if m.path_over_oracle is None else f", path / oracle {m.path_over_oracle:.2f}"),
        file=sys.stderr, flush=True))
    out = Path(args.out)
    write_bench_outputs(out, results, oracles)
    print(f"wrote {out / 'table.md'}, {out / 'results.csv'}, {out / 'coverage_curves.csv'} and plots in {out}")
    return 0
