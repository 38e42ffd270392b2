"""The semantic network round-trips through JSON and GraphML; its facts parse in clingo."""

from __future__ import annotations

import json

import clingo
import pytest
from kgraphs import make_graph

from explorer.knowledge import (
    AddEdge,
    AddNode,
    Gas,
    InitGraph,
    Reasoner,
    RegionNode,
    SemanticGraph,
    UpdateGraph,
    Vision,
    graph_from_json,
    graph_to_facts,
    graph_to_json,
    read_graphml,
    write_graphml,
)
from explorer.knowledge.synthetic import random_mine_graph


def built_graph() -> SemanticGraph:
    """Figure 4: rgn1 explored, rgn2 and rgn3 found from it, their vision values added."""
    graph = InitGraph(RegionNode("rgn1", type="entry", centroid=(0.5, 1.25, -2.0), volume_m3=42.5), 0.6)
    AddNode(graph, RegionNode("rgn2", entrance_width_m=1.25, centroid=(10.0, 0.0, 0.0), discovered_time_s=3.5))
    AddNode(graph, RegionNode("rgn3", type="void", entrance_width_m=0.45, discovered_time_s=4.0))
    AddEdge(graph, "rgn1", "rgn2")
    AddEdge(graph, "rgn1", "rgn3")
    UpdateGraph(graph, "rgn1", explored_time_s=12.25, vision="clear", gas="notFlammable")
    UpdateGraph(graph, "rgn2", vision=Vision.DUST)
    graph.set_derived([("succ", ("rgn2", "rgn1"))])
    return graph


def test_incremental_construction_and_unknown_values():
    graph = built_graph()
    assert graph.home_region == "rgn1" and graph.robot_region == "rgn1"
    assert graph.regions["rgn1"].explored and graph.regions["rgn1"].explored_time_s == 12.25
    assert graph.regions["rgn3"].vision is Vision.UNKNOWN and graph.regions["rgn3"].gas is Gas.UNKNOWN
    assert graph.neighbours("rgn1") == ["rgn2", "rgn3"]
    preds = graph.predicates()
    assert {"loc(rob,rgn1)", "conn(rgn2,rgn1)", "exp(rgn1,explored)", "vis(rgn2,dust)", "gas(rgn3,unknown)",
            "visit(rgn1,rgn3)", "succ(rgn2,rgn1)"} <= set(preds)
    with pytest.raises(KeyError):
        graph.add_edge("rgn1", "rgn9")
    with pytest.raises(ValueError):
        RegionNode("Rgn1")


def test_json_round_trip_is_equal():
    graph = built_graph()
    data = json.loads(json.dumps(graph_to_json(graph)))
    kinds = {n["id"]: n["kind"] for n in data["nodes"]}
    assert kinds["rob"] == "agent" and kinds["rgn2"] == "region" and kinds["dust"] == "vision"
    assert kinds["unknown"] in ("vision", "gas")
    assert {"source": "rgn1", "target": "rgn2", "label": "conn"} in data["edges"]
    assert graph_from_json(data) == graph
    big, _ = random_mine_graph(60, seed=3)
    assert graph_from_json(json.loads(json.dumps(graph_to_json(big)))) == big


def test_graphml_round_trip_is_equal(tmp_path):
    graph = built_graph()
    path = tmp_path / "g.graphml"
    write_graphml(graph, path)
    assert read_graphml(path) == graph
    big, _ = random_mine_graph(60, seed=4)
    write_graphml(big, path)
    assert read_graphml(path) == big


def test_facts_parse_in_clingo_and_give_the_paper_predicates():
    graph = built_graph()
    facts = graph_to_facts(graph)
    assert "region(rgn3,void,notExplored,unknown,unknown,45)." in facts
    ctl = clingo.Control(["--warn=none"])
    ctl.add("base", [], Reasoner().rules_path.read_text())
    ctl.add("base", [], facts + "query(next).")
    ctl.ground([("base", [])])
    atoms = {str(a.symbol) for a in ctl.symbolic_atoms}
    assert {"conn(rgn2,rgn1)", "exp(rgn1,explored)", "vis(rgn2,dust)", "fsize(rgn2,125)", "fdim(rob,60)",
            "rejected(rgn3,too_narrow(45,60))", "rejected(rgn2,vision(dust))"} <= atoms


def test_merged_region_is_removed_with_its_links():
    graph = make_graph([("rgn1", "rgn2"), ("rgn2", "rgn3")], {"rgn1"}, "rgn1")
    graph.remove_node("rgn2")
    assert "rgn2" not in graph.regions and graph.connections == set()
