"""The mission as a stream of typed events (design notes: "The mission as a stream of events").

The core mission is a generator of these; the server's runner paces them, records them and fans them
out to the REST state, the live stream and the 3D scene. Every event carries the simulated time
`time_s` at which it happened. Arrays follow the core's conventions (metres, world frame).
`to_dict()` gives a JSON-ready form (arrays become lists) for recordings and the live stream.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field, fields
from typing import Any

import numpy as np


def _jsonable(value: Any) -> Any:
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, dict):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_jsonable(v) for v in value]
    return value


@dataclass
class Event:
    time_s: float

    @property
    def kind(self) -> str:
        return type(self).KIND  # type: ignore[attr-defined]

    def to_dict(self) -> dict[str, Any]:
        out = {"kind": self.kind}
        for f in fields(self):
            out[f.name] = _jsonable(getattr(self, f.name))
        return out


@dataclass
class ScanEvent(Event):
    """A snapshot was taken. `points`: (k, 3) float32 returns, down-sampled for display."""

    KIND = "scan"
    origin: np.ndarray = field(default_factory=lambda: np.zeros(3))
    points: np.ndarray = field(default_factory=lambda: np.zeros((0, 3), np.float32))
    vision: str = "clear"
    gas: str = "notFlammable"


@dataclass
class MapUpdateEvent(Event):
    """The occupancy map changed. Volumes in m3; `changed_min`/`changed_max`: (3,) world box."""

    KIND = "map_update"
    free_volume_m3: float = 0.0
    occupied_volume_m3: float = 0.0
    changed_min: np.ndarray = field(default_factory=lambda: np.zeros(3))
    changed_max: np.ndarray = field(default_factory=lambda: np.zeros(3))


@dataclass
class FrontiersEvent(Event):
    """The frontier clusters now known: one dict each (id, centroid, size, opening_width_m, ...)."""

    KIND = "frontiers"
    clusters: list[dict[str, Any]] = field(default_factory=list)


@dataclass
class RegionEvent(Event):
    """A region was added or changed (`change`: "added" | "updated" | "merged" | "explored")."""

    KIND = "region"
    change: str = "added"
    region: dict[str, Any] = field(default_factory=dict)


@dataclass
class DecisionEvent(Event):
    """The reasoner chose (or found nothing). `explanation` holds, per region, why it was or was not
    a candidate, and for the chosen one why it won."""

    KIND = "decision"
    formula: str = ""  # "phi2" | "phi3" | "phi4" | "none" | strategy-specific
    chosen: str | None = None
    route: list[str] = field(default_factory=list)
    explanation: dict[str, Any] = field(default_factory=dict)


@dataclass
class PlanEvent(Event):
    """A motion plan: `path` (k, 3) waypoints; `status` the PlanStatus name; `call_plan` which plan of
    its Navigate call this is (1 the first; the retries and re-plans after it continue the same flight,
    though a re-plan may move the goal; 0 unknown)."""

    KIND = "plan"
    status: str = ""
    path: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    planning_time_s: float = 0.0
    goal: np.ndarray = field(default_factory=lambda: np.zeros(3))
    call_plan: int = 0


@dataclass
class MoveEvent(Event):
    """The drone moved: `position` (3,), `battery_remaining_s`, total `path_length_m`."""

    KIND = "move"
    position: np.ndarray = field(default_factory=lambda: np.zeros(3))
    battery_remaining_s: float = 0.0
    path_length_m: float = 0.0


@dataclass
class StatusEvent(Event):
    """A change of mission phase ("exploring", "navigating", "returning", ...) with a message."""

    KIND = "status"
    phase: str = ""
    message: str = ""
    current_region: str | None = None
    coverage: float | None = None


@dataclass
class InterventionEvent(Event):
    """An operator's intervention was taken at a step boundary. `action`: "no_go" | "prefer" | "budget" |
    "rules"; `details`: what was asked (a box's `min`/`max` and `name`, a `region`, a `budget_s`, the
    rules' `source`); `applied`: False when it could not be (`message` says why); `message`: what it
    changed, in words ("no-go box op1 over rgn3, rgn4", "budget 200 s: 63 s of battery left")."""

    KIND = "intervention"
    action: str = ""
    details: dict[str, Any] = field(default_factory=dict)
    applied: bool = True
    message: str = ""


@dataclass
class EndEvent(Event):
    """The mission ended: `reason` ("explored", "budget", "nothing_reachable", "aborted",
    "recalled", "failed") and the final metrics as a dict."""

    KIND = "end"
    reason: str = ""
    returned_home: bool = False
    metrics: dict[str, Any] = field(default_factory=dict)


EVENT_TYPES: dict[str, type[Event]] = {
    cls.KIND: cls  # type: ignore[attr-defined]
    for cls in (ScanEvent, MapUpdateEvent, FrontiersEvent, RegionEvent, DecisionEvent, PlanEvent,
                MoveEvent, StatusEvent, InterventionEvent, EndEvent)
}

__all__ = ["Event", "ScanEvent", "MapUpdateEvent", "FrontiersEvent", "RegionEvent", "DecisionEvent",
           "PlanEvent", "MoveEvent", "StatusEvent", "InterventionEvent", "EndEvent", "EVENT_TYPES", "asdict"]
