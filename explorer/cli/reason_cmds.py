"""`explorer reason GRAPH.json|GRAPH.graphml [--rules FILE] [--home] [--battery PCT] [--json]`:
run the reasoner on a saved semantic graph and print the decision with one sentence per region.

Costs: a saved graph carries no path costs, so edge and robot-to-region costs are the straight-line
distances between region centroids (a lower bound of the mission's costs through free space).
`--demo N` reasons on a random mine-like graph of N regions instead of a file.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from explorer.cli.args import dumps, int_in, number_in
from explorer.errors import UserError
from explorer.knowledge import Reasoner, RuleError, SemanticGraph, graph_from_json, read_graphml
from explorer.knowledge.synthetic import random_mine_graph, straight_line_costs


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser("reason", help="run NextBestRgn / BestRgnHome on a saved semantic graph")
    p.add_argument("graph", nargs="?", help="semantic graph file (.json from to_json, or .graphml)")
    p.add_argument("--rules", action="append", default=[], help="operator rule file (.lp); repeatable")
    p.add_argument("--home", action="store_true", help="BestRgnHome (φ4) instead of NextBestRgn")
    p.add_argument("--battery", type=number_in(0, 100), default=None, help="battery_pct fact for operator rules")
    p.add_argument("--json", action="store_true", help="print the decision as JSON")
    p.add_argument("--demo", type=int_in(1, 5000), default=None, metavar="N", help="use a random graph of N regions")
    p.set_defaults(handler=run_reason)


def _load_graph(path_text: str) -> SemanticGraph:
    path = Path(path_text)
    if not path.is_file():
        raise UserError(f"{path}: no such graph file")
    try:
        if path.suffix.lower() == ".graphml":
            return read_graphml(path)
        return graph_from_json(json.loads(path.read_text()))
    except (ValueError, KeyError, TypeError) as exc:
        raise UserError(f"{path}: not a semantic graph ({exc})") from None


def run_reason(args: argparse.Namespace) -> int:
    if args.demo is not None:
        graph, costs = random_mine_graph(max(1, args.demo), seed=0)
    elif args.graph:
        graph = _load_graph(args.graph)
        costs = straight_line_costs(graph)
    else:
        raise UserError("reason: give a GRAPH file or --demo N")
    if graph.robot_region is None:
        raise UserError("the graph has no robot location (loc(rob, region))")
    costs.battery_pct = args.battery
    reasoner = Reasoner()
    for rule_file in args.rules:
        if not Path(rule_file).is_file():
            raise UserError(f"{rule_file}: no such rule file")
        try:
            reasoner.add_rules(Path(rule_file))
        except RuleError as exc:
            raise UserError(str(exc)) from None
    decision = reasoner.best_region_home(graph, costs) if args.home else reasoner.next_best_region(graph, costs)
    if args.json:
        print(dumps(decision.to_dict(), indent=2))
        return 0
    cost = "" if decision.cost_m is None else f", cost {decision.cost_m:.2f} m"
    print(f"{decision.formula}: {decision.chosen or 'no region'}"
          f"{' via ' + ' -> '.join(decision.route) if decision.route else ''}{cost}"
          f"  ({decision.solve_time_s * 1e3:.1f} ms)")
    for region_id in sorted(decision.sentences, key=lambda r: (len(r), r)):
        print("  " + decision.sentences[region_id])
    return 0
