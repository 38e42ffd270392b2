"""φ1-φ4 on hand-made graphs with known answers (NextBestRgn / BestRgnHome of Algorithm 3)."""

from __future__ import annotations

import pytest
from kgraphs import costs, make_graph

from explorer.knowledge import Reasoner


@pytest.fixture(scope="module")
def reasoner() -> Reasoner:
    return Reasoner()


def figure9():
    """Paper, Figure 9: robot in Rgn6 after exploring Rgn1 and Rgn3; Rgn5 (flammable) is nearest."""
    edges = [("rgn1", "rgn2"), ("rgn1", "rgn3"), ("rgn3", "rgn4"), ("rgn3", "rgn6"), ("rgn6", "rgn5"),
             ("rgn6", "rgn7"), ("rgn7", "rgn8")]
    graph = make_graph(edges, explored={"rgn1", "rgn3", "rgn6"}, robot="rgn6",
                       hazards={"rgn5": ("clear", "flammable"), "rgn8": ("unknown", "unknown")})
    return graph, costs(dist_m={"rgn5": 4.0, "rgn7": 9.5})


def test_figure9_rgn5_nearest_but_infeasible_rgn7_chosen(reasoner):
    graph, c = figure9()
    d = reasoner.next_best_region(graph, c)
    assert (d.formula, d.chosen, d.route) == ("phi2", "rgn7", ["rgn6", "rgn7"])
    assert d.cost_m == pytest.approx(9.5)
    assert "rejected(rgn5,gas(flammable))" in d.explanation["rgn5"]
    assert d.explanation["rgn7"] == ["chosen(rgn7,cost(950))"]
    assert "rejected(rgn3,explored)" in d.explanation["rgn3"]
    assert ("best", ("rgn7", "rgn6")) in d.derived
    assert ("succ", ("rgn7", "rgn6")) in d.derived and ("succ", ("rgn5", "rgn6")) not in d.derived
    assert "flammable" in d.sentences["rgn5"] and "chosen" in d.sentences["rgn7"]


def test_phi2_picks_the_nearest_neighbour_and_explains_the_others(reasoner):
    graph = make_graph([("rgn1", "rgn2"), ("rgn1", "rgn3"), ("rgn1", "rgn4")], {"rgn1"}, "rgn1")
    d = reasoner.next_best_region(graph, costs(dist_m={"rgn2": 12.0, "rgn3": 5.0, "rgn4": 20.0}))
    assert (d.formula, d.chosen) == ("phi2", "rgn3")
    assert d.explanation["rgn2"] == ["beaten(rgn2,cost(1200))"]
    assert d.explanation["rgn4"] == ["beaten(rgn4,cost(2000))"]


def test_phi2_weighs_a_neighbours_distance_against_what_its_frontier_is_worth(reasoner):
    """Two neighbours 0.6 m apart: without worth facts the nearer wins (the paper's phi2); the farther
    one opening onto a chamber wins when the frontiers are weighed; far enough, distance wins again."""
    graph = make_graph([("rgn1", "rgn2"), ("rgn1", "rgn3")], {"rgn1"}, "rgn1")
    c = costs(dist_m={"rgn2": 2.5, "rgn3": 3.1})
    assert reasoner.next_best_region(graph, c).chosen == "rgn2"
    c.frontier_worth_m = {"rgn2": 47.0, "rgn3": 79.6}
    d = reasoner.next_best_region(graph, c)
    assert (d.formula, d.chosen, d.cost_m) == ("phi2", "rgn3", pytest.approx(3.1))
    assert set(d.explanation["rgn3"]) == {"chosen(rgn3,cost(310))", "chosen(rgn3,worth(7960))"}
    assert set(d.explanation["rgn2"]) == {"beaten(rgn2,cost(250))", "beaten(rgn2,worth(4700))"}
    assert "frontier counts as 79.60 m" in d.sentences["rgn3"]
    c.robot_to_region_m = {"rgn2": 2.5, "rgn3": 40.0}
    assert reasoner.next_best_region(graph, c).chosen == "rgn2"


def test_phi2_without_robot_distances_uses_edge_costs(reasoner):
    graph = make_graph([("rgn1", "rgn2"), ("rgn1", "rgn3")], {"rgn1"}, "rgn1")
    d = reasoner.next_best_region(graph, costs(edge_m={("rgn1", "rgn2"): 3.0, ("rgn3", "rgn1"): 8.0}))
    assert (d.formula, d.chosen, d.cost_m) == ("phi2", "rgn2", pytest.approx(3.0))


def test_phi2_prefers_neighbours_and_defers_farther_candidates(reasoner):
    graph = make_graph([("rgn1", "rgn2"), ("rgn2", "rgn3"), ("rgn1", "rgn4")], {"rgn1", "rgn2"}, "rgn2")
    d = reasoner.next_best_region(graph, costs(dist_m={"rgn3": 30.0, "rgn4": 2.0}))
    assert d.chosen == "rgn3"
    assert d.explanation["rgn4"] == ["deferred(rgn4,not_neighbour(rgn2))"]


