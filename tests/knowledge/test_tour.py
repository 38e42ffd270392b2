"""The tour reasoner: clingo orders every candidate region (phi1 still decides which are candidates),
ends the tour at home, drops what the battery cannot take in, and explains each place."""

from __future__ import annotations

import numpy as np
from kgraphs import make_graph

from explorer.knowledge import Reasoner, RegionCosts, TourCosts, TourPlanner


def _line(n: int):
    """rgn1 (home, explored) - rgn2 - ... - rgnN along a line, 10 m apart; the drone at home."""
    names = [f"rgn{i}" for i in range(1, n + 1)]
    graph = make_graph([(a, b) for a, b in zip(names[:-1], names[1:], strict=True)], explored={"rgn1"},
                       robot="rgn1")
    position = {name: 10.0 * i for i, name in enumerate(names)}
    costs = RegionCosts(robot_to_region_m={r: position[r] for r in names[1:]},
                        frontier_worth_m={r: 5.0 for r in names[1:]})

    def between(cands):
        p = np.array([position[c] for c in cands])
        return np.abs(p[:, None] - p[None, :])

    return graph, costs, between, (lambda cands: np.array([position[c] for c in cands]))


def test_the_tour_visits_every_candidate_in_order_and_says_so():
    graph, costs, between, home_m = _line(5)
    decision = TourPlanner(Reasoner()).plan(graph, costs, TourCosts(between, home_m, robot_home_m=0.0))
    assert decision.formula == "tour" and decision.chosen == "rgn2"
    assert decision.route == ["rgn1", "rgn2", "rgn3", "rgn4", "rgn5"]
    assert decision.cost_m == 80.0  # out 40 m along the line and home again
    assert "chosen(rgn2,tour_position(1))" in decision.explanation["rgn2"]
    assert "later(rgn4,tour_position(3))" in decision.explanation["rgn4"]
    assert "place 3 of the tour" in decision.sentences["rgn4"]
    assert "about 80.00 m" in decision.sentences["rgn2"]


def test_phi1_still_decides_the_candidates():
    graph, costs, between, home_m = _line(4)
    graph = make_graph(graph.edges(), explored={"rgn1"}, robot="rgn1", hazards={"rgn3": ("clear", "flammable")})
    decision = TourPlanner(Reasoner()).plan(graph, costs, TourCosts(between, home_m, robot_home_m=0.0))
    assert "rgn3" not in decision.route
    assert [r.reason for r in decision.rejections["rgn3"]] == ["gas"]


def test_under_a_budget_the_tour_keeps_what_it_can_afford_and_drops_the_rest():
    graph, costs, between, home_m = _line(5)
    costs.frontier_worth_m["rgn3"] = 50.0  # worth the most
    decision = TourPlanner(Reasoner()).plan(graph, costs, TourCosts(between, home_m, 0.0, afford_m=45.0))
    assert decision.route[-1] == "rgn3" or "rgn3" in decision.route  # 20 m out, 20 back: fits 45 m
    assert "rgn5" not in decision.route and "dropped(rgn5,budget)" in decision.explanation["rgn5"]
    assert decision.cost_m is not None and decision.cost_m <= 45.0


def test_no_candidate_no_tour():
    graph, costs, between, home_m = _line(1)
    decision = TourPlanner(Reasoner()).plan(graph, costs, TourCosts(between, home_m, robot_home_m=0.0))
    assert decision.chosen is None and decision.route == []


def test_under_a_budget_the_tour_affords_the_share_of_the_way_home_kept_back():
    # rgn3 is 20 m out: 40 m there and home fits 41 m, but not with a quarter of the last leg home kept
    # (rgn3 last: 5 m more; rgn3 then rgn2: 2.5 m more)
    graph, costs, between, home_m = _line(5)
    costs.frontier_worth_m["rgn3"] = 50.0
    plain = TourPlanner(Reasoner()).plan(graph, costs, TourCosts(between, home_m, 0.0, afford_m=41.0))
    kept = TourPlanner(Reasoner()).plan(graph, costs, TourCosts(between, home_m, 0.0, afford_m=41.0,
                                                                home_reserve_fraction=0.25))
    assert "rgn3" in plain.route and "rgn3" not in kept.route
    assert kept.route[1:] == ["rgn2"]  # 10 out, 10 home and 2.5 kept: 22.5 m
