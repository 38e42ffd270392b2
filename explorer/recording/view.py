"""How a region looks to an operator: its state (current, explored, infeasible, unexplored) and its
label, read from the semantic graph alone (never ground truth). One place for the console's 2D graph,
its 3D view and the recording's scene entities."""

from __future__ import annotations

from typing import Any

import numpy as np

INFEASIBLE_VISION = frozenset({"fog", "dust", "smoke", "dirt"})


def _value(x: Any) -> Any:
    return getattr(x, "value", x)


def region_state(region: Any, robot_region: str | None, robot_diameter_m: float) -> str:
    """current | explored | infeasible | unexplored, from what the graph knows."""
    if region.id == robot_region:
        return "current"
    if _value(region.exp) == "explored":
        return "explored"
    width = float(getattr(region, "entrance_width_m", 0.0) or 0.0)
    if (_value(region.vision) in INFEASIBLE_VISION or _value(region.gas) == "flammable"
            or 0.0 < width < robot_diameter_m):
        return "infeasible"
    return "unexplored"


def hazard_label(region: Any) -> str:
    """"gas", "fog", "gas/dust" ... for a region with a hazard the graph knows of, else ""."""
    parts = []
    if _value(region.gas) == "flammable":
        parts.append("gas")
    if _value(region.vision) in INFEASIBLE_VISION:
        parts.append(_value(region.vision))
    return "/".join(parts)


def region_label(region: Any) -> str:
    hazard = hazard_label(region)
    return f"{region.id} · {region.type}" + (f" · {hazard}" if hazard else "")


def light_view(graph: Any) -> dict[str, Any]:
    """The graph as nodes (`id`, `position` (3,) metres, `state`, `label`) and conn `edges`."""
    robot_region = getattr(graph, "robot_region", None)
    diameter = float(getattr(graph, "robot_diameter_m", 0.0) or 0.0)
    nodes = [{"id": r.id, "position": [float(v) for v in np.asarray(r.centroid, float).reshape(3)],
              "state": region_state(r, robot_region, diameter), "label": region_label(r)}
             for r in graph.regions.values()]
    return {"nodes": nodes, "edges": [{"source": a, "target": b} for a, b in graph.edges()]}
