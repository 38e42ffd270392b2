"""The high-level reasoner (Algorithm 3 of the paper): the `semantic` strategy.

FusePC / GetInitMap: the first 360 degree scans at the start; InitGraph: the start region. Then, while
the mission is on: Explore the current region; when it is explored, NextBestRgn (phi2, else phi3)
picks the next region and Navigate takes the drone to its entrance; when nothing is left, or the
battery says so, the mission goes home (BestRgnHome and GoHome, `explorer.mission.go_home`).
"""

from __future__ import annotations

from collections.abc import Generator
from enum import Enum

import numpy as np

from explorer.common.clock import ComputeKind, compute_time
from explorer.common.events import DecisionEvent, Event, StatusEvent
from explorer.common.results import EndReason, ExploreResult, NavResult, Phase
from explorer.knowledge import Decision, Reasoner, TourPlanner
from explorer.log import get_logger
from explorer.mission.completion import classify_frontier, drone_field, pick_up_on_the_way, sweep_step
from explorer.mission.costs import region_costs
from explorer.mission.explore import explore, mark_seen_regions
from explorer.mission.frontier_goals import frontier_worth_m, note_failure, usable_by_region, usable_clusters
from explorer.mission.memory import ExplorationMemory
from explorer.mission.network import current_region, region_anchor_points, update_regions
from explorer.mission.policy import MissionPolicy
from explorer.mission.progress import FlightGain
from explorer.mission.tour_costs import tour_costs
from explorer.planning import GeodesicField, NavGoal, Robot, expand_map, navigate
from explorer.regions import RegionType
from explorer.world import WorldModel

log = get_logger(__name__)


class Inspection(Enum):
    """What an approach to read an unknown hazard came to."""

    INSPECTED = "inspected"
    NOTHING_TO_INSPECT = "none"
    BUDGET = "budget"


def initial_scans(world: WorldModel, robot: Robot) -> Generator[Event, None, None]:
    """FusePC + GetInitMap: scan at the start (the camera sees 360 degrees at once)."""
    yield from expand_map(world, robot)


def decide(world: WorldModel, memory: ExplorationMemory, robot: Robot, reasoner: Reasoner, policy: MissionPolicy,
           home: bool = False, tour: TourPlanner | None = None) -> Generator[Event, None, Decision]:
    """NextBestRgn (or BestRgnHome when `home`) on the graph as it is now, or, with a `tour` planner,
    the first region of the tour through every candidate; yields the DecisionEvent."""
    t0 = compute_time()
    assert world.graph is not None
    usable = usable_by_region(world, memory, policy.frontiers, robot.sensor.spec) if not home else {}
    if not home:
        yield from mark_seen_regions(world, memory, robot, usable)
    costs = region_costs(world, memory, robot, policy.knowledge)
    if not home:
        costs.frontier_worth_m = frontier_worth_m(usable, policy.knowledge)
    if home:
        decision = reasoner.best_region_home(world.graph, costs)
    elif tour is not None:
        decision = tour.plan(world.graph, costs, tour_costs(world.graph, costs, robot))
    else:
        decision = reasoner.next_best_region(world.graph, costs)
    world.graph.set_derived(decision.derived)
    robot.think(ComputeKind.REASONING, compute_time() - t0)
    memory.decisions += 1
    memory.last_decision = decision.to_dict()
    yield DecisionEvent(robot.clock.time_s, formula=decision.formula, chosen=decision.chosen,
                        route=list(decision.route), explanation=memory.last_decision)
    return decision


def go_to_region(world: WorldModel, memory: ExplorationMemory, robot: Robot, region_id: str,
                 policy: MissionPolicy) -> Generator[Event, None, NavResult]:
    """Navigate to the chosen region. A region the map already holds with frontiers the drone may go to
    is flown into directly, to the goal SetGoal picks for its type (the first flight Explore would make
    after a stop at the entrance: one planner call instead of two); a region known only by its entrance
    is flown to the entrance (SetGoal for an entry: its middle), from where the camera sees into it."""
    region = world.regions.regions[region_id]
    clusters = world.regions.frontiers_of(region_id)
    usable = usable_clusters(world, memory, clusters, policy.frontiers, robot.sensor.spec) \
        if region.known else []
    entrance = None
    if region.entrance_ids:
        entrances = [world.regions.entrances[e] for e in region.entrance_ids if e in world.regions.entrances]
        if entrances:
            entrance = min(entrances, key=lambda e: float(np.linalg.norm(e.position - robot.drone.position)))
    if region.known and (usable or entrance is None):
        if not usable:
            return NavResult.EXECUTED
        goal = NavGoal(region_type=region.type, clusters=usable, region_id=region_id)
    else:
        goal = NavGoal(region_type=RegionType.ENTRY, clusters=clusters, entrance=entrance, region_id=region_id)
    yield StatusEvent(robot.clock.time_s, phase=Phase.NAVIGATING, message=f"to {region_id}",
                      current_region=region_id)
    gain = FlightGain(world, robot.clock)
    outcome = yield from navigate(world, robot, goal)
    if outcome.result is NavResult.EXECUTED and goal.region_type is not RegionType.ENTRY:
        memory.goals.note_visit(outcome, stale=gain.stale(policy.explore))
    if outcome.result is NavResult.PATH_NOT_FOUND:
        note_failure(world, memory, outcome, usable or clusters)
    return outcome.result


