"""The tour reasoner (strategy `tour`): clingo chooses the order in which to visit every candidate
region, not only the next one, and under a budget which of them to visit at all.

One decision is two grounding steps, as NextBestRgn's is: the base part (rules.lp with its phi1, the
operator rules, and tour.lp's base rules) decides the candidates (`tcand/1`); the mission then gives
the costs between them (its geometry, `TourCosts`), and the `tour` part chooses a path from the drone
through them to home with `#minimize` (and, under a budget, `#maximize` of their frontier's worth
within what the battery affords: orienteering). The search starts from a nearest-neighbour tour
(a domain heuristic) and runs for `TourParams.time_limit_s`; the best tour found by then is taken.

Why a path to home rather than a cycle: the drone must end at home, so the last leg counts, and a
tour that leaves the regions near home for last comes home on its way.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import clingo
import numpy as np
from clingo import ast

from explorer.common.clock import compute_time
from explorer.knowledge.costs import RegionCosts
from explorer.knowledge.decision import Decision, parse_rejections
from explorer.knowledge.facts import FactFeed, FactRows, cost_rows, edge_costs_cm, graph_rows, metres_to_cm, symbol_text
from explorer.knowledge.reasoner import RULES_PATH, Reasoner, read_atoms
from explorer.knowledge.semantic_graph import SemanticGraph
from explorer.log import get_logger

log = get_logger(__name__)

TOUR_RULES_PATH = RULES_PATH.with_name("tour.lp")
START, END = "rob", "tour_end"


@dataclass(frozen=True)
class TourParams:
    """time_limit_s: clingo's search for a better tour after the first (a nearest-neighbour one), wall
    seconds of one decision. On random mine graphs (benchmarks/bench_tour.py, the machine loaded) it
    found tours 5-8 % shorter than the nearest-neighbour one at 11-23 candidates, and none shorter at
    50 or more, where the greedy tour is taken. neighbours: the edges kept from each candidate,
    to its nearest few (every candidate keeps its way home, the drone its way to every candidate): a
    good tour rarely jumps past its nearest candidates, and fewer edges ground and search faster."""

    time_limit_s: float = 0.025
    neighbours: int = 6


@dataclass
class TourCosts:
    """The geometry of one tour, metres. `between(candidates)` gives the (k, k) costs between the
    candidates; `home_m` each candidate's way home; `robot_home_m` the drone's. The drone's way to each
    candidate is fMinDist (RegionCosts.robot_to_region_m). `afford_m`: what the battery affords beyond
    its reserve; when a tour of every candidate would not fit it, the tour becomes an orienteering one,
    the most frontier worth within it (None: no limit). `home_reserve_fraction`: the share of the last
    leg home that CheckPower keeps back on top (NavParams), counted against `afford_m` too, so that the
    tour keeps only what CheckPower will let the drone fly."""

    between: Callable[[list[str]], np.ndarray]
    home_m: Callable[[list[str]], np.ndarray]
    robot_home_m: float
    afford_m: float | None = None
    home_reserve_fraction: float = 0.0


class TourPlanner:
    """Plans tours with `reasoner`'s rules (rules.lp, the operator rules) and tour.lp."""

    def __init__(self, reasoner: Reasoner, params: TourParams | None = None) -> None:
        self.reasoner = reasoner
        self.params = params or TourParams()
        self._tour: list[ast.AST] = []
        ast.parse_string(TOUR_RULES_PATH.read_text(), self._tour.append)

    def plan(self, graph: SemanticGraph, costs: RegionCosts, tour: TourCosts) -> Decision:
        """The tour as a Decision: `chosen` is the first region of the tour (None: no candidate),
        `route` the robot's region then the tour's regions in order, `cost_m` the tour's cost."""
        if graph.robot_region is None:
            raise ValueError("the graph has no loc(rob, region): set_robot_location first")
        start = compute_time()
        ctl = clingo.Control(["--warn=none", "--opt-mode=opt", "--heuristic=Domain"])
        with ast.ProgramBuilder(ctl) as builder:
            for statement in (*self.reasoner.statements(), *self._tour):
                builder.add(statement)
        if costs.extra_facts:
            ctl.add("base", [], "\n".join(fact.strip() for fact in costs.extra_facts))
        edges = graph.edges()
        feed = FactFeed({**graph_rows(graph, edges), **cost_rows(graph, costs, edge_costs_cm(graph, costs, edges)),
                         "query/1": ["tour"]})
        ctl.ground([("base", [])], context=feed)
        candidates = sorted(str(a.symbol.arguments[0]) for a in ctl.symbolic_atoms.by_signature("tcand", 1))
        cost_matrix = self._matrix(candidates, costs, tour)
        feed.rows = self._rows(candidates, cost_matrix, costs, tour)
        ctl.ground([("tour", [])], context=feed)
        shown, found = self._search(ctl)
        atoms = read_atoms([symbol_text(s) for s in shown])
        order = _order(shown) if found else []
        if candidates and not order:  # no tour within the time limit: the nearest-neighbour one
            order = [candidates[i - 1] for i in _nearest_neighbour(cost_matrix)[1:-1]]
            log.warning("no tour found within %.0f ms; nearest-neighbour order taken", 1e3 * self.params.time_limit_s)
        return self._decision(graph, atoms, candidates, order, cost_matrix, compute_time() - start)

    # -- internals -----------------------------------------------------------------------------------

    @staticmethod
    def _matrix(candidates: list[str], costs: RegionCosts, tour: TourCosts) -> np.ndarray:
        """(k + 2, k + 2) costs, metres: node 0 the drone, 1..k the candidates, k + 1 home (the end)."""
        k = len(candidates)
        m = np.full((k + 2, k + 2), np.inf)
        if k:
            m[1:k + 1, 1:k + 1] = tour.between(candidates)
            m[0, 1:k + 1] = [costs.robot_to_region_m.get(c, np.inf) for c in candidates]
            m[1:k + 1, k + 1] = tour.home_m(candidates)
        m[0, k + 1] = tour.robot_home_m
        np.fill_diagonal(m, np.inf)
        return m

    def _rows(self, candidates: list[str], m: np.ndarray, costs: RegionCosts, tour: TourCosts) -> FactRows:
        names = [START, *candidates, END]
        k = len(candidates)
        tcost = []
        for i in range(k + 1):
            to_candidates = [j for j in np.argsort(m[i, 1:k + 1]) + 1 if np.isfinite(m[i, j])]
            keep = to_candidates if i == 0 else to_candidates[:self.params.neighbours]
            tcost += [f"{names[i]},{names[j]},{metres_to_cm(m[i, j])}" for j in keep]
            if np.isfinite(m[i, k + 1]):
                tcost.append(f"{names[i]},{END},{metres_to_cm(m[i, k + 1])}")
        path = _nearest_neighbour(m)
        legs = list(zip(path[:-1], path[1:], strict=True))
        rows: FactRows = {"tcost/3": tcost, "nn/2": [f"{names[a]},{names[b]}" for a, b in legs],
                          "tworth/2": [f"{c},{metres_to_cm(costs.frontier_worth_m.get(c, 0.0))}" for c in candidates]}
        share = tour.home_reserve_fraction
        nn_m = float(sum(m[a, b] for a, b in legs)) + share * float(m[legs[-1]])
        if tour.afford_m is not None and nn_m > tour.afford_m:  # not everything fits: orienteering
            rows["afford/1"] = [str(metres_to_cm(tour.afford_m))]
            if share > 0:
                rows["tkept/2"] = [f"{names[i]},{metres_to_cm(share * m[i, k + 1])}" for i in range(k + 1)
                                   if np.isfinite(m[i, k + 1])]
        return rows

    def _search(self, ctl: clingo.Control) -> tuple[list[clingo.Symbol], bool]:
        """The best model within the time limit: (its shown symbols, whether there was one)."""
        best: list[list[clingo.Symbol]] = []

        def on_model(model: clingo.Model) -> None:
            best[:] = [list(model.symbols(shown=True))]

        with ctl.solve(on_model=on_model, async_=True) as handle:
            if not handle.wait(self.params.time_limit_s):
                handle.cancel()
            handle.wait()
        return (best[0], True) if best else ([], False)

    @staticmethod
    def _decision(graph: SemanticGraph, atoms: dict, candidates: list[str], order: list[str], m: np.ndarray,
                  elapsed: float) -> Decision:
        explanation: dict[str, list[str]] = {r: [] for r in graph.regions}
        for region_id, text in atoms["explaining"]:
            explanation.setdefault(region_id, []).append(text)
        index = {c: i + 1 for i, c in enumerate(candidates)}
        legs = [0, *(index[c] for c in order), len(candidates) + 1]
        leg_m = [float(m[a, b]) for a, b in zip(legs[:-1], legs[1:], strict=True)]
        cost_m = float(sum(leg_m)) if order else None
        for position, region_id in enumerate(order, start=1):
            kind = "chosen" if position == 1 else "later"
            explanation[region_id].append(f"{kind}({region_id},tour_position({position}))")
        if order:
            explanation[order[0]].append(f"chosen({order[0]},tour_cost({metres_to_cm(cost_m or 0.0)}))")
        for region_id in candidates:
            if region_id not in order:
                explanation[region_id].append(f"dropped({region_id},budget)")
        explanation = {r: sorted(v) for r, v in explanation.items()}
        chosen = order[0] if order else None
        route = [str(graph.robot_region), *order] if order else []
        decision = Decision(formula="tour", chosen=chosen, route=route,
                            cost_m=cost_m, explanation=explanation, rejections=parse_rejections(explanation),
                            derived=sorted(atoms["derived"]), solve_time_s=elapsed)
        log.debug("tour of %d candidates: %s, %.1f m, %.1f ms", len(candidates), order, cost_m or 0.0, 1e3 * elapsed)
        return decision


def _order(shown: list[clingo.Symbol]) -> list[str]:
    """The visited candidates in tour order, from the model's next/2 atoms."""
    successor = {str(s.arguments[0]): str(s.arguments[1]) for s in shown if s.name == "next"}
    order: list[str] = []
    node = successor.get(START)
    while node is not None and node != END and len(order) <= len(successor):
        order.append(node)
        node = successor.get(node)
    return order


def _nearest_neighbour(m: np.ndarray) -> list[int]:
    """Node indices of a nearest-neighbour path from 0 through every candidate to the last node."""
    end = len(m) - 1
    left = set(range(1, end))
    path = [0]
    while left:
        here = path[-1]
        nxt = min(left, key=lambda j: (m[here, j], j))
        path.append(nxt)
        left.remove(nxt)
    return [*path, end]
