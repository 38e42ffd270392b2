"""Hand-made semantic graphs for the knowledge tests (imported by the test modules)."""

from __future__ import annotations

from explorer.knowledge import RegionCosts, RegionNode, SemanticGraph


def make_graph(edges: list[tuple[str, str]], explored: set[str], robot: str, home: str = "rgn1",
               hazards: dict[str, tuple[str, str]] | None = None, widths_m: dict[str, float] | None = None,
               robot_diameter_m: float = 0.6) -> SemanticGraph:
    """Regions named in `edges`; all clear/notFlammable with 1.5 m entrances unless `hazards`
    ({id: (vision, gas)}) or `widths_m` say otherwise."""
    hazards = hazards or {}
    widths_m = widths_m or {}
    graph = SemanticGraph(robot_diameter_m=robot_diameter_m)
    names = sorted({n for e in edges for n in e} | {robot, home}, key=lambda s: (len(s), s))
    for name in names:
        vision, gas = hazards.get(name, ("clear", "notFlammable"))
        graph.add_node(RegionNode(id=name, entrance_width_m=widths_m.get(name, 1.5), home=name == home,
                                  exp="explored" if name in explored else "notExplored", vision=vision, gas=gas,
                                  explored_time_s=1.0 if name in explored else None))
    for a, b in edges:
        graph.add_edge(a, b)
    graph.set_robot_location(robot)
    return graph


def costs(edge_m: dict[tuple[str, str], float] | None = None, dist_m: dict[str, float] | None = None,
          battery_pct: float | None = None) -> RegionCosts:
    return RegionCosts(robot_to_region_m=dist_m or {}, edge_cost_m=edge_m or {}, battery_pct=battery_pct)
