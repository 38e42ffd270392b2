"""The tour reasoner's speed and quality: one `tour` decision on random mine-like graphs with about 10,
25, 50 and 100 candidate regions, against the 50 ms target at 50 candidates.

Each graph comes from explorer/knowledge/synthetic.py's random_mine_graph (a quarter of the unexplored
regions hazardous, so phi1 removes some); the costs between regions, to the drone and home are
straight lines between centroids (the mission passes grid path lengths; the reasoner's work is the
same). For each size it prints, over several graphs (seeds) and repeats, the median wall time and
CPU time of the whole TourPlanner.plan call (grounding both parts, the search within its time limit,
the explanation), the number of candidates, and the tour's cost over the nearest-neighbour tour's
(below 1: the search found a shorter tour than the greedy start).

    .venv/bin/python benchmarks/bench_tour.py [--candidates 10 25 50 100] [--seeds 5] [--repeats 5] [--json F]
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import time

import numpy as np

from explorer.knowledge import Reasoner, TourCosts, TourPlanner
from explorer.knowledge.synthetic import random_mine_graph


def _problem(candidates: int, seed: int):
    """A graph whose unexplored regions number about `candidates` / 0.7 (phi1 rejects some), with the
    drone in an explored region and straight-line costs."""
    n = int(round(candidates / 0.7 / 0.5))
    graph, costs = random_mine_graph(n, seed=seed, explored_fraction=0.5)
    here = np.asarray(graph.regions[graph.robot_region].centroid)
    home = np.asarray(graph.regions["rgn1"].centroid)
    centroid = {r: np.asarray(node.centroid) for r, node in graph.regions.items()}
    costs.robot_to_region_m = {r: float(np.linalg.norm(c - here)) for r, c in centroid.items()}
    costs.frontier_worth_m = {r: 10.0 for r in centroid}

    def between(cands: list[str]) -> np.ndarray:
        p = np.stack([centroid[c] for c in cands])
        return np.linalg.norm(p[:, None] - p[None, :], axis=2)

    def home_m(cands: list[str]) -> np.ndarray:
        return np.linalg.norm(np.stack([centroid[c] for c in cands]) - home, axis=1)

    return graph, costs, TourCosts(between, home_m, robot_home_m=float(np.linalg.norm(here - home)))


def _nearest_neighbour_m(decision, planner_costs: TourCosts, costs, candidates: list[str]) -> float:
    """The greedy tour's cost over the decision's candidates: from the drone to the nearest unvisited,
    and so on, then home."""
    left, here_cost, total = set(candidates), dict(costs.robot_to_region_m), 0.0
    at: str | None = None
    while left:
        if at is None:
            nxt = min(left, key=lambda c: here_cost[c])
            total += here_cost[nxt]
        else:
            order = sorted(left)
            row = planner_costs.between([at, *order])[0, 1:]
            nxt = order[int(np.argmin(row))]
            total += float(np.min(row))
        left.discard(nxt)
        at = nxt
    return total + (float(planner_costs.home_m([at])[0]) if at else planner_costs.robot_home_m)


def measure(candidates: int, seeds: int, repeats: int) -> dict:
    planner = TourPlanner(Reasoner())
    wall, cpu, counts, ratios = [], [], [], []
    for seed in range(seeds):
        graph, costs, tour = _problem(candidates, seed)
        for _ in range(repeats):
            w0, c0 = time.perf_counter(), time.process_time()
            decision = planner.plan(graph, costs, tour)
            wall.append(time.perf_counter() - w0)
            cpu.append(time.process_time() - c0)
        order = decision.route[1:]
        counts.append(len(order))
        if order and decision.cost_m is not None:
            ratios.append(decision.cost_m / _nearest_neighbour_m(decision, tour, costs, order))
    return {"target_candidates": candidates, "candidates_median": statistics.median(counts),
            "wall_ms_median": 1e3 * statistics.median(wall), "cpu_ms_median": 1e3 * statistics.median(cpu),
            "wall_ms_max": 1e3 * max(wall),
            "tour_over_greedy_median": statistics.median(ratios) if ratios else math.nan,
            "time_limit_ms": 1e3 * planner.params.time_limit_s}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--candidates", type=int, nargs="+", default=[10, 25, 50, 100])
    parser.add_argument("--seeds", type=int, default=5)
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--json", help="also write the rows as JSON to this file")
    args = parser.parse_args()
    rows = [measure(n, args.seeds, args.repeats) for n in args.candidates]
    print("| candidates (median) | wall ms, median (max) | CPU ms, median | tour / nearest-neighbour | search limit |")
    print("|---|---|---|---|---|")
    for r in rows:
        print(f"| {r['candidates_median']:.0f} | {r['wall_ms_median']:.1f} ({r['wall_ms_max']:.1f}) | "
              f"{r['cpu_ms_median']:.1f} | {r['tour_over_greedy_median']:.3f} | {r['time_limit_ms']:.0f} ms |")
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(rows, fh, indent=2)


if __name__ == "__main__":
    main()
