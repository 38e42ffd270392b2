"""When a mission may say it is done: completion grounded in the map, for every strategy.

A mission ends `explored` only when its map holds no frontier the drone could reach and see: a
frontier cluster that FindFrontier's filter keeps (no speck, no wall skin, not seen close up, not
flown to already, outside the no-fly zones) and that a viewpoint the drone's clearance can reach
through known free space looks at. Every other frontier left is accounted for, with why it was not
taken (`FrontierReport`), so that a mission's end says how much was left and why.

When a strategy would stop while such frontiers remain (the reasoner has no candidate, the regions
are all explored), the mission goes on with the nearest of them by path length (`sweep_step`), and
the decision says so.
"""

from __future__ import annotations

import math
from collections.abc import Generator
from dataclasses import dataclass, field

import numpy as np

from explorer.common.clock import ComputeKind, compute_time
from explorer.common.events import DecisionEvent, Event
from explorer.common.results import EndReason, NavResult
from explorer.mapping import FrontierCluster
from explorer.mission.frontier_goals import FrontierFate, fate_by_map, is_small, note_failure, note_unaffordable
from explorer.mission.memory import ExplorationMemory
from explorer.mission.network import region_anchor_points, update_regions
from explorer.mission.policy import MissionPolicy
from explorer.mission.progress import FlightGain
from explorer.planning import GeodesicField, NavGoal, NavOutcome, Robot, ValidityChecker, cluster_target, navigate
from explorer.world import WorldModel


@dataclass
class FrontierReport:
    """Every frontier cluster of the map by fate: `voxels` and `clusters` per FrontierFate, the
    clusters themselves (`members`, for scoring what each fate left), and the goals with their path
    length from the drone (metres), nearest first."""

    voxels: dict[FrontierFate, int] = field(default_factory=lambda: dict.fromkeys(FrontierFate, 0))
    clusters: dict[FrontierFate, int] = field(default_factory=lambda: dict.fromkeys(FrontierFate, 0))
    goals: list[tuple[FrontierCluster, float]] = field(default_factory=list)
    members: dict[FrontierFate, list[FrontierCluster]] = field(default_factory=dict)

    def add(self, fate: FrontierFate, cluster: FrontierCluster) -> None:
        self.voxels[fate] += int(cluster.size)
        self.clusters[fate] += 1
        self.members.setdefault(fate, []).append(cluster)

    def voxels_of(self, fate: FrontierFate) -> np.ndarray:
        """(k, 3) int64 map indices of the frontier voxels left with `fate`."""
        parts = [np.asarray(c.voxels, np.int64).reshape(-1, 3) for c in self.members.get(fate, [])]
        return np.concatenate(parts) if parts else np.zeros((0, 3), np.int64)

    @property
    def total_voxels(self) -> int:
        return sum(self.voxels.values())

    def summary(self) -> str:
        """One line: what is left, by fate (e.g. "no frontier left" or "120 voxels: 80 no_fly, 40 small")."""
        if not self.total_voxels:
            return "no frontier left"
        parts = [f"{n} {fate.value}" for fate, n in self.voxels.items() if n]
        return f"{self.total_voxels} frontier voxels left: " + ", ".join(parts)

    def to_dict(self) -> dict[str, dict[str, int]]:
        return {"voxels": {f.value: n for f, n in self.voxels.items()},
                "clusters": {f.value: n for f, n in self.clusters.items()}}


