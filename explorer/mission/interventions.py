"""The operator's interventions in a flying mission: a no-go box, "explore this region next", a new
budget, new rules. Another thread (the console's request handlers) asks for them; the mission takes
them between two of its events (`Interventions.take`), so that no decision, plan or map update is cut
in half, and each one becomes an InterventionEvent in the record.

What each one changes, and where the drone's decisions read it:
- `no_go` {"name", "min", "max"} (metres): a no-fly zone for the planner (world.no_go, checked like a
  sensed hazard) and `avoid(R, operator)` for every region it overlaps (explorer.mission.costs).
- `prefer` {"region"}: `prefer(R)` for the rules until R is explored (rules.lp goes to it first).
- `budget` {"budget_s", "battery_s"}: the flight time the mission may use in all, from its start
  (`battery_s`: what the battery holds, the most a budget can be); the battery left becomes the new
  budget less the time flown, so CheckPower and `battery_pct` (the rules') work from it.
- `rules` {"source"}: the text in place of rules.lp (clingo checks it first; on an error the old rules
  stay and the event says why, with the line).
Without interventions nothing here runs, and the mission flies exactly as before.
"""

from __future__ import annotations

import threading
from dataclasses import replace
from typing import Any

import numpy as np

from explorer.common.events import InterventionEvent
from explorer.knowledge import Reasoner
from explorer.knowledge.reasoner import RuleError
from explorer.mission.memory import ExplorationMemory
from explorer.planning import Robot
from explorer.world import WorldModel

ACTIONS = ("no_go", "prefer", "budget", "rules")


class Interventions:
    """Thread-safe: `ask` from any thread, `take` in the mission's."""

    def __init__(self) -> None:
        self._pending: list[tuple[str, dict[str, Any]]] = []
        self._lock = threading.Lock()
        self.applied: list[InterventionEvent] = []

    def ask(self, action: str, details: dict[str, Any]) -> None:
        if action not in ACTIONS:
            raise ValueError(f"intervention: unknown action {action!r}; expected one of: {', '.join(ACTIONS)}")
        with self._lock:
            self._pending.append((action, dict(details)))

    @property
    def pending(self) -> bool:
        return bool(self._pending)

    def take(self, world: WorldModel, memory: ExplorationMemory, robot: Robot,
             reasoner: Reasoner) -> list[InterventionEvent]:
        """Apply what was asked since the last call, in order; one event each."""
        with self._lock:
            asked, self._pending = self._pending, []
        events = []
        for action, details in asked:
            applied, message = _APPLY[action](details, world, memory, robot, reasoner)
            event = InterventionEvent(robot.clock.time_s, action=action, details=_light(details), applied=applied,
                                      message=message)
            self.applied.append(event)
            events.append(event)
        return events


def _light(details: dict[str, Any]) -> dict[str, Any]:
    """The details as the record keeps them (a rules text by its length and first line, not whole)."""
    out = {k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in details.items()}
    if "source" in out:
        text = str(out.pop("source"))
        out["lines"] = text.count("\n") + 1
    return out


def _no_go(details: dict[str, Any], world: WorldModel, memory: ExplorationMemory, robot: Robot,
           reasoner: Reasoner) -> tuple[bool, str]:
    lo, hi = np.asarray(details["min"], float), np.asarray(details["max"], float)
    margin, where = world.no_go.margin_m, robot.drone.position
    if np.all(np.minimum(lo, hi) - margin <= where) and np.all(where <= np.maximum(lo, hi) + margin):
        return False, f"no-go box {details['name']}: the drone is inside it; draw it where the drone is not"
    box = world.no_go.add(str(details["name"]), lo, hi)
    graph = world.graph
    touched: list[str] = []
    if graph is not None:
        boxes = {rid: (r.bbox_min, r.bbox_max) for rid, r in world.regions.regions.items() if rid in graph.regions}
        touched = world.no_go.touched(boxes)
    size = "×".join(f"{v:.1f}" for v in box.max - box.min)
    over = f" over {', '.join(touched)}" if touched else ""
    return True, f"no-go box {box.name} ({size} m){over}: no flight into it, its regions avoided"


def _prefer(details: dict[str, Any], world: WorldModel, memory: ExplorationMemory, robot: Robot,
            reasoner: Reasoner) -> tuple[bool, str]:
    region = str(details["region"])
    graph = world.graph
    if graph is None or region not in graph.regions:
        return False, f"explore {region} next: no region {region} is known"
    if region in memory.explored:
        return False, f"explore {region} next: {region} is explored already"
    memory.preferred = region
    return True, f"explore {region} next: the rules take it first while it is a candidate"


def _budget(details: dict[str, Any], world: WorldModel, memory: ExplorationMemory, robot: Robot,
            reasoner: Reasoner) -> tuple[bool, str]:
    drone = robot.drone
    budget = float(details["budget_s"])
    used = drone.spec.endurance_s - drone.battery_remaining_s  # seconds drained since the start
    total = min(budget, float(details["battery_s"]))  # never more than the battery holds
    if total <= used:
        return False, f"budget {budget:.0f} s: {used:.0f} s are flown already"
    drone.spec = replace(drone.spec, endurance_s=total)
    drone.battery_remaining_s = total - used
    capped = f" (the battery holds {total:.0f} s)" if total < budget else ""
    return True, f"budget {budget:.0f} s{capped}: {drone.battery_remaining_s:.0f} s of flight left"


def _rules(details: dict[str, Any], world: WorldModel, memory: ExplorationMemory, robot: Robot,
           reasoner: Reasoner) -> tuple[bool, str]:
    try:
        reasoner.replace_rules(str(details["source"]), source="rules")
    except RuleError as exc:
        return False, f"rules refused, the old rules stay: {exc}"
    return True, f"new rules ({str(details['source']).count(chr(10)) + 1} lines) for the next decisions"


_APPLY = {"no_go": _no_go, "prefer": _prefer, "budget": _budget, "rules": _rules}
