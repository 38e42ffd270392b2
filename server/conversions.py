"""The one module that turns the core's dataclasses and events into what the outside sees: API
schemas (plain dicts shaped like `schemas`) and the arrays the viser scene draws.

Everything here is a pure function: no I/O, no threads, no viser handles.
"""

from __future__ import annotations

import json
from typing import Any

import numpy as np

from explorer.common.events import DecisionEvent, Event, ScanEvent
from explorer.common.jsonable import finite_json
from explorer.recording.view import region_label, region_state
from explorer.scene.model import Scene

from . import schemas

# -- scenes ------------------------------------------------------------------------------------------


def _vec(value: Any) -> list[float]:
    return [float(v) for v in np.asarray(value, dtype=float).reshape(-1)]


def scene_summary(name: str, origin: str, scene: Scene) -> schemas.SceneSummary:
    presets = [schemas.PresetOut(name=p.name, budget_s=p.budget_s) for p in scene.missions.values()]
    return schemas.SceneSummary.model_validate({"name": name, "description": scene.description, "origin": origin,
                                                "presets": presets})


def scene_detail(name: str, origin: str, scene: Scene, volumes: Any | None) -> schemas.SceneDetail:
    """`volumes`: the catalogue's GroundTruthVolumes or None when it could not be computed."""
    summary = scene_summary(name, origin, scene)
    hazards = [schemas.HazardOut(name=h.name, min=_vec(h.box.min), max=_vec(h.box.max), gas=h.gas,
                                 vision=h.vision) for h in scene.hazards]
    return schemas.SceneDetail(
        **summary.model_dump(),
        bounds_min=_vec(scene.bounds_min), bounds_max=_vec(scene.bounds_max), start=_vec(scene.start),
        hazards=hazards, mesh_triangles=int(len(scene.faces)),
        robot={k: float(v) for k, v in vars(scene.robot).items()},
        sensor={k: float(v) for k, v in vars(scene.sensor).items()},
        reachable_free_volume_m3=None if volumes is None else volumes.reachable_free_volume_m3,
        feasible_free_volume_m3=None if volumes is None else volumes.feasible_free_volume_m3,
        ground_truth_resolution_m=None if volumes is None else volumes.resolution_m,
    )


# -- events and mission state ------------------------------------------------------------------------


def event_to_stream(event: Event) -> dict[str, Any]:
    """The light, JSON-ready form of an event for the live stream and the event log: a scan keeps
    its origin, hazard readings and the number of points, not the points themselves. NaN/inf may
    remain: `stream_line` removes them."""
    if isinstance(event, ScanEvent):
        return {"kind": event.kind, "time_s": float(event.time_s), "origin": _vec(event.origin),
                "points": int(len(event.points)), "vision": event.vision, "gas": event.gas}
    return event.to_dict()


def stream_line(item: dict[str, Any]) -> tuple[dict[str, Any], str]:
    """(item, its JSON line) with NaN/inf replaced by None; one `json.dumps` in the usual case."""
    try:
        return item, json.dumps(item, allow_nan=False)
    except ValueError:
        clean = finite_json(item)
        return clean, json.dumps(clean)


def decision_to_dict(event: DecisionEvent) -> dict[str, Any]:
    return finite_json({"time_s": float(event.time_s), "formula": event.formula, "chosen": event.chosen,
                    "route": list(event.route), "explanation": event.to_dict()["explanation"]})


def state_to_status(state: Any, message: str = "", path_length_m: float | None = None) -> dict[str, Any]:
    """The core's MissionState as a LiveStatus dict (fields the state lacks become None)."""
    position = getattr(state, "position", None)
    return finite_json({
        "phase": str(getattr(state, "phase", "") or ""),
        "message": message,
        "time_s": float(getattr(state, "time_s", 0.0) or 0.0),
        "position": None if position is None else _vec(position),
        "battery_remaining_s": _opt_float(getattr(state, "battery_remaining_s", None)),
        "coverage": _opt_float(getattr(state, "coverage", None)),
        "free_volume_m3": _opt_float(getattr(state, "free_volume_m3", None)),
        "current_region": getattr(state, "current_region", None),
        "path_length_m": path_length_m,
    })


def _opt_float(value: Any) -> float | None:
    return None if value is None else float(value)


def table_row(metrics: dict[str, Any]) -> dict[str, Any]:
    """Table I's columns (paper) from a metrics dict; a column the metrics lack is None."""
    return {key: metrics.get(key) for key in schemas.TABLE_I_COLUMNS}


# -- the semantic graph ------------------------------------------------------------------------------


def _value(x: Any) -> Any:
    return getattr(x, "value", x)