def test_dead_end_only_phi3_holds(reasoner):
    """Robot at the end of an explored tunnel rgn1-rgn2-rgn3; the only candidate hangs off rgn1."""
    graph = make_graph([("rgn1", "rgn2"), ("rgn2", "rgn3"), ("rgn1", "rgn4"), ("rgn2", "rgn5")],
                       {"rgn1", "rgn2", "rgn3"}, "rgn3", hazards={"rgn5": ("smoke", "notFlammable")})
    c = costs(edge_m={("rgn1", "rgn2"): 10.0, ("rgn2", "rgn3"): 7.0, ("rgn1", "rgn4"): 4.0, ("rgn2", "rgn5"): 1.0})
    d = reasoner.next_best_region(graph, c)
    assert (d.formula, d.chosen, d.route) == ("phi3", "rgn4", ["rgn3", "rgn2", "rgn1", "rgn4"])
    assert d.cost_m == pytest.approx(21.0)
    assert d.explanation["rgn4"] == ["chosen(rgn4,cost(2100))"]
    assert "rejected(rgn5,vision(smoke))" in d.explanation["rgn5"]
    assert {args for name, args in d.derived if name == "bestNeigh"} == {
        ("rgn1", "rgn3"), ("rgn2", "rgn3"), ("rgn3", "rgn3"), ("rgn4", "rgn3")}


def test_loop_route_takes_the_cheaper_side(reasoner):
    """An explored loop rgn1-rgn2-rgn3-rgn4-rgn1; the candidate rgn5 is off rgn3."""
    edges = [("rgn1", "rgn2"), ("rgn2", "rgn3"), ("rgn3", "rgn4"), ("rgn4", "rgn1"), ("rgn3", "rgn5"),
             ("rgn2", "rgn6")]
    graph = make_graph(edges, {"rgn1", "rgn2", "rgn3", "rgn4"}, "rgn1", hazards={"rgn6": ("dust", "notFlammable")})
    c = costs(edge_m={("rgn1", "rgn2"): 10.0, ("rgn2", "rgn3"): 10.0, ("rgn3", "rgn4"): 3.0,
                      ("rgn4", "rgn1"): 3.0, ("rgn3", "rgn5"): 2.0, ("rgn2", "rgn6"): 1.0})
    d = reasoner.next_best_region(graph, c)
    assert (d.formula, d.route, d.cost_m) == ("phi3", ["rgn1", "rgn4", "rgn3", "rgn5"], pytest.approx(8.0))
    c.edge_cost_m[("rgn3", "rgn4")] = 30.0
    d = reasoner.next_best_region(graph, c)
    assert d.route == ["rgn1", "rgn2", "rgn3", "rgn5"]


def test_routes_pass_a_region_the_drone_flew_through_without_exploring_it(reasoner):
    """rgn2 was left unexplored (a hazard sensed at its far end), but the drone came through it: the
    way home may pass it (phi4), and so may the way to a candidate behind it (phi3: the paper's
    "visited" regions). Without flown/1 there is neither."""
    graph = make_graph([("rgn1", "rgn2"), ("rgn2", "rgn3"), ("rgn1", "rgn4")], {"rgn1", "rgn3"}, "rgn3")
    c = costs(edge_m={("rgn1", "rgn2"): 10.0, ("rgn2", "rgn3"): 5.0, ("rgn1", "rgn4"): 2.0})
    c.extra_facts = ["avoid(rgn2, hazard_sensed)."]  # as the mission says of a region it left so
    assert reasoner.best_region_home(graph, c).chosen is None  # no chain of explored regions home
    nothing = reasoner.next_best_region(graph, c)
    assert nothing.chosen is None and "beaten(rgn4,no_known_route)" in nothing.explanation["rgn4"]
    c.flown_regions = ["rgn2", "rgn3"]
    home = reasoner.best_region_home(graph, c)
    assert (home.chosen, home.route, home.cost_m) == ("rgn1", ["rgn3", "rgn2", "rgn1"], pytest.approx(15.0))
    ahead = reasoner.next_best_region(graph, c)
    assert (ahead.formula, ahead.chosen, ahead.route) == ("phi3", "rgn4", ["rgn3", "rgn2", "rgn1", "rgn4"])
    assert ahead.cost_m == pytest.approx(17.0)


def test_phi3_competitors_are_explained(reasoner):
    graph = make_graph([("rgn1", "rgn2"), ("rgn2", "rgn3"), ("rgn1", "rgn4"), ("rgn3", "rgn5")],
                       {"rgn1", "rgn2", "rgn3"}, "rgn2")
    c = costs(edge_m={("rgn1", "rgn2"): 5.0, ("rgn2", "rgn3"): 6.0, ("rgn1", "rgn4"): 5.0, ("rgn3", "rgn5"): 1.0})
    d = reasoner.next_best_region(graph, c)
    assert (d.chosen, d.cost_m) == ("rgn5", pytest.approx(7.0))
    assert d.explanation["rgn4"] == ["beaten(rgn4,cost(1000))"]