_LEFT_BECAUSE = {ExploreResult.UNREACHABLE: "no frontier of it can be reached; given up",
                 ExploreResult.HAZARDOUS: "hazard sensed in it; the rest of it stays out of bounds"}


def semantic_strategy(world: WorldModel, memory: ExplorationMemory, robot: Robot, reasoner: Reasoner,
                      policy: MissionPolicy, tour: TourPlanner | None = None,
                      pick_up: bool = False) -> Generator[Event, None, EndReason]:
    """Algorithm 3 with Explore (Algorithm 2); returns why exploration ended. With a `tour` planner the
    next region is the first of the tour through every candidate (strategy `tour`), planned anew at
    every decision, instead of NextBestRgn's phi2 / phi3. With `pick_up`, a frontier that no region
    on the way holds and that is nearer than the next region is flown to first (`pick_up_on_the_way`)."""
    yield from initial_scans(world, robot)
    yield from update_regions(world, memory, robot, policy.knowledge)  # InitGraph
    if world.graph is None:
        return EndReason.NOTHING_REACHABLE
    region_id = world.graph.robot_region
    failures: dict[str, int] = {}
    refusals = 0
    while True:
        robot.commands.checkpoint()
        if region_id is not None and region_id in world.regions.regions:
            res = yield from explore(world, memory, robot, region_id, policy)
            if res is ExploreResult.BATTERY_LIMIT:
                return EndReason.BUDGET
            if res in _LEFT_BECAUSE:
                yield StatusEvent(robot.clock.time_s, phase=Phase.EXPLORING,
                                  message=f"{region_id}: {_LEFT_BECAUSE[res]}")
        yield from update_regions(world, memory, robot, policy.knowledge)
        decision = yield from decide(world, memory, robot, reasoner, policy, tour=tour)
        flown: EndReason | NavResult | None = None
        if decision.chosen is None:
            flown = yield from _no_candidate(world, memory, robot, decision, policy)
        elif pick_up:
            flown = yield from _pick_up_first(world, memory, robot, policy, decision)
        if isinstance(flown, EndReason):
            return flown
        if flown is not None:  # a flight to a frontier or an inspection instead of a region
            refusals += flown is NavResult.BATTERY_LIMIT
            if refusals >= policy.explore.max_battery_refusals:
                return EndReason.BUDGET
            region_id = None
            continue
        target = decision.chosen
        assert target is not None
        result = yield from go_to_region(world, memory, robot, target, policy)
        if result is NavResult.ABORTED:
            robot.commands.abort_now()
        if result is not NavResult.EXECUTED:
            refusals += result is NavResult.BATTERY_LIMIT
            if refusals >= policy.explore.max_battery_refusals:
                return EndReason.BUDGET
            set_aside(memory, target, result, failures)
            region_id = None
            continue
        yield from update_regions(world, memory, robot, policy.knowledge)
        region_id = region_to_explore(world, memory, target)


def _pick_up_first(world: WorldModel, memory: ExplorationMemory, robot: Robot, policy: MissionPolicy,
                   decision: Decision) -> Generator[Event, None, NavResult | None]:
    """A frontier left behind that is nearer than the decision's region, flown to first
    (`pick_up_on_the_way`; the regions ahead are the decision's route past the drone's region)."""
    assert decision.chosen is not None
    here = world.graph.robot_region if world.graph is not None else None
    ahead = [r for r in decision.route if r != here] or [decision.chosen]
    picked = yield from pick_up_on_the_way(world, memory, robot, policy, ahead, decision.chosen)
    if picked is NavResult.ABORTED:
        robot.commands.abort_now()
    return picked


