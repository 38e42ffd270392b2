"""Everything one mission works with, built once from a scene and a MissionConfig: the simulated drone
and sensor, the map, frontiers, regions, planner, hazard memory, semantic graph and reasoner, the
simulated clock, and the operator's abort / recall requests."""

from __future__ import annotations

import threading
import time
from collections import Counter
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np
from scipy.spatial import cKDTree

from explorer.common.clock import SimClock
from explorer.knowledge import Reasoner, SemanticGraph
from explorer.log import get_logger
from explorer.mapping import FrontierTracker, VoxelMap
from explorer.mapping.frontier_surface import SurfaceMemory
from explorer.mapping.regions import RegionTracker
from explorer.mission.config import MissionConfig
from explorer.mission.hazard_memory import HazardMemory
from explorer.planning import MotionPlanner, NavContext, NavParams
from explorer.planning.validity import ValidityChecker
from explorer.scene.model import Scene
from explorer.sim.drone import Drone
from explorer.sim.sensor import ToFSensor

log = get_logger(__name__)
SCAN_ORIGIN_SPACING_M = 0.25


class MissionStop(Exception):
    """Raised at a step boundary when the operator asked to stop: `kind` "abort" or "recall"."""

    def __init__(self, kind: str) -> None:
        super().__init__(kind)
        self.kind = kind


class HazardAwareValidity(ValidityChecker):
    """The planner's validity with the drone's no-fly zones: a state within the hazard memory's
    margin of a sensed hazard is invalid, exactly like one too close to a wall."""

    def __init__(self, base: ValidityChecker, hazards: HazardMemory) -> None:
        super().__init__(base.vmap, base.robot_radius_m, base.safety_margin_m, base.discretisation_allowance_m)
        self.hazards = hazards

    def is_valid(self, points: np.ndarray) -> np.ndarray:
        valid = super().is_valid(points)
        if self.hazards.empty or not valid.any():
            return valid
        return valid & ~self.hazards.too_close(np.atleast_2d(points))

    def cache_token(self) -> object:
        """Snapshots stay valid until a new hazard cell is sensed (cells are only ever added)."""
        return ("hazard-cells", self.hazards.cell_count)

    def restrict(self, lo: np.ndarray, hi: np.ndarray, clear: np.ndarray) -> np.ndarray:
        """`clear` less the voxels within the margin of a sensed hazard cell (in place)."""
        mask = clear
        if self.hazards.empty:
            return mask
        cells, _ = self.hazards.cells()
        res = self.resolution_m
        reach = int(np.ceil((self.hazards.margin_m + self.hazards.cell_m) / res))
        idx, _ = self.vmap.world_to_index(cells)
        idx = np.asarray(idx, np.int64).reshape(-1, 3)
        # the valid voxels within `reach` of some cell, tested once each (not once per cell)
        a_all = np.maximum(idx - reach - lo, 0)
        b_all = np.minimum(idx + reach + 1 - lo, np.asarray(mask.shape))
        hits = np.flatnonzero(np.all(b_all > a_all, axis=1))
        if not len(hits):
            return mask
        near = np.zeros(mask.shape, bool)
        for a, b in zip(a_all[hits], b_all[hits], strict=True):
            near[a[0]:b[0], a[1]:b[1], a[2]:b[2]] = True
        sub = np.argwhere(mask & near)
        if len(sub):
            centres = np.asarray(self.vmap.index_to_world(sub + lo))
            bad = sub[self.hazards.too_close(centres)]
            mask[bad[:, 0], bad[:, 1], bad[:, 2]] = False
        return mask