def test_nothing_left_next_is_empty_and_home_is_the_way_back(reasoner):
    edges = [("rgn1", "rgn2"), ("rgn2", "rgn3"), ("rgn3", "rgn4"), ("rgn2", "rgn5")]
    graph = make_graph(edges, {"rgn1", "rgn2", "rgn3"}, "rgn3",
                       hazards={"rgn4": ("clear", "flammable")}, widths_m={"rgn5": 0.45})
    c = costs(edge_m={("rgn1", "rgn2"): 10.0, ("rgn2", "rgn3"): 5.0})
    d = reasoner.next_best_region(graph, c)
    assert (d.formula, d.chosen, d.route, d.cost_m) == ("none", None, [], None)
    assert d.explanation["rgn5"] == ["rejected(rgn5,too_narrow(45,60))"]
    home = reasoner.best_region_home(graph, c)
    assert (home.formula, home.chosen, home.route) == ("phi4", "rgn1", ["rgn3", "rgn2", "rgn1"])
    assert home.cost_m == pytest.approx(15.0)
    assert {args for name, args in home.derived if name == "bestHome"} == {
        ("rgn1", "rgn3"), ("rgn2", "rgn3"), ("rgn3", "rgn3")}


def test_phi4_at_home_and_without_a_way_home(reasoner):
    graph = make_graph([("rgn1", "rgn2")], {"rgn1"}, "rgn1")
    d = reasoner.best_region_home(graph, costs())
    assert (d.chosen, d.route, d.cost_m) == ("rgn1", ["rgn1"], 0.0)
    cut_off = make_graph([("rgn1", "rgn2"), ("rgn2", "rgn3")], {"rgn1", "rgn3"}, "rgn3")
    d = reasoner.best_region_home(cut_off, costs())
    assert (d.formula, d.chosen, d.route) == ("phi4", None, [])
    assert "no_way_home(rgn1)" in d.explanation["rgn1"]


def test_every_rejection_reason(reasoner):
    edges = [("rgn1", n) for n in ("rgn2", "rgn3", "rgn4", "rgn5", "rgn6", "rgn7", "rgn8")] + [("rgn9", "rgn10")]
    graph = make_graph(edges, {"rgn1", "rgn2"}, "rgn1",
                       hazards={"rgn3": ("dust", "notFlammable"), "rgn4": ("unknown", "notFlammable"),
                                "rgn5": ("clear", "flammable"), "rgn6": ("clear", "unknown")},
                       widths_m={"rgn7": 0.45})
    d = reasoner.next_best_region(graph, costs(dist_m={"rgn8": float("inf")}))
    expected = {"rgn2": "rejected(rgn2,explored)", "rgn3": "rejected(rgn3,vision(dust))",
                "rgn4": "rejected(rgn4,vision(unknown))", "rgn5": "rejected(rgn5,gas(flammable))",
                "rgn6": "rejected(rgn6,gas(unknown))", "rgn7": "rejected(rgn7,too_narrow(45,60))",
                "rgn8": "rejected(rgn8,unreachable)", "rgn9": "rejected(rgn9,not_connected)"}
    for region_id, reason in expected.items():
        assert reason in d.explanation[region_id], (region_id, d.explanation[region_id])
        assert d.sentences[region_id].startswith(f"{region_id}: not a candidate")
    assert d.formula == "none"


def test_a_region_is_unknown_until_a_sensor_reports_it(reasoner):
    graph = make_graph([("rgn1", "rgn2")], {"rgn1"}, "rgn1", hazards={"rgn2": ("unknown", "unknown")})
    assert reasoner.next_best_region(graph, costs()).formula == "none"
    graph.set_vision("rgn2", "clear")
    graph.set_gas("rgn2", "notFlammable")
    assert reasoner.next_best_region(graph, costs()).chosen == "rgn2"


def test_decision_to_dict_is_json_ready(reasoner):
    import json

    graph, c = figure9()
    data = reasoner.next_best_region(graph, c).to_dict()
    assert json.loads(json.dumps(data))["regions"]["rgn5"]["reasons"] == ["rejected(rgn5,gas(flammable))"]


def test_a_region_beyond_the_battery_is_rejected_and_said_so(reasoner):
    """The mission adds avoid(R, beyond_battery(Need, Have)) for a region it surely cannot fly to and
    back from (explorer.mission.costs.beyond_battery): phi2 passes over it, the explanation
    gives both lengths, and the way home is not affected."""
    graph, c = figure9()
    c.extra_facts = ["avoid(rgn7, beyond_battery(6000, 4300))."]
    d = reasoner.next_best_region(graph, c)
    assert d.formula == "phi3" and d.chosen != "rgn7"  # not phi2's rgn7 any more: phi3 looks further
    assert "rejected(rgn7,avoid(beyond_battery(6000,4300)))" in d.explanation["rgn7"]
    rejection, = d.rejections["rgn7"]
    assert rejection.reason == "avoid" and rejection.value == "beyond_battery"
    assert rejection.numbers == (6000, 4300) and not rejection.infeasible and not rejection.unknown_reading
    sentence = d.sentences["rgn7"]
    assert "out of the battery's reach" in sentence and "60.00 m" in sentence and "43.00 m" in sentence
    assert reasoner.best_region_home(graph, c).chosen == "rgn1"
