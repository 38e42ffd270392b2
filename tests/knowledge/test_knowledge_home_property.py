"""Property: the way home from φ4 is a connected chain of known regions ending at home, and no
cheaper chain exists (checked against networkx's Dijkstra on the same integer costs)."""

from __future__ import annotations

import networkx as nx
from hypothesis import given, settings
from hypothesis import strategies as st

from explorer.knowledge import Reasoner, metres_to_cm
from explorer.knowledge.synthetic import random_mine_graph

REASONER = Reasoner()


@settings(max_examples=40, deadline=None)
@given(n=st.integers(2, 40), seed=st.integers(0, 10_000), explored=st.floats(0.2, 1.0),
       loops=st.floats(0.0, 0.5), cost_seed=st.integers(0, 1000))
def test_way_home_is_a_cheapest_chain_of_known_regions(n, seed, explored, loops, cost_seed):
    graph, costs = random_mine_graph(n, seed=seed, explored_fraction=explored, loop_fraction=loops)
    for i, edge in enumerate(sorted(costs.edge_cost_m)):  # costs unrelated to geometry
        costs.edge_cost_m[edge] = ((i * 7919 + cost_seed * 104729) % 5000) / 100.0
    decision = REASONER.best_region_home(graph, costs)

    known = {r.id for r in graph.regions.values() if r.explored} | {graph.robot_region, graph.home_region}
    g = nx.Graph()
    g.add_nodes_from(known)
    for a, b in graph.edges():
        if a in known and b in known:
            g.add_edge(a, b, weight=metres_to_cm(costs.edge_cost(graph, a, b)))
    home, start = graph.home_region, graph.robot_region
    if not nx.has_path(g, start, home):
        assert decision.chosen is None and decision.route == []
        return
    assert decision.formula == "phi4" and decision.chosen == home
    route = decision.route
    assert route[0] == start and route[-1] == home
    assert all(r in known for r in route) and len(set(route)) == len(route)
    assert all(frozenset(pair) in graph.connections for pair in zip(route, route[1:], strict=False))
    route_cm = sum(g[a][b]["weight"] for a, b in zip(route, route[1:], strict=False))
    assert route_cm == nx.dijkstra_path_length(g, start, home)
    assert round(decision.cost_m * 100) == route_cm
