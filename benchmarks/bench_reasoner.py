"""Reasoner speed: median time of one decision on random mine-like graphs of 50, 200 and 500 regions.

For each size it measures, side by side on the same graphs (several seeds):
  next/phi2   NextBestRgn when a neighbour of the robot's region is a candidate (the usual case),
  next/phi3   NextBestRgn from a dead end (every neighbour explored: the route choice runs),
  home/phi4   BestRgnHome (the route choice to home),
  facts       building the fact tables alone (the Python side of a decision before clingo; with
              code older than explorer/knowledge/facts.py, the fact text),
  cold        NextBestRgn on a graph the process has never seen (a new seed each time, same size):
              the reasoner remembers parsed fact rows and atom texts across decisions
              (explorer/knowledge/facts.py), so the repeated decisions above are its steady state
              and this column is the first decision on new data,
and prints medians in milliseconds. The graphs come from explorer/knowledge/synthetic.py's
random_mine_graph (60 % explored, 10 % loops, a quarter of the unexplored regions hazardous; the
phi3 case moves the robot to a dead end); the wall time of the whole Reasoner call is measured,
from the SemanticGraph and RegionCosts to the Decision. The target is < 10 ms median for 200
regions. A reference pure-Python loop is timed before and after so that a loaded machine shows
(on a shared machine use --cpu: process CPU time is less disturbed by other processes than wall
time).

--before REV measures the explorer package of git revision REV (``git archive`` into a temporary
folder) and the working tree's, alternately in child processes, size by size and round by round,
and prints both medians and their ratio (before / now) per column.

    .venv/bin/python benchmarks/bench_reasoner.py [--repeats 15] [--sizes 50 200 500] [--cpu]
    .venv/bin/python benchmarks/bench_reasoner.py --before 6d29b26 --sizes 200 --rounds 3
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from git_tree import revision_tree  # benchmarks/git_tree.py (this script's folder)

from explorer.knowledge import Reasoner, RegionCosts, SemanticGraph, costs_to_facts, graph_to_facts
from explorer.knowledge.synthetic import move_robot_to_dead_end, random_mine_graph, straight_line_costs

CLOCK = time.perf_counter
COLUMNS = ("next/phi2", "next/phi3", "home/phi4", "facts", "cold")


def _median_ms(fn, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        start = CLOCK()
        fn()
        times.append(CLOCK() - start)
    return statistics.median(times) * 1e3


def _fact_tables(graph: SemanticGraph, costs: RegionCosts) -> None:
    """What a decision builds in Python before clingo runs (explorer/knowledge/facts.py)."""
    try:
        from explorer.knowledge.facts import cost_rows, edge_costs_cm, graph_rows
    except ImportError:  # --before a revision that still parsed the fact text
        graph_to_facts(graph) + costs_to_facts(graph, costs)
        return
    edges = graph.edges()
    graph_rows(graph, edges)
    cost_rows(graph, costs, edge_costs_cm(graph, costs, edges))


def _cold_ms(reasoner: Reasoner, n: int, repeats: int, first_seed: int) -> float:
    """Median of NextBestRgn on `repeats` graphs of `n` regions, each new to the process (seeds
    from `first_seed`; built before the clock starts)."""
    graphs = [random_mine_graph(n, seed=first_seed + i) for i in range(repeats)]
    times = []
    for graph, costs in graphs:
        start = CLOCK()
        reasoner.next_best_region(graph, costs)
        times.append(CLOCK() - start)
    return statistics.median(times) * 1e3


def _reference_ms() -> float:
    """A fixed pure-Python loop (about 40 ms on an idle 2020s laptop core), to tell a loaded machine."""

    def loop() -> None:
        total = 0
        for i in range(1_000_000):
            total += i

    return _median_ms(loop, 3)


def _measure(n: int, seeds: int, repeats: int, quiet: bool) -> list[float]:
    """Medians over the seeds of the COLUMNS for graphs of `n` regions, ms."""
    reasoner = Reasoner()
    rows = []
    for seed in range(seeds):
        graph, costs = random_mine_graph(n, seed=seed)
        phi2 = _median_ms(lambda g=graph, c=costs: reasoner.next_best_region(g, c), repeats)
        home = _median_ms(lambda g=graph, c=costs: reasoner.best_region_home(g, c), repeats)
        facts = _median_ms(lambda g=graph, c=costs: _fact_tables(g, c), repeats)
        dead = graph
        phi3 = float("nan")
        if move_robot_to_dead_end(dead):
            dcosts = straight_line_costs(dead)
            decision = reasoner.next_best_region(dead, dcosts)
            assert decision.formula in ("phi3", "none"), decision.formula
            phi3 = _median_ms(lambda g=dead, c=dcosts: reasoner.next_best_region(g, c), repeats)
        cold = _cold_ms(reasoner, n, repeats, first_seed=1000 * (n + 1) + repeats * seed)
        rows.append((phi2, phi3, home, facts, cold))
        if not quiet:
            print(f"{n:>8} {seed:>5} " + " ".join(f"{v:>10.2f}" for v in rows[-1]))
    return [statistics.median(r[i] for r in rows) for i in range(len(COLUMNS))]


def _header(label: str = "") -> str:
    return f"{'regions':>8} {label:>5} " + " ".join(f"{c:>10}" for c in COLUMNS) + "   (median ms)"


def _child(source: Path | None, n: int, args: argparse.Namespace) -> list[float]:
    """One child process measuring size `n` with the explorer package under `source` (None: the
    working tree's); returns its medians."""
    env = dict(os.environ)
    if source is not None:
        env["PYTHONPATH"] = str(source) + os.pathsep + env.get("PYTHONPATH", "")
    cmd = [sys.executable, __file__, "--json", "--sizes", str(n), "--seeds", str(args.seeds),
           "--repeats", str(args.repeats)] + (["--cpu"] if args.cpu else [])
    out = subprocess.run(cmd, env=env, check=True, capture_output=True, text=True, cwd=tempfile.gettempdir())
    result = json.loads(out.stdout.strip().splitlines()[-1])
    expected = Path(source or Path(__file__).resolve().parents[1]).resolve()
    if not Path(result["package"]).resolve().is_relative_to(expected):
        raise RuntimeError(f"the child measured {result['package']}, not the package under {expected}")
    return result[str(n)]


def _compare(args: argparse.Namespace) -> None:
    tmp = revision_tree(args.before, "bench_reasoner")
    print(f"before = {args.before}, now = working tree; {args.rounds} alternating rounds per size")
    print(_header())
    for n in args.sizes:
        runs: dict[str, list[list[float]]] = {"before": [], "now": []}
        for r in range(args.rounds):
            order = [("before", tmp), ("now", None)]
            for label, source in order if r % 2 == 0 else order[::-1]:
                runs[label].append(_child(source, n, args))
        med = {k: [statistics.median(v[i] for v in runs[k]) for i in range(len(COLUMNS))] for k in runs}
        for label in ("before", "now"):
            print(f"{n:>8} {label:>6}" + " ".join(f"{v:>10.2f}" for v in med[label]))
        ratio = [b / a if a > 0 else float("nan") for b, a in zip(med["before"], med["now"], strict=True)]
        print(f"{n:>8} {'ratio':>6}" + " ".join(f"{v:>9.2f}x" for v in ratio) + "   (before / now)")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=15)
    parser.add_argument("--sizes", type=int, nargs="+", default=[50, 200, 500])
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument("--cpu", action="store_true",
                        help="time with process CPU time instead of wall time (for a shared, loaded machine)")
    parser.add_argument("--before", metavar="REV", help="also measure git revision REV and print ratios")
    parser.add_argument("--rounds", type=int, default=3, help="with --before: alternating rounds per size")
    parser.add_argument("--json", action="store_true", help=argparse.SUPPRESS)  # for --before's children
    args = parser.parse_args()
    global CLOCK
    CLOCK = time.process_time if args.cpu else time.perf_counter
    print(f"clock: {'process CPU time' if args.cpu else 'wall time'}; reference loop {_reference_ms():.0f} ms")
    if args.before:
        _compare(args)
    else:
        if not args.json:
            print(_header("seed"))
        medians = {}
        for n in args.sizes:
            medians[n] = _measure(n, args.seeds, args.repeats, quiet=args.json)
            if not args.json:
                print(f"{n:>8} {'all':>5} " + " ".join(f"{v:>10.2f}" for v in medians[n]) + "   <- median")
        if args.json:
            import explorer.knowledge

            print(json.dumps({"package": explorer.knowledge.__file__, **{str(n): m for n, m in medians.items()}}))
            return
    print(f"reference loop after the run: {_reference_ms():.0f} ms")


if __name__ == "__main__":
    main()
