"""One exploration mission: a generator of events from the start scan to the end at home.

`Mission.run()` runs the chosen strategy (semantic = Algorithms 2-3; frontier; nearest), then, unless
aborted, GoHome, and ends with an EndEvent carrying the metrics. The operator's abort (stop now) and
recall (go home now) are thread-safe requests taken between steps. Nothing here sleeps or knows about
threads beyond those requests: the server's runner paces the events.

A mission is three objects and the rules: the world model (what the drone knows), the exploration
memory (what it decided and tried) and the robot (drone, sensors, clock, planner), built from the
scene's specs by `assemble`; the scene itself is read only to simulate the sensors and to score.
"""

from __future__ import annotations

import time
from collections.abc import Generator, Iterator
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from explorer.common.clock import ComputeKind, MissionClock
from explorer.common.commands import MissionStop, OperatorCommands, StopKind
from explorer.common.events import EndEvent, Event, MoveEvent, StatusEvent
from explorer.common.results import EndReason, Phase
from explorer.knowledge import Reasoner, SemanticGraph
from explorer.log import get_logger
from explorer.mapping import VoxelMap
from explorer.mission.completion import FrontierReport, classify_frontier, complete_exploration
from explorer.mission.config import MissionConfig
from explorer.mission.frontier_goals import usable_clusters
from explorer.mission.go_home import go_home
from explorer.mission.interventions import Interventions
from explorer.mission.memory import ExplorationMemory, GoalMemory
from explorer.mission.metrics import Metrics, time_to_coverage
from explorer.mission.network import current_region
from explorer.mission.scoring import (
    coverage,
    coverage_target,
    entered_hazard,
    oracle_ratios,
    reachable_frontier_count,
)
from explorer.mission.strategies import strategy
from explorer.planning import HazardAwareValidity, MotionPlanner, Robot, ValidityChecker
from explorer.scene.model import Scene
from explorer.sim.drone import Drone
from explorer.sim.ground_truth import GroundTruth, compute_ground_truth
from explorer.sim.sensor import ToFSensor
from explorer.world import WorldModel

log = get_logger(__name__)

COVERAGE_SAMPLE_S = 2.0  # simulated seconds between two samples of the coverage curve
_STOPPED = {StopKind.ABORT: EndReason.ABORTED, StopKind.RECALL: EndReason.RECALLED,
            StopKind.STEP_LIMIT: EndReason.STEP_LIMIT, StopKind.BATTERY: EndReason.BATTERY_EMPTY}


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


def assemble(scene: Scene, config: MissionConfig) -> tuple[WorldModel, ExplorationMemory, Robot]:
    """The world model, memory and robot of a mission in `scene`: an empty map over the scene's bounds,
    the drone at the start with the scene's robot and sensor specs (the battery is the budget when one
    is given, the paper's Problems 2-4)."""
    spec = scene.robot
    if config.budget_s is not None and config.budget_s < spec.endurance_s:
        spec = replace(spec, endurance_s=float(config.budget_s))
    policy = config.policy
    home = np.asarray(scene.start, dtype=np.float64).copy()
    sensor = ToFSensor(scene, seed=config.seed)
    drone = Drone(home.copy(), spec, home=home.copy())
    vmap = VoxelMap(scene.bounds_min, scene.bounds_max, policy.occupancy)
    world = WorldModel.create(vmap, spec.radius_m, sensor.spec.range_m, policy.world, policy.regions)
    planner = MotionPlanner(vmap, spec.radius_m, planner=config.planner,
                            time_limit_s=policy.navigation.planning_time_s or 0.5, seed=config.seed,
                            deterministic=config.think_time_s is not None)
    planner.validity = HazardAwareValidity(planner.validity, world.hazards, world.no_go)
    nav = policy.navigation
    if nav.roomy_margin_m > 0:
        hard = planner.validity
        roomy = ValidityChecker(vmap, hard.robot_radius_m, hard.safety_margin_m + nav.roomy_margin_m,
                                hard.discretisation_allowance_m)
        planner.prefer_room(HazardAwareValidity(roomy, world.hazards, world.no_go), nav.roomy_time_share,
                            nav.roomy_endpoint_m)
    commands = OperatorCommands(max_steps=policy.explore.step_cap(spec.endurance_s))
    robot = Robot(drone=drone, sensor=sensor, clock=MissionClock(config.think_time_s), planner=planner, home=home,
                  params=policy.navigation, commands=commands)
    return world, ExplorationMemory(goals=GoalMemory(radius_m=policy.frontiers.banned_goal_radius_m)), robot


