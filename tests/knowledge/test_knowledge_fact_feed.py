"""The reasoner's fast paths give the same answers as the plain ones: facts fed through FactFeed
equal the fact text, the shortest-path tree gives the cheapest routes, φ3 ties go to the smaller id."""

from __future__ import annotations

import math
from itertools import pairwise

import clingo
import networkx as nx
import pytest
from clingo import ast
from kgraphs import costs, make_graph

from explorer.knowledge import Reasoner, RegionCosts, costs_to_facts, graph_to_facts
from explorer.knowledge.facts import (
    FEEDER_RULES,
    FactFeed,
    cost_rows,
    edge_costs_cm,
    graph_rows,
    render_facts,
    symbol_text,
)
from explorer.knowledge.routes import cheapest_routes, route_tree
from explorer.knowledge.synthetic import random_mine_graph


def _atoms(ctl: clingo.Control) -> set[str]:
    return {str(a.symbol) for a in ctl.symbolic_atoms}


def _fed(rows) -> set[str]:
    ctl = clingo.Control(["--warn=none"])
    with ast.ProgramBuilder(ctl) as builder:
        ast.parse_string(FEEDER_RULES, builder.add)
    ctl.ground([("base", [])], context=FactFeed(rows))
    return _atoms(ctl)


def _parsed(text: str) -> set[str]:
    ctl = clingo.Control(["--warn=none"])
    ctl.add("base", [], text)
    ctl.ground([("base", [])])
    return _atoms(ctl)


@pytest.mark.parametrize("seed", [0, 1])
def test_fed_facts_equal_the_fact_text(seed):
    graph, region_costs = random_mine_graph(40, seed=seed)
    region_costs.battery_pct = 27.4
    region_costs.robot_to_region_m["rgn2"] = math.inf  # unreachable/1
    rows = {**graph_rows(graph), **cost_rows(graph, region_costs, edge_costs_cm(graph, region_costs)),
            "query/1": ["next"]}
    text = graph_to_facts(graph) + costs_to_facts(graph, region_costs) + "query(next)."
    assert render_facts(rows) == graph_to_facts(graph) + costs_to_facts(graph, region_costs) + "query(next).\n"
    fed = _fed(rows)
    assert fed == _parsed(text)
    assert {"unreachable(rgn2)", "battery_pct(27)", "home(rgn1)"} <= fed
    assert _fed(rows) == fed  # the second time from the remembered terms


def test_symbol_text_is_clingos_text():
    for text in ["rejected(rgn5,gas(flammable))", "chosen(rgn7,cost(1234))", 'avoid(rgn1,"a b")', "phi2"]:
        symbol = clingo.parse_term(text)
        assert symbol_text(symbol) == str(symbol) == text
        assert symbol_text(clingo.parse_term(text)) == text


@pytest.mark.parametrize("seed", range(4))
def test_route_tree_gives_the_cheapest_routes(seed):
    graph, region_costs = random_mine_graph(60, seed=seed, loop_fraction=0.3)
    allowed = {r.id for r in graph.regions.values() if r.explored}
    goals = sorted(set(graph.regions) - allowed)[:15] + ["rgn1"]
    edge_cm = edge_costs_cm(graph, region_costs)
    adjacency = {r: graph.neighbours(r) for r in graph.regions}
    start = graph.robot_region
    costs_cm, tree = route_tree(start, allowed, goals, adjacency.__getitem__,
                                lambda a, b: edge_cm[(a, b) if a < b else (b, a)])
    assert start not in tree
    nxg = nx.Graph()
    for (a, b), cm in edge_cm.items():
        nxg.add_edge(a, b, weight=cm)
    routes = cheapest_routes(start, allowed, goals, adjacency.__getitem__,
                             lambda a, b: edge_cm[(a, b) if a < b else (b, a)])
    assert set(routes) == set(costs_cm)
    for goal in goals:
        inner = nxg.subgraph(allowed | {start, goal})
        if not nx.has_path(inner, start, goal):
            assert goal not in costs_cm
            continue
        assert costs_cm[goal] == nx.shortest_path_length(inner, start, goal, weight="weight")
        cost, path = routes[goal]
        assert path[0] == start and path[-1] == goal and set(path[1:-1]) <= allowed
        assert cost == sum(nxg.edges[a, b]["weight"] for a, b in pairwise(path))
    on_routes = {r for _, path in routes.values() for r in path[1:]}
    assert set(tree) == on_routes  # the tree is cut down to the regions on some route


def test_phi3_tie_goes_to_the_smaller_region_id():
    # rgn2 is a dead end between rgn3 and rgn4, both explored, each leading to one candidate at equal cost.
    graph = make_graph([("rgn1", "rgn2"), ("rgn2", "rgn3"), ("rgn2", "rgn4"), ("rgn3", "rgn5"), ("rgn4", "rgn6")],
                       {"rgn1", "rgn2", "rgn3", "rgn4"}, "rgn2")
    equal = {("rgn1", "rgn2"): 3.0, ("rgn2", "rgn3"): 2.0, ("rgn2", "rgn4"): 2.0, ("rgn3", "rgn5"): 1.0,
             ("rgn4", "rgn6"): 1.0}
    decision = Reasoner().next_best_region(graph, costs(equal))
    assert decision.formula == "phi3" and decision.chosen == "rgn5"
    assert decision.route == ["rgn2", "rgn3", "rgn5"]
    assert "beaten(rgn6,cost(300))" in decision.explanation["rgn6"]
    assert ("bestNeigh", ("rgn3", "rgn2")) in decision.derived


def test_extra_facts_reach_operator_rules():
    graph = make_graph([("rgn1", "rgn2"), ("rgn1", "rgn3")], {"rgn1"}, "rgn1")
    reasoner = Reasoner(extra_rules=["avoid(rgn2, season) :- dusty_season."])
    edge = {("rgn1", "rgn2"): 1.0, ("rgn1", "rgn3"): 2.0}
    assert reasoner.next_best_region(graph, costs(edge)).chosen == "rgn2"
    decision = reasoner.next_best_region(graph, RegionCosts(edge_cost_m=edge, extra_facts=["dusty_season."]))
    assert decision.chosen == "rgn3"
    assert "rejected(rgn2,avoid(season))" in decision.explanation["rgn2"]