@dataclass
class MissionContext:
    scene: Scene
    config: MissionConfig
    sensor: ToFSensor
    drone: Drone
    vmap: VoxelMap
    frontiers: FrontierTracker
    regions: RegionTracker
    planner: MotionPlanner
    hazards: HazardMemory
    reasoner: Reasoner
    clock: SimClock
    nav: NavContext
    home: np.ndarray
    graph: SemanticGraph | None = None
    surfaces: SurfaceMemory | None = None  # which voxels ever held a return (wall skin; see usable_clusters)
    abort_event: threading.Event = field(default_factory=threading.Event)
    recall_event: threading.Event = field(default_factory=threading.Event)
    returning: bool = False
    trajectory: list[tuple[float, float, float, float]] = field(default_factory=list)
    explored: set[str] = field(default_factory=set)
    explore_calls: Counter = field(default_factory=Counter)
    goal_failures: Counter = field(default_factory=Counter)
    visited_goals: list[np.ndarray] = field(default_factory=list)
    regions_key: tuple = ()
    banned_goals: list[np.ndarray] = field(default_factory=list)
    entrance_seen_from: dict[str, float] = field(default_factory=dict)
    scan_origins: list[np.ndarray] = field(default_factory=list)  # where the drone scanned, 0.25 m apart
    _origins_tree: cKDTree | None = field(default=None, repr=False)
    current_region: str | None = None
    phase: str = "starting"
    reasoning_time_s: float = 0.0
    region_time_s: float = 0.0
    unreachable: set[str] = field(default_factory=set)
    flown_regions: set[str] = field(default_factory=set)  # regions the drone has been in (routes home)
    battery_refusals: int = 0  # goals CheckPower refused: what is left may be out of reach, not done
    left_hazardous: set[str] = field(default_factory=set)  # Explore ended on a hazard sensed inside
    beyond_battery: dict[str, tuple[float, float]] = field(default_factory=dict)  # see knowledge_sync
    inspections: Counter = field(default_factory=Counter)
    decisions: int = 0
    last_decision: dict[str, Any] | None = None
    steps: int = 0

    def checkpoint(self) -> None:
        """A step boundary: hand the operator's requests to the mission."""
        if self.abort_event.is_set():
            raise MissionStop("abort")
        if self.recall_event.is_set() and not self.returning:
            raise MissionStop("recall")
        self.steps += 1
        if self.steps > self.config.max_steps:
            raise MissionStop("steps")

    def should_abort_navigation(self) -> bool:
        return self.abort_event.is_set() or (self.recall_event.is_set() and not self.returning)

    def think(self, compute_s: float) -> None:
        """The drone hovers while it thinks: the clock and the battery pay the think time."""
        seconds = self.config.think_time_s if self.config.think_time_s is not None else compute_s
        if seconds > 0:
            self.drone.hover(seconds)
            self.clock.advance(seconds)

    def on_scan(self, scan: Any, update: Any) -> list:
        """ExpandMap's hook: what the scan sensed of hazards goes into the hazard memory (the no-fly
        zones the planner's validity and CheckCollision see from the next check on); its returns mark
        the voxels of the walls' skin (frontiers there are not openings)."""
        if self.surfaces is not None:
            self.surfaces.note_returns(scan.endpoints, scan.hit)
        origin = np.asarray(scan.origin, dtype=np.float64)
        if not self.scan_origins or np.linalg.norm(origin - self.scan_origins[-1]) >= SCAN_ORIGIN_SPACING_M:
            self.scan_origins.append(origin.copy())
            self._origins_tree = None
        if scan.observations:
            added = self.hazards.add(scan.observations)
            if added:
                log.info("sensed %s: %d new hazard cells", ", ".join(sorted({o.value for o in scan.observations})),
                         added)
        return []

    def scan_origins_tree(self) -> cKDTree | None:
        """A k-d tree of the places scanned from (see `on_scan`), rebuilt only when one was added;
        None before the first scan."""
        if self._origins_tree is None and self.scan_origins:
            self._origins_tree = cKDTree(np.asarray(self.scan_origins, dtype=np.float64))
        return self._origins_tree

    def record_pose(self) -> None:
        p = self.drone.position
        self.trajectory.append((self.clock.time_s, float(p[0]), float(p[1]), float(p[2])))


def build_context(scene: Scene, config: MissionConfig) -> MissionContext:
    """Everything a mission needs; the battery is the budget when one is given (Problems 2-4)."""
    robot = scene.robot
    if config.budget_s is not None and config.budget_s < robot.endurance_s:
        robot = replace(robot, endurance_s=float(config.budget_s))
    home = np.asarray(scene.start, dtype=np.float64).copy()
    sensor = ToFSensor(scene, seed=config.seed)
    drone = Drone(home.copy(), robot, home=home.copy())
    vmap = VoxelMap(scene.bounds_min, scene.bounds_max)
    frontiers = FrontierTracker(vmap)
    regions = RegionTracker(vmap, robot.radius_m, scene.sensor.range_m)
    planner = MotionPlanner(vmap, robot.radius_m, planner=config.planner,
                            time_limit_s=config.planning_time_limit_s, seed=config.seed,
                            deterministic=config.think_time_s is not None)
    hazards = HazardMemory(margin_m=max(0.8, robot.radius_m + 0.5))
    planner.validity = HazardAwareValidity(planner.validity, hazards)
    clock = SimClock()
    params = NavParams(reserve_s=config.reserve_s, think_time_s=config.think_time_s, home_coarsen=2)
    nav = NavContext(vmap=vmap, planner=planner, drone=drone, sensor=sensor, clock=clock, home=home,
                     frontiers=frontiers, params=params)
    t0 = time.perf_counter()
    reasoner = Reasoner()
    log.debug("mission context built in %.2f s", time.perf_counter() - t0)
    ctx = MissionContext(scene=scene, config=config, sensor=sensor, drone=drone, vmap=vmap, frontiers=frontiers,
                         regions=regions, planner=planner, hazards=hazards, reasoner=reasoner, clock=clock,
                         nav=nav, home=home, surfaces=SurfaceMemory.for_map(vmap))
    nav.on_map_update = ctx.on_scan
    nav.should_abort = ctx.should_abort_navigation
    return ctx
