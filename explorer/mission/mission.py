"""One exploration mission: a generator of events from the start scan to the end at home.

`Mission.run()` runs the chosen strategy (semantic = Algorithms 2-3; frontier; nearest), then, unless
aborted, BestRgnHome / GoHome, and ends with an EndEvent carrying the metrics. The operator's abort
(stop now) and recall (go home now) are thread-safe requests taken between steps. Nothing here sleeps
or knows about threads beyond those two flags: the server's runner paces the events.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Generator, Iterator
from dataclasses import dataclass
from typing import Any

import numpy as np

from explorer.common.events import EndEvent, Event, MoveEvent, StatusEvent
from explorer.knowledge import SemanticGraph
from explorer.log import get_logger
from explorer.mapping import VoxelMap
from explorer.mission.baselines import frontier_strategy, nearest_strategy
from explorer.mission.config import MissionConfig
from explorer.mission.context import MissionContext, MissionStop, build_context
from explorer.mission.explore import usable_clusters
from explorer.mission.high_level import go_home, semantic_strategy
from explorer.mission.metrics import Metrics, time_to_coverage
from explorer.mission.scoring import coverage, coverage_target, entered_hazard
from explorer.scene.model import Scene
from explorer.sim.ground_truth import GroundTruth, compute_ground_truth

log = get_logger(__name__)

Strategy = Callable[[MissionContext], Generator[Event, None, str]]
STRATEGY_FUNCTIONS: dict[str, Strategy] = {
    "semantic": semantic_strategy,
    "frontier": frontier_strategy,
    "nearest": nearest_strategy,
}
COVERAGE_SAMPLE_S = 2.0


@dataclass
class MissionState:
    """What the console shows live."""

    phase: str
    time_s: float
    position: np.ndarray
    battery_remaining_s: float
    coverage: float
    free_volume_m3: float
    current_region: str | None
    last_decision: dict[str, Any] | None
    finished: bool = False
    end_reason: str | None = None

    def to_dict(self) -> dict[str, Any]:
        return {"phase": self.phase, "time_s": self.time_s, "position": self.position.tolist(),
                "battery_remaining_s": self.battery_remaining_s, "coverage": self.coverage,
                "free_volume_m3": self.free_volume_m3, "current_region": self.current_region,
                "last_decision": self.last_decision, "finished": self.finished, "end_reason": self.end_reason}


class Mission:
    """One mission of `config.strategy` in `scene`; `preset` only labels the metrics."""

    def __init__(self, scene: Scene, config: MissionConfig | None = None, preset: str | None = None) -> None:
        self.scene = scene
        self.config = config or MissionConfig()
        self.preset = preset
        self.ctx = build_context(scene, self.config)
        self._truth: GroundTruth | None = None
        self._coverage_target: np.ndarray | None = None
        self.coverage_curve: list[tuple[float, float]] = []
        self._coverage = 0.0
        self._next_sample_s = 0.0
        self._wall_s = 0.0
        self._end_reason: str | None = None
        self._returned_home = False
        self._finished = False

    # ---------------------------------------------------------------- operator requests
    def request_abort(self) -> None:
        """Stop now, where the drone is (idempotent)."""
        self.ctx.abort_event.set()

    def request_recall(self) -> None:
        """Stop exploring and come home now (idempotent)."""
        self.ctx.recall_event.set()

    # ---------------------------------------------------------------- views
    @property
    def truth(self) -> GroundTruth:
        """Ground truth, for scoring only."""
        if self._truth is None:
            self._truth = compute_ground_truth(self.scene, self.ctx.vmap.resolution_m)
        return self._truth

    @property
    def graph(self) -> SemanticGraph:
        return self.ctx.graph if self.ctx.graph is not None else SemanticGraph(2.0 * self.scene.robot.radius_m)

    @property
    def map(self) -> VoxelMap:
        return self.ctx.vmap

    @property
    def trajectory(self) -> np.ndarray:
        """(k, 4): t_s, x, y, z of every configuration flown."""
        return np.asarray(self.ctx.trajectory, dtype=np.float64).reshape(-1, 4)

    @property
    def state(self) -> MissionState:
        ctx = self.ctx
        return MissionState(phase=ctx.phase, time_s=ctx.clock.time_s, position=ctx.drone.position.copy(),
                            battery_remaining_s=ctx.drone.battery_remaining_s, coverage=self._coverage,
                            free_volume_m3=ctx.vmap.free_volume_m3, current_region=ctx.current_region,
                            last_decision=ctx.last_decision, finished=self._finished, end_reason=self._end_reason)

    # ---------------------------------------------------------------- the mission
    def run(self) -> Iterator[Event]:
        """The whole mission as events; the last one is the EndEvent."""
        t0 = time.perf_counter()
        ctx = self.ctx
        _ = self.truth  # computed before the clock starts, so scoring never slows the flight
        ctx.record_pose()
        self._sample_coverage(force=True)
        yield StatusEvent(0.0, phase="starting", message=f"{self.config.strategy} mission in {self.scene.name}")
        reason = "failed"
        stopped = None
        try:
            reason = yield from self._observe(STRATEGY_FUNCTIONS[self.config.strategy](ctx), t0)
            if reason == "explored" and (ctx.battery_refusals or ctx.beyond_battery):
                reason = "budget"  # nothing left within the battery's reach; what is beyond it is not done
        except MissionStop as stop:
            stopped = stop.kind
            reason = {"abort": "aborted", "recall": "recalled", "steps": "step_limit"}[stop.kind]
        if stopped != "abort":
            try:
                self._returned_home = yield from self._observe(go_home(ctx, reason), t0)
            except MissionStop as stop:
                reason = "aborted" if stop.kind == "abort" else reason
        ctx.sensor.close()  # no scan after this: its look-ahead thread ends now
        self._returned_home = ctx.drone.at_home(0.5)
        if not self._returned_home and reason not in ("aborted",):
            reason = f"{reason}_not_home"
        ctx.phase = "finished" if self._returned_home else ("aborted" if reason == "aborted" else "stranded")
        self._end_reason = reason
        self._wall_s += time.perf_counter() - t0
        self._sample_coverage(force=True)
        self._finished = True
        metrics = self.metrics()
        yield EndEvent(ctx.clock.time_s, reason=reason, returned_home=self._returned_home, metrics=metrics.to_dict())

    def _observe(self, gen: Generator[Event, None, Any], t0: float) -> Generator[Event, None, Any]:
        """Pass the strategy's events on, keeping the trajectory and the coverage curve."""
        while True:
            try:
                event = next(gen)
            except StopIteration as stop:
                return stop.value
            if isinstance(event, MoveEvent):
                self.ctx.record_pose()
                self._sample_coverage()
            yield event

    def _sample_coverage(self, force: bool = False) -> None:
        now = self.ctx.clock.time_s
        if force or now >= self._next_sample_s:
            if self._coverage_target is None:
                self._coverage_target = coverage_target(self.truth)
            self._coverage = coverage(self.ctx.vmap, self.truth, self._coverage_target)
            self.coverage_curve.append((now, self._coverage))
            self._next_sample_s = now + COVERAGE_SAMPLE_S

    # ---------------------------------------------------------------- metrics
    def metrics(self) -> Metrics:
        ctx = self.ctx
        stats = ctx.nav.stats
        graph = ctx.graph
        explored = set(ctx.explored)
        infeasible = 0
        discovered = 0
        if graph is not None:
            discovered = len(graph.regions)
            for rid, node in graph.regions.items():
                if rid in explored:
                    continue
                hazardous = node.gas.value == "flammable" or node.vision.value not in ("clear", "unknown")
                narrow = 0 < node.entrance_width_m <= graph.robot_diameter_m
                if hazardous or narrow:  # infeasible, even when the camera saw all of it from outside
                    infeasible += 1
                    continue
                region = ctx.regions.regions.get(rid)
                if region is not None and region.known and not usable_clusters(ctx, ctx.regions.frontiers_of(rid)):
                    explored.add(rid)  # seen whole from where the drone flew: nothing left to explore
        wall = self._wall_s
        return Metrics(
            scene=self.scene.name, strategy=self.config.strategy, preset=self.preset, budget_s=self.config.budget_s,
            seed=self.config.seed, frontier_time_s=stats.frontier_time_s, reasoning_time_s=ctx.reasoning_time_s
            + ctx.region_time_s, planning_time_s=stats.planning_time_s, execution_time_s=stats.execution_time_s,
            hover_time_s=float(getattr(ctx.drone, "hover_time_s", 0.0)),
            regions_explored=len(explored), regions_infeasible=infeasible, regions_discovered=discovered,
            volume_free_m3=ctx.vmap.free_volume_m3, volume_occupied_m3=ctx.vmap.occupied_volume_m3,
            volume_total_m3=ctx.vmap.free_volume_m3 + ctx.vmap.occupied_volume_m3,
            exploration_time_s=ctx.clock.time_s, coverage=self._coverage,
            t90_s=time_to_coverage(self.coverage_curve, 0.9), path_length_m=ctx.drone.path_length_m,
            planner_calls=stats.planner_calls, scans=stats.scans, returned_home=self._returned_home,
            battery_left_s=ctx.drone.battery_remaining_s, entered_hazard=entered_hazard(self.trajectory, self.truth),
            regions_explored_twice=sum(1 for n in ctx.explore_calls.values() if n > 1),
            end_reason=self._end_reason or "", wall_time_s=wall, coverage_curve=list(self.coverage_curve))