def classify_frontier(world: WorldModel, memory: ExplorationMemory, robot: Robot, policy: MissionPolicy,
                      field: GeodesicField | None = None) -> FrontierReport:
    """Every frontier cluster of the map now, by fate (see FrontierFate). Reachability is a grid field
    over the planner's valid voxels (clearance and no-fly zones) from the drone (`field`, when the
    caller has one of the map as it is now); a cluster it does not reach is out of reach by the
    drone's clearance, or reachable only through a no-fly zone when a field without the zones reaches
    it."""
    report = FrontierReport()
    sensor = robot.sensor.spec
    knowledge = policy.knowledge
    hazards = world.hazards
    pending: list[tuple[FrontierCluster, np.ndarray]] = []
    excluded = world.frontiers.excluded_ids
    for cluster in world.frontiers.clusters:
        fate = fate_by_map(world, memory, cluster, policy.frontiers, sensor, excluded)
        if fate is None:
            pending.append((cluster, cluster_target(cluster, world.vmap)))
        else:
            report.add(fate, cluster)
    if not pending:
        return report
    targets = np.stack([t for _, t in pending])
    field_ = field or drone_field(robot, policy)
    distance = field_.distance_at(targets)
    unreached = ~np.isfinite(distance)
    through_zones = np.zeros(len(pending), bool)
    if unreached.any() and not hazards.empty:
        validity = robot.planner.validity
        base = ValidityChecker(world.vmap, validity.robot_radius_m, validity.safety_margin_m,
                               validity.discretisation_allowance_m)
        free_field = GeodesicField(base, robot.drone.position, coarsen=knowledge.cost_field_coarsen,
                                   snap_radius_m=knowledge.cost_field_snap_m)
        through_zones[unreached] = np.isfinite(free_field.distance_at(targets[unreached]))
    for (cluster, _), d, zone in zip(pending, distance, through_zones, strict=True):
        if np.isfinite(d):
            report.add(FrontierFate.GOAL, cluster)
            report.goals.append((cluster, float(d)))
        else:
            report.add(FrontierFate.NO_FLY if zone else FrontierFate.OUT_OF_REACH, cluster)
    report.goals.sort(key=lambda cd: cd[1])
    return report


def drone_field(robot: Robot, policy: MissionPolicy) -> GeodesicField:
    """The grid field of path lengths from the drone through the planner's valid voxels, as fMinDist's."""
    knowledge = policy.knowledge
    return GeodesicField(robot.planner.validity, robot.drone.position, coarsen=knowledge.cost_field_coarsen,
                         snap_radius_m=knowledge.cost_field_snap_m)


def sweep_step(world: WorldModel, memory: ExplorationMemory, robot: Robot, policy: MissionPolicy,
               report: FrontierReport, why: str, sentence: str | None = None
               ) -> Generator[Event, None, NavResult | None]:
    """The strategy would stop (`why`), but `report` holds goals: fly to the nearest of them by path,
    saying so in a DecisionEvent (its `sentence`, by default what is left and that the drone goes on).
    Returns the flight's result (None: no goal). A goal the planner cannot reach is set aside; one
    CheckPower refuses is banned (the battery only goes down)."""
    if not report.goals:
        return None
    cluster, distance_m = report.goals[0]
    memory.sweeps += 1
    yield DecisionEvent(robot.clock.time_s, formula="sweep", chosen=f"frontier {cluster.id}", explanation={
        "formula": "sweep", "why": why,
        "sentence": sentence or (f"{why}; but {report.clusters[FrontierFate.GOAL]} frontier cluster(s) "
                                 f"({report.voxels[FrontierFate.GOAL]} voxels) remain that the drone can reach "
                                 f"and see: flying to the nearest, {distance_m:.1f} m away"),
        "frontier_left": report.to_dict(),
        "candidates": [{"cluster": int(c.id), "path_m": d, "centroid": np.asarray(c.centroid).tolist()}
                       for c, d in report.goals[:10]]})
    gain = FlightGain(world, robot.clock)
    outcome = yield from navigate(world, robot, NavGoal(region_type=None, clusters=[cluster]))
    note_goal_outcome(world, memory, outcome, cluster, gain.stale(policy.explore))
    return outcome.result