def graph_view(graph: Any, decision: dict[str, Any] | None, time_s: float) -> dict[str, Any]:
    """The console's view of a SemanticGraph: nodes at their centroids with state, label and
    predicates, the conn edges, and the reasoner's last decision with its per-region explanation.
    Shape: `schemas.GraphOut` without `mission_id`."""
    robot_region = getattr(graph, "robot_region", None)
    diameter = float(getattr(graph, "robot_diameter_m", 0.0) or 0.0)
    derived = list(getattr(graph, "derived", []) or [])
    explanation = (decision or {}).get("explanation") or {}
    per_region = explanation.get("regions", explanation) if isinstance(explanation, dict) else {}
    chosen = (decision or {}).get("chosen")
    edge_list = graph.edges()
    adjacency: dict[str, list[str]] = {}
    for a, b in edge_list:
        adjacency.setdefault(a, []).append(b)
        adjacency.setdefault(b, []).append(a)
    nodes = []
    for region in graph.regions.values():
        neighbours = sorted(adjacency.get(region.id, []))
        links = [f"{name}({','.join(args)})" for name, args in derived if region.id in args]
        predicates = {
            "type": region.type, "exp": _value(region.exp), "vis": _value(region.vision),
            "gas": _value(region.gas), "entrance_width_m": round(float(region.entrance_width_m), 3),
            "volume_m3": round(float(region.volume_m3), 2), "conn": neighbours, "home": bool(region.home),
            "discovered_time_s": region.discovered_time_s, "explored_time_s": region.explored_time_s,
            "derived": links,
        }
        state = region_state(region, robot_region, diameter)
        label = region_label(region)
        why = per_region.get(region.id) if isinstance(per_region, dict) else None
        nodes.append({"id": region.id, "type": region.type, "position": _vec(region.centroid), "state": state,
                      "label": label, "predicates": finite_json(predicates), "explanation": finite_json(why),
                      "chosen": region.id == chosen})
    edges = [{"source": a, "target": b} for a, b in edge_list]
    return {"nodes": nodes, "edges": edges, "robot_region": robot_region, "decision": decision,
            "time_s": float(time_s)}


# -- arrays for the 3D scene -------------------------------------------------------------------------

REGION_COLOURS: dict[str, tuple[int, int, int]] = {
    "current": (255, 196, 0), "explored": (60, 200, 120), "unexplored": (80, 150, 255),
    "infeasible": (235, 70, 70),
}


def colours_by_height(points: np.ndarray, z_min: float | None = None,
                      z_max: float | None = None) -> np.ndarray:
    """(n, 3) uint8 colours for (n, 3) points: a blue-to-yellow ramp over their height."""
    if len(points) == 0:
        return np.zeros((0, 3), np.uint8)
    z = points[:, 2].astype(np.float32)
    lo = float(z.min()) if z_min is None else z_min
    hi = float(z.max()) if z_max is None else z_max
    t = np.clip((z - lo) / max(hi - lo, 1e-6), 0.0, 1.0)[:, None]
    low = np.array([40, 90, 220], np.float32)
    mid = np.array([40, 200, 170], np.float32)
    high = np.array([250, 220, 60], np.float32)
    colours = np.where(t < 0.5, low + (mid - low) * (t * 2), mid + (high - mid) * (t * 2 - 1))
    return colours.astype(np.uint8)


def polyline_segments(points: np.ndarray) -> np.ndarray:
    """(k, 3) polyline -> (k-1, 2, 3) float32 segments for viser line segments (at least one)."""
    p = np.asarray(points, dtype=np.float32).reshape(-1, 3)
    if len(p) < 2:
        p = np.vstack([p, p]) if len(p) else np.zeros((2, 3), np.float32)
    return np.stack([p[:-1], p[1:]], axis=1)


def edge_segments(graph_view_: dict[str, Any]) -> np.ndarray:
    """(e, 2, 3) float32 segments between the centroids of connected regions."""
    where = {n["id"]: n["position"] for n in graph_view_["nodes"]}
    segs = [(where[e["source"]], where[e["target"]]) for e in graph_view_["edges"]
            if e["source"] in where and e["target"] in where]
    if not segs:
        return np.zeros((0, 2, 3), np.float32)
    return np.asarray(segs, dtype=np.float32)


def voxel_keys(points: np.ndarray, voxel_m: float) -> np.ndarray:
    """(n,) int64: one key per `voxel_m` cell of each (n, 3) point (21 bits an axis, +-100 km at 0.1 m)."""
    cells = np.floor(np.asarray(points, np.float64) / voxel_m).astype(np.int64) + (1 << 20)
    return (cells[:, 0] << 42) | (cells[:, 1] << 21) | cells[:, 2]


def voxel_downsample(points: np.ndarray, voxel_m: float) -> np.ndarray:
    """One point per `voxel_m` cell (the first seen), (k, 3) float32: keeps the fused cloud light."""
    if len(points) == 0:
        return np.zeros((0, 3), np.float32)
    _, first = np.unique(voxel_keys(points, voxel_m), return_index=True)
    return np.asarray(points)[np.sort(first)].astype(np.float32)
