"""Explore (Algorithm 2 of the paper): explore the current region until no frontier is left in it.

FindFrontier gives the region's frontier clusters (kept incrementally by the FrontierTracker inside
the bounding box of each change, filtered by `frontier_goals.usable_clusters`), Navigate flies to the
goal SetGoal picks for the region's type, NewEntry adds the regions whose entrances the flight
discovered (AddNode, AddEdge), PathNotFound excludes the frontier, BatteryLimit ends the exploration,
and RegionExplored / UpdateGraph mark the region explored.

What Explore reads and changes: the world model (map, frontiers, regions, graph), the exploration
memory (explored, unreachable, left at a hazard, goals), and the robot (it flies).
"""

from __future__ import annotations

from collections.abc import Generator

from explorer.common.events import Event, RegionEvent, StatusEvent
from explorer.common.results import ExploreResult, NavResult, Phase
from explorer.log import get_logger
from explorer.mapping import FrontierCluster
from explorer.mission.frontier_goals import note_failure, note_unaffordable, usable_clusters
from explorer.mission.memory import ExplorationMemory
from explorer.mission.network import region_dict, sensed_hazardous, update_regions
from explorer.mission.policy import MissionPolicy
from explorer.mission.progress import FlightGain
from explorer.planning import NavGoal, Robot, navigate
from explorer.world import WorldModel

log = get_logger(__name__)


def explore(world: WorldModel, memory: ExplorationMemory, robot: Robot, region_id: str,
            policy: MissionPolicy) -> Generator[Event, None, ExploreResult]:
    """Algorithm 2 for `region_id`; yields the mission events, returns how the region was left."""
    memory.explore_calls[region_id] += 1
    yield StatusEvent(robot.clock.time_s, phase=Phase.EXPLORING, message=f"exploring {region_id}",
                      current_region=region_id)
    reached = world.regions.region_at(robot.drone.position) == region_id
    attempts = 0  # flights asked for in this Explore
    refused = 0
    params, filters = policy.explore, policy.frontiers
    sensor = robot.sensor.spec
    for _ in range(params.max_goals_per_region):
        robot.commands.checkpoint()
        yield from update_regions(world, memory, robot, policy.knowledge)
        if region_id not in world.regions.regions:  # merged into an older region (a loop closed)
            log.info("%s merged into another region while exploring it", region_id)
            break
        frontier_clusters = usable_clusters(world, memory, world.regions.frontiers_of(region_id), filters, sensor)
        if not frontier_clusters:
            break
        region = world.regions.regions[region_id]
        attempts += 1
        gain = FlightGain(world, robot.clock)
        outcome = yield from navigate(world, robot, NavGoal(region_type=region.type, region_id=region_id,
                                                            clusters=frontier_clusters))
        if outcome.result is NavResult.EXECUTED:
            reached = True
            memory.goals.note_visit(outcome, stale=gain.stale(params))
            continue
        if outcome.result is NavResult.PATH_NOT_FOUND:
            note_failure(world, memory, outcome, frontier_clusters)
            continue
        if outcome.result is NavResult.ABORTED:
            robot.commands.abort_now()
        # BatteryLimit: this goal cannot be afforded with the way home; a nearer one may still be.
        refused += 1
        if refused >= params.max_battery_refusals or not note_unaffordable(memory, outcome):
            return ExploreResult.BATTERY_LIMIT
    if sensed_hazardous(world, region_id):  # phi1 rejects it from now on, for what the sensors found
        log.info("%s: hazard sensed in it; not marked explored", region_id)
        memory.left_hazardous.add(region_id)  # never explored again; see network.left_reason
        return ExploreResult.HAZARDOUS
    # Not reached: unreachable when its frontiers were tried and none could be flown to. A known region
    # with no usable frontier from the start was seen whole from its entrance (the camera sees 10 m):
    # explored, as mark_seen_regions would mark it at the next decision.
    region_now = world.regions.regions.get(region_id)
    if not reached and region_now is not None and (attempts or not region_now.known):
        memory.unreachable.add(region_id)
        return ExploreResult.UNREACHABLE
    yield from mark_explored(world, memory, robot, region_id)
    return ExploreResult.EXPLORED


def mark_seen_regions(world: WorldModel, memory: ExplorationMemory, robot: Robot,
                      usable: dict[str, list[FrontierCluster]]) -> Generator[Event, None, None]:
    """RegionExplored for the regions that have no usable frontier left: the sensor saw all of them
    from elsewhere (a 10 m camera sees a short dead end or a chamber's far side from its entrance),
    or what still looked out of a region known only by its opening was resolved or set aside since,
    so there is nothing to fly there for. Regions with a sensed hazard keep that as their reason (phi1
    rejects them for it). `usable`: usable_by_region, as it is now."""
    if world.graph is None:
        return
    for rid, node in world.graph.regions.items():
        region = world.regions.regions.get(rid)
        if (node.explored or region is None or rid in memory.explored
                or sensed_hazardous(world, rid) or usable.get(rid)):
            continue
        yield from mark_explored(world, memory, robot, rid)


def mark_explored(world: WorldModel, memory: ExplorationMemory, robot: Robot,
                  region_id: str) -> Generator[Event, None, None]:
    """RegionExplored -> UpdateGraph(exp(rgn, explored))."""
    if region_id not in world.regions.regions:
        return
    memory.explored.add(region_id)
    if world.graph is not None and region_id in world.graph.regions:
        world.graph.set_explored(region_id, robot.clock.time_s)
        yield RegionEvent(robot.clock.time_s, change="explored",
                          region=region_dict(world, world.graph.regions[region_id]))