def _no_candidate(world: WorldModel, memory: ExplorationMemory, robot: Robot, decision: Decision,
                  policy: MissionPolicy) -> Generator[Event, None, EndReason | NavResult]:
    """NextBestRgn found no candidate. Readings are fetched, not assumed: a region rejected only for an
    unknown gas or vision reading is approached first. Then the mission is done only when the map
    holds no frontier left that the drone could reach and see; while one is left, the drone flies to
    the nearest (the decision says so). Returns why exploring ended, or the flight's result."""
    inspected = yield from inspect_unknown_hazards(world, memory, robot, decision, policy)
    if inspected is Inspection.BUDGET:
        return EndReason.BUDGET
    if inspected is Inspection.INSPECTED:
        return NavResult.EXECUTED
    report = classify_frontier(world, memory, robot, policy)
    swept = yield from sweep_step(world, memory, robot, policy, report, "the reasoner has no candidate region")
    if swept is None:
        return EndReason.EXPLORED
    if swept is NavResult.ABORTED:
        robot.commands.abort_now()
    return swept


def region_to_explore(world: WorldModel, memory: ExplorationMemory, target: str) -> str | None:
    """The region to Explore on arrival: the target, or where the drone is when the target merged
    into another region; None (decide again) when Explore ran on that one before (whatever its
    result), so that no region is explored twice."""
    region_id = target if target in world.regions.regions else current_region(world)
    return None if region_id in memory.explored or memory.explore_calls[region_id] else region_id


def set_aside(memory: ExplorationMemory, target: str, result: NavResult, failures: dict[str, int]) -> None:
    """The chosen region could not be reached. BatteryLimit: out of the battery's reach with the way
    home (a nearer one may not be). PathNotFound twice: excluded. Either way the rules then reject it
    as unreachable."""
    if result is NavResult.BATTERY_LIMIT:
        memory.battery_refusals += 1
        memory.unreachable.add(target)
        return
    failures[target] = failures.get(target, 0) + 1
    if failures[target] >= 2:
        memory.unreachable.add(target)
        log.info("%s unreachable twice: given up", target)


def inspectable(decision: Decision) -> list[str]:
    """Regions the rules reject only because a hazard value is still unknown: worth a closer look."""
    return [rid for rid, rejections in decision.rejections.items()
            if rejections and all(r.unknown_reading for r in rejections)]


def nearest_anchor(world: WorldModel, region_ids: list[str], field: GeodesicField) -> tuple[str, np.ndarray]:
    """The region of `region_ids` whose anchor point (an entrance, or its centroid) is nearest the drone
    by path through known free space (`field`, from the drone), and that point; by the straight line
    when the field reaches none (the flight then says why it cannot get there). The straight line
    ranks an entrance beyond a wall as near, however far round the tunnels it is."""
    here = field.source
    options = []
    for rid in region_ids:
        anchors = region_anchor_points(world, world.regions.regions[rid])
        by_path = field.distance_at(anchors)
        straight = np.linalg.norm(anchors - here, axis=1)
        best = int(np.argmin(by_path)) if np.isfinite(by_path).any() else int(np.argmin(straight))
        options.append((float(by_path[best]), float(straight[best]), rid, anchors[best]))
    _, _, rid, point = min(options, key=lambda o: (o[0], o[1]))
    return rid, point


def inspect_unknown_hazards(world: WorldModel, memory: ExplorationMemory, robot: Robot, decision: Decision,
                            policy: MissionPolicy) -> Generator[Event, None, Inspection]:
    """The gas detector reads only a few metres: before giving up on a region whose gas (or vision)
    is unknown, fly towards its entrance, without entering, so the sensors can tell. Each region is
    inspected at most `inspections_per_region` times, the nearest by path first. Inspections come
    before the frontiers left: a region behind an unknown reading may hold a whole branch, a frontier
    left is mostly a crumb."""
    limit = policy.knowledge.inspections_per_region
    todo = [rid for rid in inspectable(decision)
            if memory.inspections[rid] < limit and rid in world.regions.regions and rid not in memory.unreachable]
    if not todo:
        return Inspection.NOTHING_TO_INSPECT
    rid, target = nearest_anchor(world, todo, drone_field(robot, policy))
    memory.inspections[rid] += 1
    yield StatusEvent(robot.clock.time_s, phase=Phase.INSPECTING,
                      message=f"{rid}: hazard values unknown; approaching its entrance to sense them",
                      current_region=current_region(world))
    outcome = yield from navigate(world, robot, NavGoal.point(target))
    if outcome.result is NavResult.ABORTED:
        robot.commands.abort_now()
    if outcome.result is NavResult.PATH_NOT_FOUND:
        yield StatusEvent(robot.clock.time_s, phase=Phase.INSPECTING,
                          message=f"{rid}: could not approach its entrance to sense it ({outcome.message})",
                          current_region=current_region(world))
    return Inspection.BUDGET if outcome.result is NavResult.BATTERY_LIMIT else Inspection.INSPECTED
