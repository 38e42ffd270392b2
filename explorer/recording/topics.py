"""The topics of a mission recording (MCAP) and the JSON schemas of its JSON channels.

Foxglove's own schemas (protobuf, from foxglove-sdk) carry what a robotics viewer draws; JSON channels
carry what the console's replay needs beyond that (the events, the decisions with their explanation,
the mission's status and its semantic graph). Every message's log time is the mission's start (wall
clock, nanoseconds since the epoch) plus its simulated time: Foxglove shows the mission on a clock,
and replay subtracts the start again.

| topic | schema | what |
|---|---|---|
| `/map/points` | foxglove.PointCloud | the returns first seen in each cell of the map's resolution, per scan |
| `/map/frontiers` | foxglove.PointCloud | the frontier clusters' centroids |
| `/drone/pose` | foxglove.PoseInFrame | where the drone is, at every configuration flown |
| `/tf` | foxglove.FrameTransform | the `drone` frame in the `map` frame, with every pose |
| `/plan` | foxglove.SceneUpdate | the planned path (entity `plan`) |
| `/trajectory` | foxglove.SceneUpdate | the flown path, one entity a stretch (`trajectory/N`) |
| `/regions` | foxglove.SceneUpdate | a wire box and a label per region, coloured by state |
| `/graph` | foxglove.SceneUpdate | the semantic graph: a sphere per region, its conn edges |
| `/zones` | foxglove.SceneUpdate | the sensed hazard cells and the operator's no-go boxes |
| `/log` | foxglove.Log | phase changes, interventions, the end |
| `/decisions` | JSON | every DecisionEvent, with the rules' explanation |
| `/events` | JSON | every other event, as the live stream has it (a scan's point count, not its points) |
| `/status` | JSON | the mission's state: phase, time, position, battery, coverage, region |
| `/graph/json` | JSON | the semantic graph (explorer.knowledge.graph_to_json) whenever it changed |
| `/interventions` | JSON | every operator intervention, as its event |

The recording's metadata record `mission` holds the scene, strategy, seed, budget and start time.
"""

from __future__ import annotations

from typing import Any

POINTS = "/map/points"
FRONTIERS = "/map/frontiers"
POSE = "/drone/pose"
PLAN = "/plan"
TRAJECTORY = "/trajectory"
REGIONS = "/regions"
GRAPH_SCENE = "/graph"
ZONES = "/zones"
LOG = "/log"
DECISIONS = "/decisions"
EVENTS = "/events"
STATUS = "/status"
GRAPH_JSON = "/graph/json"
INTERVENTIONS = "/interventions"
FRAME = "map"
DRONE_FRAME = "drone"
TF = "/tf"
METADATA = "mission"
PROFILE = "mine-explorer"


def _object(title: str, description: str, properties: dict[str, Any]) -> dict[str, Any]:
    return {"title": title, "description": description, "type": "object", "properties": properties}


_NUMBER = {"type": "number"}
_STRING = {"type": "string"}
_VECTOR = {"type": "array", "items": _NUMBER, "minItems": 3, "maxItems": 3}

JSON_SCHEMAS: dict[str, dict[str, Any]] = {
    DECISIONS: _object("explorer.Decision", "The reasoner's decision and why (rules.lp's atoms, one sentence "
                       "per region).", {"time_s": _NUMBER, "formula": _STRING, "chosen": {"type": ["string", "null"]},
                                       "route": {"type": "array", "items": _STRING},
                                       "explanation": {"type": "object"}}),
    EVENTS: _object("explorer.Event", "One mission event (explorer.common.events), JSON as the live stream has it.",
                    {"kind": _STRING, "time_s": _NUMBER}),
    STATUS: _object("explorer.Status", "The mission's state at a moment.",
                    {"phase": _STRING, "time_s": _NUMBER, "position": _VECTOR, "battery_remaining_s": _NUMBER,
                     "coverage": _NUMBER, "free_volume_m3": _NUMBER, "current_region": {"type": ["string", "null"]}}),
    GRAPH_JSON: _object("explorer.SemanticGraph", "The semantic network (explorer-semantic-graph format).",
                        {"nodes": {"type": "array"}, "edges": {"type": "array"}}),
    INTERVENTIONS: _object("explorer.Intervention", "An operator's intervention, as its event.",
                           {"action": _STRING, "details": {"type": "object"}, "applied": {"type": "boolean"},
                            "message": _STRING}),
}


def log_time_ns(start_ns: int, time_s: float) -> int:
    """A message's log time: the mission's start plus `time_s` simulated seconds."""
    return start_ns + round(float(time_s) * 1e9)
