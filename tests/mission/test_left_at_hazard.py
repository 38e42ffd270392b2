"""A region whose Explore ended on a hazard: the reason the rules give for passing it over stays true
when re-segmentation later places the hazard in a region of its own (seen in `mine`: the main tunnel
reached 1.7 m into the dust branch when the dust's face was sensed, so the tunnel was left as hazardous)."""

from __future__ import annotations

from types import SimpleNamespace

from explorer.knowledge import Reasoner, RegionCosts, RegionNode, SemanticGraph
from explorer.mission.memory import ExplorationMemory
from explorer.mission.network import forget_merged, left_reason


def _graph(tunnel_vision: str) -> SemanticGraph:
    graph = SemanticGraph(robot_diameter_m=0.6)
    for rid, vision, explored in (("rgn1", "clear", True), ("rgn2", tunnel_vision, False),
                                  ("rgn3", "dust", False), ("rgn4", "clear", False)):
        graph.add_node(RegionNode(id=rid, entrance_width_m=1.5, home=rid == "rgn1", vision=vision,
                                  gas="notFlammable", exp="explored" if explored else "notExplored",
                                  explored_time_s=1.0 if explored else None))
    for a, b in (("rgn1", "rgn2"), ("rgn2", "rgn3"), ("rgn1", "rgn4")):
        graph.add_edge(a, b)
    graph.set_robot_location("rgn1")
    return graph


def test_the_reason_follows_where_the_hazard_is_placed_now():
    assert left_reason(SimpleNamespace(graph=_graph("dust")), "rgn2") == "hazard_sensed"
    assert left_reason(SimpleNamespace(graph=_graph("clear")), "rgn2") == "hazard_beyond"


def test_a_region_left_at_a_hazard_placed_beyond_it_is_passed_over_and_the_sentence_says_why():
    graph = _graph("clear")
    costs = RegionCosts(robot_to_region_m={"rgn2": 1.0, "rgn4": 5.0},
                        extra_facts=[f"avoid(rgn2, {left_reason(SimpleNamespace(graph=graph), 'rgn2')})."])
    decision = Reasoner().next_best_region(graph, costs)
    assert decision.chosen == "rgn4"
    assert "rejected(rgn2,avoid(hazard_beyond))" in decision.explanation["rgn2"]
    assert "since placed in a region of its own" in decision.sentences["rgn2"]
    assert "operator rule" not in decision.sentences["rgn2"]
    assert "vision is dust" in decision.sentences["rgn3"]


def test_an_explored_region_merged_into_an_unexplored_one_does_not_make_it_explored():
    """mine-loops seed 7: the target rgn8 (the east tunnel, its frontier open) absorbed the explored
    rgn13 on arrival; marked explored with it, its frontier was never flown to and the mission went
    home at 0.85 coverage."""
    memory = ExplorationMemory(explored={"rgn3", "rgn13", "rgn19"})
    forget_merged(memory, [("rgn13", "rgn8"), ("rgn19", "rgn3")])
    assert memory.explored == {"rgn3"}
