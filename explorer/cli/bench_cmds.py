"""`explorer bench`: a sweep of missions into a results store, then its reports (docs/sweeps.md).

    explorer bench                                   Problems 1-5 x every strategy: Table I, Figures 7-8
    explorer bench --scenes mine,corpus:* --strategies all --budgets none,0.4 --seeds 0-19
    explorer bench --corpus --split report           every strategy on a corpus split, no budget
    explorer bench --resume --out STORE              go on with the sweep STORE recorded last
    explorer bench report STORE                      the reports, from the store alone

Missions run as Ray tasks (a local Ray by default, a cluster by --address or RAY_ADDRESS) or, with
`--backend pool`, in a plain process pool. The harnesses live in `explorer.bench`.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from explorer.cli.args import int_in, output_tree
from explorer.errors import UserError

_GRAMMAR = ("scenes", "strategies", "budgets", "seeds", "problems")


def register(subparsers: argparse._SubParsersAction) -> None:
    bench = subparsers.add_parser("bench", help="sweeps of missions into a results store; Table I, Figures 7-8")
    bench.add_argument("--out", default="out/bench", type=output_tree, help="the results store (a folder)")
    bench.add_argument("--scenes", default="", help="comma-separated: bundled names, corpus:NAME or corpus:GLOB, "
                       "gen:SIZE:SEED (default: Problems 1-5)")
    bench.add_argument("--strategies", default=None, help="all (the default), or a comma-separated subset")
    bench.add_argument("--budgets", default=None,
                       help="comma-separated: none (the default), fractions of the oracle's time (0.4), seconds (300s)")
    bench.add_argument("--seeds", default=None, help="a range (0-19), a list (3,5,9) or a count (10 = 0-9; default 1)")
    bench.add_argument("--problems", default="", help="Problems preset subset, e.g. problem-1,problem-5")
    bench.add_argument("--jobs", type=int_in(1, 256), default=1, help="local workers (Ray CPUs or pool processes)")
    bench.add_argument("--backend", default="ray", choices=("ray", "pool"), help="Ray tasks, or a process pool")
    bench.add_argument("--address", default=None, help="a Ray cluster (default: RAY_ADDRESS, else a local Ray)")
    bench.add_argument("--max-missions", type=int_in(1, 10_000_000), default=None,
                       help="fly a sweep bigger than the default limit of 2000 missions")
    bench.add_argument("--resume", action="store_true", help="go on with the sweep the store recorded last")
    bench.add_argument("--retry-failed", action="store_true", help="fly again the missions stored as failed")
    bench.add_argument("--json-progress", action="store_true", help="one JSON line per mission on stdout")
    bench.add_argument("--no-report", action="store_true", help="fly only; `explorer bench report` later")
    bench.add_argument("--corpus", action="store_true", help="every corpus scene of --split, no budget")
    bench.add_argument("--split", default="report", choices=("tune", "report", "all", "both"),
                       help="corpus split: tune, report, both (tune and report) or all (every catalogue scene)")
    bench.set_defaults(handler=bench_command)
    actions = bench.add_subparsers(dest="bench_action", metavar="report")
    report = actions.add_parser("report", help="Table I, Figures 7-8, coverage curves, corpus table from a store")
    report.add_argument("store", type=Path, help="a results store folder")
    report.add_argument("--out", dest="report_out", default=None, type=output_tree,
                        help="where to write (default: the store)")
    report.add_argument("--code-version", default=None, help="report this code version (default: the newest)")
    report.set_defaults(handler=report_command)


def _corpus_scenes(split: str, wanted: str) -> str:
    from explorer.bench.corpus_bench import expected_cost
    from explorer.scene.corpus import split_names

    splits = ("tune", "report") if split == "both" else (split,)
    names = [n for s in splits for n in split_names(s)]
    chosen = [n.strip() for n in wanted.split(",") if n.strip()]
    for name in chosen:
        if name.removeprefix("corpus:") not in names:
            raise UserError(f"--scenes: {name!r} is not in the {split} split")
    if chosen:
        names = [n for n in names if n in {c.removeprefix("corpus:") for c in chosen}]
    if not names:
        raise UserError(f"--split: the {split} split holds no scenes")
    names.sort(key=expected_cost)  # the quick scenes first: a long run stopped part way has flown the most
    return ",".join(f"corpus:{n}" for n in names)


def _spec(args: argparse.Namespace):
    from explorer.bench.store import ResultsStore
    from explorer.bench.sweep import sweep_from_args

    if args.resume:
        given = [f"--{name}" for name in _GRAMMAR if getattr(args, name)] + (["--corpus"] if args.corpus else [])
        if given:
            raise UserError(f"--resume: goes on with the sweep the store recorded; give no {', '.join(given)}")
        store = ResultsStore(Path(args.out))
        if not store.is_store():
            raise UserError(f"--resume: {args.out} is not a results store yet")
        return store.last_sweep()
    strategies, seeds = args.strategies or "all", args.seeds or "1"
    if args.corpus:
        if args.budgets not in (None, "none"):
            raise UserError("--budgets: the corpus benchmark flies without a budget")
        return sweep_from_args(_corpus_scenes(args.split, args.scenes), strategies, "none", seeds, "")
    return sweep_from_args(args.scenes, strategies, args.budgets or "none", seeds, args.problems)


def bench_command(args: argparse.Namespace) -> int:
    from explorer.bench.progress import JsonLines, RichBar
    from explorer.bench.store import ResultsStore
    from explorer.bench.store_report import write_store_report
    from explorer.bench.sweep import DEFAULT_MAX_MISSIONS
    from explorer.bench.sweep_run import SweepOptions, run_sweep

    spec = _spec(args)
    store = ResultsStore(Path(args.out))
    store.meta()  # a folder holding a store of another format is refused before anything flies
    options = SweepOptions(backend=args.backend, workers=args.jobs, address=args.address,
                           max_missions=args.max_missions or DEFAULT_MAX_MISSIONS, retry_failed=args.retry_failed)

    def view(progress):
        return JsonLines(sys.stdout) if args.json_progress else RichBar(progress, sys.stderr)

    try:
        progress = run_sweep(spec, store, options, view)
    except KeyboardInterrupt:
        print(f"interrupted: what finished is in {store.root}; `explorer bench --resume --out {store.root}` goes on",
              file=sys.stderr)
        return 130
    print(f"{progress.done} flown, {progress.failed} failed, {progress.skipped} already in {store.root}",
          file=sys.stderr)
    if not args.no_report:
        report = write_store_report(store)
        print(f"wrote {len(report.files)} report files in {store.root} ({report.missions} missions, "
              f"{report.failed} failed, code {report.code_version})", file=sys.stderr)
    return 1 if progress.failed else 0


def report_command(args: argparse.Namespace) -> int:
    from explorer.bench.store import ResultsStore
    from explorer.bench.store_report import write_store_report

    if not args.store.is_dir():
        raise UserError(f"{args.store}: no such results store folder")
    report = write_store_report(ResultsStore(args.store), args.report_out, args.code_version)
    for path in report.files:
        print(path)
    print(f"{report.missions} missions, {report.failed} failed, code {report.code_version}", file=sys.stderr)
    return 0
