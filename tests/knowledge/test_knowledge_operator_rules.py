"""Operator rules: the example file changes a decision; a bad rule is refused with its line."""

from __future__ import annotations

import pytest
from kgraphs import costs, make_graph

from explorer.knowledge import EXAMPLES_DIR, Reasoner, RuleError

EXAMPLE = EXAMPLES_DIR / "avoid_dust_low_battery.lp"


def dusty_fork():
    """rgn2 is nearest but opens onto a dusty (explored) region rgn4; rgn3 is farther."""
    graph = make_graph([("rgn1", "rgn2"), ("rgn1", "rgn3"), ("rgn2", "rgn4")], {"rgn1", "rgn4"}, "rgn1",
                       hazards={"rgn4": ("dust", "notFlammable")})
    return graph


def test_example_rule_avoids_dust_only_when_the_battery_is_low():
    reasoner = Reasoner()
    reasoner.add_rules(EXAMPLE)
    graph = dusty_fork()
    dist = {"rgn2": 3.0, "rgn3": 8.0}
    assert reasoner.next_best_region(graph, costs(dist_m=dist, battery_pct=80)).chosen == "rgn2"
    low = reasoner.next_best_region(graph, costs(dist_m=dist, battery_pct=20))
    assert low.chosen == "rgn3"
    assert "rejected(rgn2,avoid(dust_low_battery))" in low.explanation["rgn2"]
    assert "operator rule" in low.sentences["rgn2"]
    assert Reasoner().next_best_region(graph, costs(dist_m=dist, battery_pct=20)).chosen == "rgn2"


def test_example_rule_keeps_the_way_home_out_of_dust():
    edges = [("rgn1", "rgn2"), ("rgn2", "rgn4"), ("rgn1", "rgn3"), ("rgn3", "rgn4")]
    graph = make_graph(edges, {"rgn1", "rgn2", "rgn3", "rgn4"}, "rgn4", hazards={"rgn2": ("dust", "notFlammable")})
    c = costs(edge_m={("rgn1", "rgn2"): 1.0, ("rgn2", "rgn4"): 1.0, ("rgn1", "rgn3"): 5.0, ("rgn3", "rgn4"): 5.0},
              battery_pct=10)
    reasoner = Reasoner(extra_rules=[EXAMPLE.read_text()])
    assert reasoner.best_region_home(graph, c).route == ["rgn4", "rgn3", "rgn1"]
    assert Reasoner().best_region_home(graph, c).route == ["rgn4", "rgn2", "rgn1"]


def test_penalty_extension_point_reorders_candidates():
    reasoner = Reasoner()
    reasoner.add_rules("penalty(rgn2, 1000) :- type(rgn2, branch).")
    graph = dusty_fork()
    assert reasoner.next_best_region(graph, costs(dist_m={"rgn2": 3.0, "rgn3": 8.0})).chosen == "rgn3"


def test_syntax_error_is_refused_with_line_and_old_rules_are_kept():
    reasoner = Reasoner()
    reasoner.add_rules(EXAMPLE)
    before = reasoner.operator_rules
    bad = "% fine\navoid(R, x) :- region(R).\navoid(R y) :- region(R).\n"
    with pytest.raises(RuleError) as err:
        reasoner.add_rules(bad)
    assert err.value.line == 3
    assert "syntax error" in err.value.message
    assert reasoner.operator_rules == before
    graph = dusty_fork()
    assert reasoner.next_best_region(graph, costs(dist_m={"rgn2": 3.0, "rgn3": 8.0}, battery_pct=20)).chosen == "rgn3"


def test_unsafe_rule_is_refused_with_line(tmp_path):
    path = tmp_path / "unsafe.lp"
    path.write_text("\n\navoid(R, why) :- not region(R).\n")
    reasoner = Reasoner()
    with pytest.raises(RuleError) as err:
        reasoner.add_rules(path)
    assert err.value.line == 3 and "unsafe" in err.value.message
    assert str(path) in str(err.value)
    assert reasoner.operator_rules == []
