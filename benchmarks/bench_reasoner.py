"""Reasoner speed: median time of one decision on random mine-like graphs of 50, 200 and 500 regions.

For each size it measures, side by side on the same graphs (several seeds):
  next/phi2   NextBestRgn when a neighbour of the robot's region is a candidate (the usual case),
  next/phi3   NextBestRgn from a dead end (every neighbour explored: the route choice runs),
  home/phi4   BestRgnHome (the route choice to home),
  facts       building the fact tables alone (the Python side of a decision before clingo),
  cold        NextBestRgn on a graph the process has never seen (a new seed each time, same size):
              the reasoner remembers parsed fact rows and atom texts across decisions
              (explorer/knowledge/facts.py), so the repeated decisions above are its steady state
              and this column is the first decision on new data,
and prints medians in milliseconds. The graphs come from explorer/knowledge/synthetic.py's
random_mine_graph (60 % explored, 10 % loops, a quarter of the unexplored regions hazardous; the
phi3 case moves the robot to a dead end); the wall time of the whole Reasoner call is measured,
from the SemanticGraph and RegionCosts to the Decision. The target is < 10 ms median for 200
regions. A reference
pure-Python loop is timed before and after so that a loaded machine shows (on a shared machine use
--cpu: process CPU time is less disturbed by other processes than wall time).

    .venv/bin/python benchmarks/bench_reasoner.py [--repeats 15] [--sizes 50 200 500] [--cpu]
"""

from __future__ import annotations

import argparse
import statistics
import time

from explorer.knowledge import Reasoner, RegionCosts, SemanticGraph
from explorer.knowledge.facts import cost_rows, edge_costs_cm, graph_rows
from explorer.knowledge.synthetic import move_robot_to_dead_end, random_mine_graph, straight_line_costs

CLOCK = time.perf_counter


def _median_ms(fn, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        start = CLOCK()
        fn()
        times.append(CLOCK() - start)
    return statistics.median(times) * 1e3


def _fact_tables(graph: SemanticGraph, costs: RegionCosts) -> None:
    """What a decision builds in Python before clingo runs (explorer/knowledge/facts.py)."""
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


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=15)
    parser.add_argument("--sizes", type=int, nargs="+", default=[50, 200, 500])
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument("--cpu", action="store_true",
                        help="time with process CPU time instead of wall time (for a shared, loaded machine)")
    args = parser.parse_args()
    global CLOCK
    CLOCK = time.process_time if args.cpu else time.perf_counter
    print(f"clock: {'process CPU time' if args.cpu else 'wall time'}; reference loop {_reference_ms():.0f} ms")
    reasoner = Reasoner()
    print(f"{'regions':>8} {'seed':>5} {'next/phi2':>10} {'next/phi3':>10} {'home/phi4':>10} {'facts':>8}"
          f" {'cold':>8}   (median ms)")
    for n in args.sizes:
        rows = []
        for seed in range(args.seeds):
            graph, costs = random_mine_graph(n, seed=seed)
            phi2 = _median_ms(lambda g=graph, c=costs: reasoner.next_best_region(g, c), args.repeats)
            home = _median_ms(lambda g=graph, c=costs: reasoner.best_region_home(g, c), args.repeats)
            facts = _median_ms(lambda g=graph, c=costs: _fact_tables(g, c), args.repeats)
            dead = graph
            phi3 = float("nan")
            if move_robot_to_dead_end(dead):
                dcosts = straight_line_costs(dead)
                decision = reasoner.next_best_region(dead, dcosts)
                assert decision.formula in ("phi3", "none"), decision.formula
                phi3 = _median_ms(lambda g=dead, c=dcosts: reasoner.next_best_region(g, c), args.repeats)
            cold = _cold_ms(reasoner, n, args.repeats, first_seed=1000 * (n + 1) + args.repeats * seed)
            rows.append((phi2, phi3, home, facts, cold))
            print(f"{n:>8} {seed:>5} {phi2:>10.2f} {phi3:>10.2f} {home:>10.2f} {facts:>8.2f} {cold:>8.2f}")
        med = [statistics.median(r[i] for r in rows) for i in range(5)]
        print(f"{n:>8} {'all':>5} {med[0]:>10.2f} {med[1]:>10.2f} {med[2]:>10.2f} {med[3]:>8.2f} {med[4]:>8.2f}"
              "   <- median")
    print(f"reference loop after the run: {_reference_ms():.0f} ms")


if __name__ == "__main__":
    main()
