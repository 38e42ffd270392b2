"""Explore (Algorithm 2 of the paper): explore the current region until no frontier is left in it.

FindFrontier gives the region's frontier clusters (kept incrementally by the FrontierTracker inside
the bounding box of each change), Navigate flies to the goal SetGoal picks for the region's type,
NewEntry adds the regions whose entrances the flight discovered (AddNode, AddEdge), PathNotFound
excludes the frontier, BatteryLimit ends the exploration, and RegionExplored / UpdateGraph mark the
region explored.
"""

from __future__ import annotations

from collections.abc import Generator
from enum import Enum

import numpy as np

from explorer.log import get_logger
from explorer.mapping import FrontierCluster
from explorer.mission.context import MissionContext, MissionStop
from explorer.mission.events import Event, RegionEvent, StatusEvent
from explorer.mission.knowledge_sync import region_dict, update_regions
from explorer.planning import NavGoal, NavOutcome, NavResult, navigate

log = get_logger(__name__)

MAX_GOALS_PER_REGION = 60
BANNED_GOAL_RADIUS_M = 1.0


class ExploreResult(Enum):
    EXPLORED = "explored"
    BATTERY_LIMIT = "battery_limit"
    UNREACHABLE = "unreachable"  # none of its frontiers could be reached and the drone is not in it


def usable_clusters(ctx: MissionContext, clusters: list[FrontierCluster]) -> list[FrontierCluster]:
    """FindFrontier's filter: frontiers the drone may go to. Not excluded (PathNotFound), not inside a
    no-fly zone of a sensed hazard, not at a goal that already failed twice."""
    excluded = ctx.frontiers.excluded_ids
    out = []
    for c in clusters:
        if c.id in excluded:
            continue
        centroid = np.asarray(c.centroid, dtype=np.float64)
        if not ctx.hazards.empty and ctx.hazards.too_close(centroid[None], ctx.hazards.margin_m + 0.5)[0]:
            continue
        if any(np.linalg.norm(centroid - b) < BANNED_GOAL_RADIUS_M for b in ctx.banned_goals):
            continue
        out.append(c)
    return out


def note_failure(ctx: MissionContext, outcome: NavOutcome, clusters: list[FrontierCluster]) -> None:
    """PathNotFound: exclude the frontier (until the map around it changes); a goal that fails twice
    is banned for the rest of the mission, so the drone never oscillates between two failing goals."""
    goal = outcome.goal
    if goal is not None and goal.cluster_id is not None:
        ctx.frontiers.exclude(goal.cluster_id)
        target = np.round(np.asarray(goal.target) / BANNED_GOAL_RADIUS_M).astype(int)
        key = tuple(int(v) for v in target)
        ctx.goal_failures[key] += 1
        if ctx.goal_failures[key] >= 2:
            ctx.banned_goals.append(np.asarray(goal.target, dtype=np.float64))
    else:
        for c in clusters:  # no goal could even be set: none of these frontiers is reachable now
            ctx.frontiers.exclude(c.id)


def explore(ctx: MissionContext, region_id: str) -> Generator[Event, None, ExploreResult]:
    """Algorithm 2 for `region_id`; yields the mission events, returns Explored or BatteryLimit."""
    ctx.explore_calls[region_id] += 1
    ctx.phase = "exploring"
    yield StatusEvent(ctx.clock.time_s, phase="exploring", message=f"exploring {region_id}",
                      current_region=region_id)
    reached = ctx.regions.region_at(ctx.drone.position) == region_id
    for _ in range(MAX_GOALS_PER_REGION):
        ctx.checkpoint()
        yield from update_regions(ctx)
        if region_id not in ctx.regions.regions:  # merged into an older region (a loop closed)
            log.info("%s merged into another region while exploring it", region_id)
            break
        frontier_clusters = usable_clusters(ctx, ctx.regions.frontiers_of(region_id))
        if not frontier_clusters:
            break
        region = ctx.regions.regions[region_id]
        outcome = yield from navigate(ctx.nav, NavGoal(region_type=region.type, clusters=frontier_clusters,
                                                       region_id=region_id))
        if outcome.result is NavResult.EXECUTED:
            reached = True
            continue
        if outcome.result is NavResult.PATH_NOT_FOUND:
            note_failure(ctx, outcome, frontier_clusters)
            continue
        if outcome.result is NavResult.ABORTED:
            ctx.checkpoint()
            raise MissionStop("abort")
        return ExploreResult.BATTERY_LIMIT
    if not reached and region_id in ctx.regions.regions:
        ctx.unreachable.add(region_id)
        return ExploreResult.UNREACHABLE
    yield from mark_explored(ctx, region_id)
    return ExploreResult.EXPLORED


def mark_explored(ctx: MissionContext, region_id: str) -> Generator[Event, None, None]:
    """RegionExplored -> UpdateGraph(exp(rgn, explored))."""
    if region_id not in ctx.regions.regions:
        return
    ctx.explored.add(region_id)
    if ctx.graph is not None and region_id in ctx.graph.regions:
        ctx.graph.set_explored(region_id, ctx.clock.time_s)
        yield RegionEvent(ctx.clock.time_s, change="explored", region=region_dict(ctx, ctx.graph.regions[region_id]))