class Mission:
    """One mission of `config.strategy` in `scene`; `preset` only labels the metrics. `truth`: the
    scene's ground truth when the caller has it already (a sweep computes it once per scene and shares
    it between missions); it must be the one `compute_ground_truth` gives at the map's resolution."""

    def __init__(self, scene: Scene, config: MissionConfig | None = None, preset: str | None = None,
                 truth: GroundTruth | None = None) -> None:
        self.scene = scene
        self.config = config or MissionConfig()
        self.preset = preset
        self.strategy = strategy(self.config.strategy)
        self.world, self.memory, self.robot = assemble(scene, self.config)
        self.reasoner = Reasoner()
        self.interventions = Interventions()
        self.phase = Phase.STARTING
        self.coverage_curve: list[tuple[float, float]] = []
        self.frontier_report: FrontierReport | None = None  # at the end: the frontier left, by fate
        self._truth: GroundTruth | None = None
        if truth is not None:
            if truth.resolution_m != self.world.vmap.resolution_m:
                raise ValueError(f"truth: resolution {truth.resolution_m} m, the map's is "
                                 f"{self.world.vmap.resolution_m} m")
            self._truth = truth
        self._coverage_target: np.ndarray | None = None
        self._coverage = 0.0
        self._next_sample_s = 0.0
        self._wall_s = 0.0
        self._end_reason: str | None = None
        self._returned_home = False
        self._finished = False
        self._oracle_ratios: tuple[float | None, float | None] | None = None
        self._reachable_left_by_fate: dict[str, int] | None = None
        self._at_turn: tuple[float, int] | None = None  # (coverage, reachable frontier voxels) when exploring ended

    # ---------------------------------------------------------------- operator requests
    def request_abort(self) -> None:
        """Stop now, where the drone is (idempotent)."""
        self.robot.commands.abort.set()

    def request_recall(self) -> None:
        """Stop exploring and come home now (idempotent)."""
        self.robot.commands.recall.set()

    def request_intervention(self, action: str, details: dict[str, Any]) -> None:
        """An operator's intervention (explorer.mission.interventions: no_go, prefer, budget, rules),
        taken before the mission's next event. ValueError for an unknown action."""
        if action == "budget":
            details = {**details, "battery_s": self.scene.robot.endurance_s}
        self.interventions.ask(action, details)

    # ---------------------------------------------------------------- views
    @property
    def truth(self) -> GroundTruth:
        """Ground truth, for scoring only."""
        if self._truth is None:
            self._truth = compute_ground_truth(self.scene, self.world.vmap.resolution_m)
        return self._truth

    @property
    def graph(self) -> SemanticGraph:
        graph = self.world.graph
        return graph if graph is not None else SemanticGraph(2.0 * self.scene.robot.radius_m)

    @property
    def map(self) -> VoxelMap:
        return self.world.vmap

    @property
    def trajectory(self) -> np.ndarray:
        """(k, 4): t_s, x, y, z of every configuration flown."""
        return self.robot.trajectory_array()

    @property
    def state(self) -> MissionState:
        robot = self.robot
        return MissionState(phase=self.phase.value, time_s=robot.clock.time_s, position=robot.drone.position.copy(),
                            battery_remaining_s=robot.drone.battery_remaining_s, coverage=self._coverage,
                            free_volume_m3=self.world.vmap.free_volume_m3, current_region=current_region(self.world),
                            last_decision=self.memory.last_decision, finished=self._finished,
                            end_reason=self._end_reason)

    # ---------------------------------------------------------------- the mission
    def run(self) -> Iterator[Event]:
        """The whole mission as events; the last one is the EndEvent."""
        t0 = time.perf_counter()
        world, memory, robot, policy = self.world, self.memory, self.robot, self.config.policy
        _ = self.truth  # computed before the clock starts, so scoring never slows the flight
        robot.record_pose()
        self._sample_coverage(force=True)
        yield self._status(StatusEvent(0.0, phase=Phase.STARTING,
                                       message=f"{self.config.strategy} mission in {self.scene.name}"))
        reason = EndReason.FAILED
        stopped = None
        try:
            reason = yield from self._observe(self.strategy.explore(world, memory, robot, policy, self.reasoner))
            if reason is EndReason.EXPLORED:  # only when no frontier is left that the drone could reach and see
                reason = yield from self._observe(complete_exploration(world, memory, robot, policy))
            if reason is EndReason.EXPLORED and (memory.battery_refusals or memory.beyond_battery):
                reason = EndReason.BUDGET  # nothing left within the battery's reach; what is beyond it is not done
        except MissionStop as stop:
            stopped = stop.kind
            reason = _STOPPED[stop.kind]
        self._score_turn()
        if stopped not in (StopKind.ABORT, StopKind.BATTERY):  # an aborted or a fallen drone stays where it is
            reasoner = self.reasoner if self.strategy.reasons_home else None
            try:
                yield from self._observe(go_home(world, memory, robot, reason, policy, reasoner))
            except MissionStop as stop:
                reason = _STOPPED[stop.kind] if stop.kind in (StopKind.ABORT, StopKind.BATTERY) else reason
        robot.sensor.close()  # no scan after this: its look-ahead thread ends now
        self.frontier_report = classify_frontier(world, memory, robot, policy)  # what was left, and why
        self._returned_home = robot.drone.at_home(robot.params.home_tolerance_m)
        self.phase = (Phase.FINISHED if self._returned_home
                      else Phase.ABORTED if reason is EndReason.ABORTED else Phase.STRANDED)
        self._end_reason = reason.label(self._returned_home)
        self._wall_s += time.perf_counter() - t0
        self._sample_coverage(force=True)
        self._finished = True
        metrics = self.metrics()
        yield EndEvent(robot.clock.time_s, reason=self._end_reason, returned_home=self._returned_home,
                       metrics=metrics.to_dict())

    def _observe(self, gen: Generator[Event, None, Any]) -> Generator[Event, None, Any]:
        """Pass the strategy's events on, keeping the phase, the trajectory and the coverage curve."""
        while True:
            try:
                event = next(gen)
            except StopIteration as stop:
                return stop.value
            if isinstance(event, MoveEvent):
                self.robot.record_pose()
                self._sample_coverage()
            elif isinstance(event, StatusEvent):
                self._status(event)
            yield event
            if self.interventions.pending:  # between two events: nothing is cut in half
                yield from self.interventions.take(self.world, self.memory, self.robot, self.reasoner)

    def _status(self, event: StatusEvent) -> StatusEvent:
        if event.phase:
            self.phase = Phase(event.phase)
        return event

    def _sample_coverage(self, force: bool = False) -> None:
        now = self.robot.clock.time_s
        if force or now >= self._next_sample_s:
            self._coverage = coverage(self.world.vmap, self.truth, self.coverage_target)
            self.coverage_curve.append((now, self._coverage))
            self._next_sample_s = now + COVERAGE_SAMPLE_S

    def _score_turn(self) -> None:
        """Score the map as it is when exploring ends, before the way home adds to it (scoring only)."""
        now = coverage(self.world.vmap, self.truth, self.coverage_target)  # no curve sample: the curve keeps pace
        self._at_turn = (now, self.reachable_frontier())

    @property
    def coverage_target(self) -> np.ndarray:
        """`scoring.coverage_target` of the scene's ground truth, computed once (scoring only)."""
        if self._coverage_target is None:
            self._coverage_target = coverage_target(self.truth)
        return self._coverage_target

    def reachable_frontier(self, frontier_idx: np.ndarray | None = None) -> int:
        """`scoring.reachable_frontier_count` of the map now, for the (k, 3) voxels `frontier_idx` (by
        default the map's whole frontier); scoring only."""
        idx = self.world.frontiers.frontier_voxel_indices() if frontier_idx is None else frontier_idx
        return reachable_frontier_count(self.world.vmap, idx, self.truth, self.coverage_target)

    # ---------------------------------------------------------------- metrics
    def metrics(self) -> Metrics:
        world, memory, robot = self.world, self.memory, self.robot
        compute = robot.clock.compute_s
        stats = robot.log.stats
        explored, infeasible = self._region_counts()
        report = self.frontier_report
        if self._finished and self._oracle_ratios is None:  # scored once, after the flight (not in wall time)
            self._oracle_ratios = oracle_ratios(self.scene, self.truth, robot.drone.path_length_m, robot.clock.time_s)
        path_over_oracle, time_over_oracle = self._oracle_ratios or (None, None)
        return Metrics(
            scene=self.scene.name, strategy=self.config.strategy, preset=self.preset, budget_s=self.config.budget_s,
            seed=self.config.seed, frontier_time_s=compute[ComputeKind.FRONTIERS],
            reasoning_time_s=compute[ComputeKind.REASONING] + compute[ComputeKind.REGIONS],
            planning_time_s=compute[ComputeKind.PLANNING], execution_time_s=stats.execution_time_s,
            hover_time_s=robot.drone.hover_time_s, regions_explored=explored, regions_infeasible=infeasible,
            regions_discovered=len(world.graph.regions) if world.graph is not None else 0,
            volume_free_m3=world.vmap.free_volume_m3, volume_occupied_m3=world.vmap.occupied_volume_m3,
            volume_total_m3=world.vmap.free_volume_m3 + world.vmap.occupied_volume_m3,
            exploration_time_s=robot.clock.time_s, coverage=self._coverage,
            t90_s=time_to_coverage(self.coverage_curve, 0.9), path_length_m=robot.drone.path_length_m,
            planner_calls=stats.planner_calls, scans=stats.scans, returned_home=self._returned_home,
            battery_left_s=robot.drone.battery_remaining_s,
            entered_hazard=entered_hazard(self.trajectory, self.truth),
            regions_explored_twice=sum(1 for n in memory.explore_calls.values() if n > 1),
            end_reason=self._end_reason or "", wall_time_s=self._wall_s, coverage_curve=list(self.coverage_curve),
            sweeps=memory.sweeps, frontier_left_voxels=report.total_voxels if report else 0,
            frontier_left={f.value: n for f, n in report.voxels.items() if n} if report else {},
            frontier_reachable_left=self._reachable_left(),
            path_over_oracle=path_over_oracle, time_over_oracle=time_over_oracle,
            coverage_at_turn=self._at_turn[0] if self._at_turn else None,
            frontier_reachable_at_turn=self._at_turn[1] if self._at_turn else None)

    def _reachable_left(self) -> dict[str, int]:
        """Of the frontier left at the end, the voxels bordering unseen feasible space, by the fate that
        left them (ground truth, scoring only): which of the drone's judgements passed over real frontier."""
        report = self.frontier_report
        if report is None:
            return {}
        if self._reachable_left_by_fate is None:  # scored once: the report does not change after the end
            counts = {f.value: self.reachable_frontier(report.voxels_of(f)) for f in report.members}
            self._reachable_left_by_fate = {k: n for k, n in counts.items() if n}
        return dict(self._reachable_left_by_fate)

    def _region_counts(self) -> tuple[int, int]:
        """(explored, infeasible) regions of the graph. Infeasible is what the rules say (phi1 rejects
        it for flammable gas, degraded vision or a too narrow entrance), even when the camera saw all
        of it from outside; a known region with no frontier left to fly to was seen whole from where
        the drone flew, and counts as explored."""
        world, memory = self.world, self.memory
        graph = world.graph
        explored = set(memory.explored)
        if graph is None or graph.robot_region is None:
            return len(explored), 0
        rejections = self.reasoner.rejections(graph)
        infeasible = 0
        filters, sensor = self.config.policy.frontiers, self.robot.sensor.spec
        for rid in graph.regions:
            if rid in explored:
                continue
            if any(r.infeasible for r in rejections.get(rid, [])):
                infeasible += 1
                continue
            region = world.regions.regions.get(rid)
            if region is not None and region.known and not usable_clusters(
                    world, memory, world.regions.frontiers_of(rid), filters, sensor):
                explored.add(rid)
        return len(explored), infeasible
