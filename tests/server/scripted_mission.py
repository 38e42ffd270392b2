"""A tiny scripted mission for developing and testing the console without the real core mission.

It flies a straight line out and back along +x from the scene's start, yields the same kinds of events
as `explorer.mission.Mission.run()` (scan, map update, frontiers, region, decision, plan, move,
status, end) and honours abort and recall between steps. Test-only: the server never imports it.
"""

from __future__ import annotations

import threading
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from explorer.common.events import (
    DecisionEvent,
    EndEvent,
    FrontiersEvent,
    MapUpdateEvent,
    MoveEvent,
    PlanEvent,
    RegionEvent,
    ScanEvent,
    StatusEvent,
)
from explorer.knowledge.semantic_graph import RegionNode, SemanticGraph


@dataclass
class ScriptedState:
    phase: str = "starting"
    time_s: float = 0.0
    position: np.ndarray | None = None
    battery_remaining_s: float = 600.0
    coverage: float = 0.0
    free_volume_m3: float = 0.0
    current_region: str | None = None
    last_decision: Any = None


class _TinyMap:
    resolution_m = 0.2

    def __init__(self) -> None:
        self.points = np.zeros((0, 3))

    def occupied_points(self) -> np.ndarray:
        return self.points

    def export_ply(self, path: Path) -> None:
        lines = ["ply", "format ascii 1.0", f"element vertex {len(self.points)}", "property float x",
                 "property float y", "property float z", "end_header"]
        lines += [f"{x:.3f} {y:.3f} {z:.3f}" for x, y, z in self.points]
        Path(path).write_text("\n".join(lines) + "\n")


class _Metrics:
    def __init__(self, values: dict[str, Any]) -> None:
        self.values = values

    def to_dict(self) -> dict[str, Any]:
        return dict(self.values)


class ScriptedMission:
    """`steps` moves of `step_m` metres out and back; `step_time_s` simulated seconds each."""

    def __init__(self, scene: Any, config: Any, preset: str | None = None, steps: int = 40,
                 step_m: float = 0.5, step_time_s: float = 0.5) -> None:
        self.scene, self.config = scene, config
        self.steps, self.step_m, self.step_time_s = steps, step_m, step_time_s
        self.state = ScriptedState(position=np.asarray(scene.start, float).copy())
        self.graph = SemanticGraph.init_graph(RegionNode("rgn1", "entry", 3.0, tuple(scene.start), 10.0), 0.6)
        self.map = _TinyMap()
        self.coverage_curve: list[tuple[float, float]] = []
        self.trajectory = np.zeros((0, 4))
        self._abort = threading.Event()
        self._recall = threading.Event()
        self._metrics: dict[str, Any] = {"scene": scene.name, "strategy": config.strategy, "coverage": 0.0}

    def request_abort(self) -> None:
        self._abort.set()

    def request_recall(self) -> None:
        self._recall.set()

    def metrics(self) -> _Metrics:
        return _Metrics(self._metrics)

    def _tick(self, position: np.ndarray) -> None:
        s = self.state
        s.time_s += self.step_time_s
        s.battery_remaining_s -= self.step_time_s
        s.position = position
        self.trajectory = np.vstack([self.trajectory, [s.time_s, *position]])

    def run(self):  # noqa: ANN201 (a generator of events)
        s, start = self.state, np.asarray(self.scene.start, float)
        s.phase, s.current_region = "exploring", "rgn1"
        yield StatusEvent(time_s=s.time_s, phase="exploring", message="exploring rgn1", current_region="rgn1")
        self.graph.add_region(RegionNode("rgn2", "branch", 2.5, tuple(start + [8, 0, 0]), 0.0, 1.0))
        self.graph.add_region(RegionNode("rgn3", "branch", 2.5, tuple(start + [0, 8, 0]), 0.0, 1.0,
                                         gas="flammable", vision="clear"))
        self.graph.add_edge("rgn1", "rgn2")
        self.graph.add_edge("rgn1", "rgn3")
        for rid in ("rgn2", "rgn3"):
            yield RegionEvent(time_s=s.time_s, change="added", region={"id": rid})
        explanation = {"formula": "phi2", "chosen": "rgn2", "regions": {
            "rgn1": {"reasons": ["rejected(rgn1,explored)"], "sentence": "rgn1 is explored"},
            "rgn2": {"reasons": ["succ(rgn1,rgn2)", "chosen(rgn2,cost(800))"],
                     "sentence": "rgn2 is the nearest candidate (8.0 m)"},
            "rgn3": {"reasons": ["rejected(rgn3,gas(flammable))"], "sentence": "rgn3 has flammable gas"}}}
        s.last_decision = "rgn2"
        yield DecisionEvent(time_s=s.time_s, formula="phi2", chosen="rgn2", route=["rgn1", "rgn2"],
                            explanation=explanation)
        goal = start + [self.steps * self.step_m, 0, 0]
        yield PlanEvent(time_s=s.time_s, status="EXACT", path=np.vstack([start, goal]), goal=goal)
        reason = "explored"
        out, direction, flown = 0, 1, 0
        while not (out == 0 and direction < 0):
            if self._abort.is_set():
                reason = "aborted"
                break
            if self._recall.is_set() and direction > 0:
                reason, direction = "recalled", -1  # turn round now
            out += direction
            flown += 1
            pos = start + [out * self.step_m, 0.0, 0.0]
            self._tick(pos)
            wall = np.array([[pos[0], start[1] + 1.5, start[2]], [pos[0], start[1] - 1.5, start[2]]])
            self.map.points = np.vstack([self.map.points, wall])
            s.free_volume_m3 += 1.0
            s.coverage = min(1.0, s.coverage + 0.5 / self.steps)
            self.coverage_curve.append((s.time_s, s.coverage))
            self._metrics.update(coverage=s.coverage, exploration_time_s=s.time_s,
                                 volume_free_m3=s.free_volume_m3)
            yield ScanEvent(time_s=s.time_s, origin=pos, points=wall.astype(np.float32))
            yield MapUpdateEvent(time_s=s.time_s, free_volume_m3=s.free_volume_m3, changed_min=pos - 1,
                                 changed_max=pos + 1)
            frontier = {"id": 1, "centroid": (pos + [1, 0, 0]).tolist()}
            yield FrontiersEvent(time_s=s.time_s, clusters=[frontier])
            yield MoveEvent(time_s=s.time_s, position=pos, battery_remaining_s=s.battery_remaining_s,
                            path_length_m=flown * self.step_m)
            if out == self.steps and direction > 0:
                direction = -1
                self.graph.set_explored("rgn2", s.time_s)
                s.current_region = "rgn1"
                yield RegionEvent(time_s=s.time_s, change="explored", region={"id": "rgn2"})
                yield StatusEvent(time_s=s.time_s, phase="returning", message="going home",
                                  current_region="rgn1")
        s.phase = "ended"
        self._metrics.update(end_reason=reason, returned_home=reason != "aborted")
        yield EndEvent(time_s=s.time_s, reason=reason, returned_home=reason != "aborted",
                       metrics=self._metrics)