def pick_up_on_the_way(world: WorldModel, memory: ExplorationMemory, robot: Robot, policy: MissionPolicy,
                       ahead: list[str], next_region: str) -> Generator[Event, None, NavResult | None]:
    """Before flying to `next_region`, the first of the regions still `ahead` on a tour: a frontier the
    drone can reach and see that none of those regions holds (left in a region explored before it
    grew, or in one the rules set aside) and that is nearer by path than `next_region` is flown to
    first. Left for later, it is what the final sweep flies back for across the mine. Returns the
    flight's result, or None when there is no such frontier nearer."""
    t0 = compute_time()
    field_ = drone_field(robot, policy)
    held = {c.id for rid in ahead for c in world.regions.frontiers_of(rid)}
    region = world.regions.regions.get(next_region)
    next_m = float(np.min(field_.distance_at(region_anchor_points(world, region)))) if region else math.inf
    report = None
    if _goal_nearer(world, memory, robot, policy, field_, held, next_m):  # the whole report only then
        report = classify_frontier(world, memory, robot, policy, field_)
        report.goals = [(c, d) for c, d in report.goals if c.id not in held]
    robot.think(ComputeKind.REASONING, compute_time() - t0)
    if report is None or not report.goals:
        return None
    distance_m = report.goals[0][1]
    why = f"a frontier no region ahead holds is nearer than {next_region}"
    sentence = (f"on the way to {next_region} ({next_m:.1f} m away): first the frontier {distance_m:.1f} m away "
                f"that none of the regions ahead holds, instead of flying back for it at the end")
    return (yield from sweep_step(world, memory, robot, policy, report, why, sentence))


def _goal_nearer(world: WorldModel, memory: ExplorationMemory, robot: Robot, policy: MissionPolicy,
                 field: GeodesicField, held: set[int], limit_m: float) -> bool:
    """Whether some frontier goal (as classify_frontier would call it) outside `held` lies nearer than
    `limit_m` by `field`: the cheap tests and the path length first, the costly ones (wall skin, seen
    close up) only for the clusters near enough, nearest first, up to the first goal. At most
    decisions there is none, and classifying the whole map's frontier at every decision took `tour`'s
    thinking from 1.9 to 4.1 % of a large mine's mission."""
    excluded = world.frontiers.excluded_ids
    near = [c for c in world.frontiers.clusters
            if c.id not in held and c.id not in excluded and not is_small(c, policy.frontiers)]
    if not near:
        return False
    targets = np.stack([cluster_target(c, world.vmap) for c in near])
    distance = field.distance_at(targets)
    sensor = robot.sensor.spec
    return any(fate_by_map(world, memory, near[i], policy.frontiers, sensor, excluded, targets[i]) is None
               for i in np.argsort(distance, kind="stable") if np.isfinite(distance[i]) and distance[i] < limit_m)


def complete_exploration(world: WorldModel, memory: ExplorationMemory, robot: Robot, policy: MissionPolicy,
                         why: str = "the strategy found nothing more to explore"
                         ) -> Generator[Event, None, EndReason]:
    """After a strategy has stopped: sweep the frontiers it left that the drone can reach and see, the
    nearest first, until none is left (EXPLORED) or the battery refuses them (BUDGET). Every strategy
    ends through this, so `explored` always means the same thing."""
    refusals = 0
    while True:
        robot.commands.checkpoint()
        report = classify_frontier(world, memory, robot, policy)
        result = yield from sweep_step(world, memory, robot, policy, report, why)
        if result is None:
            return EndReason.EXPLORED
        if result is NavResult.ABORTED:
            robot.commands.abort_now()
        refusals += result is NavResult.BATTERY_LIMIT
        if refusals >= policy.explore.max_battery_refusals:
            return EndReason.BUDGET
        yield from update_regions(world, memory, robot, policy.knowledge, charge=False)


def note_goal_outcome(world: WorldModel, memory: ExplorationMemory, outcome: NavOutcome,
                      cluster: FrontierCluster, stale: bool) -> None:
    """What a flight to a frontier goal taught: visited (banned when `stale`), set aside, or unaffordable."""
    if outcome.result is NavResult.EXECUTED:
        memory.goals.note_visit(outcome, stale)
    elif outcome.result is NavResult.PATH_NOT_FOUND:
        note_failure(world, memory, outcome, [cluster])
    elif outcome.result is NavResult.BATTERY_LIMIT:
        note_unaffordable(memory, outcome)
