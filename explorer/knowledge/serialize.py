"""Three forms of the semantic network: JSON (the console), GraphML (graph tools) and clingo facts.

JSON and GraphML load back to an equal :class:`SemanticGraph`. The fact base is one-way: it is what
the reasoner reads (lengths become integer centimetres, because clingo only knows integers).

JSON layout::

    {"format": "mine-explorer-semantic-graph", "version": 1, "robot_diameter_m": 0.6,
     "nodes": [{"id": "rob", "kind": "agent", "predicates": ["loc(rob,rgn1)"]},
               {"id": "rgn1", "kind": "region", "attributes": {...}, "predicates": [...]},
               {"id": "clear", "kind": "vision"}, {"id": "notFlammable", "kind": "gas"}, ...],
     "edges": [{"source": "rgn1", "target": "rgn2", "label": "conn"}, ...]}
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import networkx as nx

from explorer.knowledge.facts import graph_rows, metres_to_cm, render_facts
from explorer.knowledge.semantic_graph import ROBOT_ID, Gas, RegionNode, SemanticGraph, Vision

__all__ = ["FORMAT", "graph_from_json", "graph_to_facts", "graph_to_json", "metres_to_cm", "read_graphml",
           "to_networkx", "write_graphml"]

FORMAT = "mine-explorer-semantic-graph"
_DERIVED = ("succ", "best", "bestNeigh", "bestHome")


def _region_attributes(r: RegionNode) -> dict[str, Any]:
    return {"type": r.type, "entrance_width_m": r.entrance_width_m, "centroid": list(r.centroid),
            "volume_m3": r.volume_m3, "discovered_time_s": r.discovered_time_s,
            "explored_time_s": r.explored_time_s, "home": r.home, "exp": r.exp.value,
            "vision": r.vision.value, "gas": r.gas.value}


def _edges(graph: SemanticGraph) -> list[tuple[str, str, str]]:
    """(source, target, label) for every link between nodes, conn once per pair."""
    out: list[tuple[str, str, str]] = []
    if graph.robot_region is not None:
        out.append((ROBOT_ID, graph.robot_region, "loc"))
    out += [(a, b, "conn") for a, b in graph.edges()]
    for r in graph.regions.values():
        out += [(r.id, r.vision.value, "vis"), (r.id, r.gas.value, "gas")]
    out += [(a, b, "visit") for a, b in graph.visit_links()]
    for name, args in graph.derived:
        out += [(args[0], args[-1], name)] if len(args) == 2 else []
    return out


def graph_to_json(graph: SemanticGraph) -> dict[str, Any]:
    by_node: dict[str, list[str]] = {}
    for pred in graph.predicates():
        by_node.setdefault(pred[pred.index("(") + 1:].split(",")[0].rstrip(")"), []).append(pred)
    nodes: list[dict[str, Any]] = [{"id": ROBOT_ID, "kind": "agent", "attributes":
                                    {"diameter_m": graph.robot_diameter_m},
                                    "predicates": by_node.get(ROBOT_ID, [])}]
    for r in sorted(graph.regions.values(), key=lambda r: r.id):
        nodes.append({"id": r.id, "kind": "region", "attributes": _region_attributes(r),
                      "predicates": by_node.get(r.id, [])})
    nodes += [{"id": v.value, "kind": "vision"} for v in sorted({r.vision for r in graph.regions.values()})]
    nodes += [{"id": g.value, "kind": "gas"} for g in sorted({r.gas for r in graph.regions.values()})]
    return {"format": FORMAT, "version": 1, "robot_diameter_m": graph.robot_diameter_m, "nodes": nodes,
            "edges": [{"source": s, "target": t, "label": lab} for s, t, lab in _edges(graph)],
            "derived": [{"predicate": name, "args": list(args)} for name, args in graph.derived]}


def graph_from_json(data: dict[str, Any]) -> SemanticGraph:
    if data.get("format") != FORMAT:
        raise ValueError(f"not a semantic graph (format {data.get('format')!r}, expected {FORMAT!r})")
    graph = SemanticGraph(robot_diameter_m=float(data["robot_diameter_m"]))
    for node in data["nodes"]:
        if node["kind"] == "region":
            a = node["attributes"]
            graph.add_node(RegionNode(id=node["id"], type=a["type"], entrance_width_m=a["entrance_width_m"],
                                      centroid=tuple(a["centroid"]), volume_m3=a["volume_m3"],
                                      discovered_time_s=a["discovered_time_s"],
                                      explored_time_s=a["explored_time_s"], home=a["home"], exp=a["exp"],
                                      vision=a["vision"], gas=a["gas"]))
    for edge in data["edges"]:
        if edge["label"] == "conn":
            graph.add_edge(edge["source"], edge["target"])
        elif edge["label"] == "loc":
            graph.set_robot_location(edge["target"])
    graph.set_derived([(d["predicate"], tuple(d["args"])) for d in data.get("derived", [])])
    return graph


def to_networkx(graph: SemanticGraph) -> nx.MultiDiGraph:
    """The network as a networkx multigraph: region nodes carry flat attributes (GraphML has no
    lists or None: the centroid is split into cx/cy/cz, a missing explored time is left out)."""
    g = nx.MultiDiGraph(format=FORMAT, robot_diameter_m=graph.robot_diameter_m)
    g.add_node(ROBOT_ID, kind="agent")
    for r in graph.regions.values():
        attrs = _region_attributes(r)
        cx, cy, cz = attrs.pop("centroid")
        attrs.update(kind="region", cx=cx, cy=cy, cz=cz)
        if attrs["explored_time_s"] is None:
            del attrs["explored_time_s"]
        g.add_node(r.id, **attrs)
    for r in graph.regions.values():
        g.add_node(r.vision.value, kind="vision")
        g.add_node(r.gas.value, kind="gas")
    for i, (name, args) in enumerate(graph.derived):
        g.graph[f"derived_{i}"] = f"{name}({','.join(args)})"
    for s, t, lab in _edges(graph):
        g.add_edge(s, t, label=lab)
    return g


def write_graphml(graph: SemanticGraph, path: str | Path) -> None:
    nx.write_graphml(to_networkx(graph), str(path))


def read_graphml(path: str | Path) -> SemanticGraph:
    g = nx.read_graphml(str(path), force_multigraph=True)
    if g.graph.get("format") != FORMAT:
        raise ValueError(f"{path}: not a semantic graph GraphML file")
    graph = SemanticGraph(robot_diameter_m=float(g.graph["robot_diameter_m"]))
    for node, a in g.nodes(data=True):
        if a.get("kind") != "region":
            continue
        graph.add_node(RegionNode(id=node, type=a["type"], entrance_width_m=a["entrance_width_m"],
                                  centroid=(a["cx"], a["cy"], a["cz"]), volume_m3=a["volume_m3"],
                                  discovered_time_s=a["discovered_time_s"],
                                  explored_time_s=a.get("explored_time_s"), home=bool(a["home"]),
                                  exp=a["exp"], vision=Vision(a["vision"]), gas=Gas(a["gas"])))
    for s, t, a in g.edges(data=True):
        if a.get("label") == "conn":
            graph.add_edge(s, t)
        elif a.get("label") == "loc":
            graph.set_robot_location(t)
    derived = []
    for i in range(len(g.graph)):
        text = g.graph.get(f"derived_{i}")
        if text is None:
            break
        name, rest = text.split("(", 1)
        derived.append((name, tuple(rest.rstrip(")").split(","))))
    graph.set_derived(derived)
    return graph


def graph_to_facts(graph: SemanticGraph) -> str:
    """The graph as the reasoner's input facts (lengths in integer centimetres), one compact fact
    per region:

    ``region(R, Type, Exp, Vis, Gas, EntranceWidthCm)`` one per region, ``home(R)``, ``loc(rob, R)``,
    ``fdim(rob, RobotDiameterCm)`` and ``conn(X, Y)`` once per connected pair. rules.lp derives the
    paper's predicates from them: region/1, type/2, exp/2, vis/2, gas/2, fsize/2, conn/2 in both
    directions and visit/2. The tables are explorer/knowledge/facts.py's (the reasoner feeds them to
    clingo directly).
    """
    return render_facts(graph_rows(graph))
