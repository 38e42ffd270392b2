"""`explorer bench`: Problems 1-5 with every strategy (table.md, results.csv, coverage_curves.csv,
Figure 7/8-like plots); `explorer bench --corpus`: every strategy on every scene of a corpus split
(corpus_table.md, corpus_results.csv). The harnesses live in `explorer.bench`, outside the core."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from explorer.cli.args import int_in, output_tree
from explorer.errors import UserError
from explorer.mission import STRATEGIES
from explorer.mission.metrics import Metrics


def register(subparsers: argparse._SubParsersAction) -> None:
    bench = subparsers.add_parser("bench", help="Problems 1-5 with every strategy: Table I, Figures 7-8")
    bench.add_argument("--out", default="out/bench", type=output_tree, help="output folder")
    bench.add_argument("--seeds", type=int_in(1, 1000), default=1, help="seeds per problem and strategy")
    bench.add_argument("--jobs", type=int_in(1, 64), default=1, help="missions in parallel")
    bench.add_argument("--strategies", default=",".join(STRATEGIES), help="comma-separated subset")
    bench.add_argument("--problems", default="", help="comma-separated subset, e.g. problem-1,problem-5")
    bench.add_argument("--corpus", action="store_true", help="run the corpus benchmark instead (no budget)")
    bench.add_argument("--split", default="report", choices=("tune", "report", "all", "both"),
                       help="corpus split: tune, report, both (tune and report) or all (every catalogue scene)")
    bench.add_argument("--scenes", default="", help="corpus: comma-separated subset of the split's scenes")
    bench.set_defaults(handler=bench_command)


def _strategies(text: str) -> list[str]:
    strategies = [s for s in text.split(",") if s]
    for s in strategies:
        if s not in STRATEGIES:
            raise UserError(f"--strategies: unknown strategy {s!r}; expected some of {', '.join(STRATEGIES)}")
    return strategies


def corpus_bench_command(args: argparse.Namespace) -> int:
    from explorer.bench.corpus_bench import corpus_jobs, run_corpus_bench
    from explorer.bench.corpus_report import write_corpus_outputs
    from explorer.scene.corpus import split_names

    if args.jobs < 1 or args.seeds < 1:
        raise UserError("--jobs and --seeds must be at least 1")
    splits = ("tune", "report") if args.split == "both" else (args.split,)
    names = {split: split_names(split) for split in splits}
    wanted = [s for s in args.scenes.split(",") if s]
    if wanted:
        known = {n for group in names.values() for n in group}
        for name in wanted:
            if name not in known:
                raise UserError(f"--scenes: {name!r} is not in the {args.split} split")
        names = {split: [n for n in group if n in wanted] for split, group in names.items()}
    jobs = corpus_jobs(names, tuple(_strategies(args.strategies)), args.seeds)
    done: list = []

    def progress(r) -> None:
        done.append(r)
        write_corpus_outputs(Path(args.out), done)  # so far: a long run that is stopped keeps what it flew
        print(f"{r.scene}/{r.strategy}/seed{r.seed}: " + (f"error: {r.error}" if r.error else
              f"coverage {r.coverage:.3f}, {r.end_reason}, {r.exploration_time_s:.0f}s, home={r.returned_home}, "
              f"pacing {r.pacing_count}"), file=sys.stderr, flush=True)

    rows = run_corpus_bench(jobs, workers=args.jobs, progress=progress)
    table, results = write_corpus_outputs(Path(args.out), rows)
    print(f"wrote {table} and {results}")
    return 0


def bench_command(args: argparse.Namespace) -> int:
    from explorer.bench.missions import BenchSpec, oracle_tours, run_bench
    from explorer.bench.report import write_bench_outputs

    if args.corpus:
        return corpus_bench_command(args)
    strategies = _strategies(args.strategies)
    problems = [p for p in args.problems.split(",") if p]
    out = Path(args.out)
    spec = BenchSpec(strategies=tuple(strategies), seeds=args.seeds, problems=tuple(problems))
    oracles = oracle_tours(spec)  # before the missions, whose scoring then finds them in the disk cache
    results: list[Metrics] = run_bench(spec, jobs=args.jobs, progress=lambda m: print(
        f"{m.scene}/{m.preset}/{m.strategy}/seed{m.seed}: coverage {m.coverage:.2f}, "
        f"{m.exploration_time_s:.0f}s, home={m.returned_home}"
        + ("" if m.path_over_oracle is None else f", path / oracle {m.path_over_oracle:.2f}"),
        file=sys.stderr, flush=True))
    write_bench_outputs(out, results, oracles)
    print(f"wrote {out / 'table.md'}, {out / 'results.csv'}, {out / 'coverage_curves.csv'} and plots in {out}")
    return 0
