"""Explore (Algorithm 2 of the paper): explore the current region until no frontier is left in it.

FindFrontier gives the region's frontier clusters (kept incrementally by the FrontierTracker inside
the bounding box of each change), Navigate flies to the goal SetGoal picks for the region's type,
NewEntry adds the regions whose entrances the flight discovered (AddNode, AddEdge), PathNotFound
excludes the frontier, BatteryLimit ends the exploration, and RegionExplored / UpdateGraph mark the
region explored.
"""

from __future__ import annotations

from collections.abc import Generator

import numpy as np

from explorer.common.events import Event, RegionEvent, StatusEvent
from explorer.common.results import ExploreResult, NavResult
from explorer.log import get_logger
from explorer.mapping import FrontierCluster
from explorer.mission.context import MissionContext, MissionStop
from explorer.mission.knowledge_sync import region_dict, sensed_hazardous, update_regions
from explorer.planning import NavGoal, NavOutcome, navigate

log = get_logger(__name__)

MAX_GOALS_PER_REGION = 40
MAX_BATTERY_REFUSALS = 3
# RegionExplored by diminishing returns: a flight is stale when the unknown space it turned into known
# (free or occupied) space in the drone's own map is less than MIN_GAIN_M3 or less than MIN_RATE_M3_S
# per second it took. A flight into a real opening turns tens to hundreds of m3 into known space (about
# 4 m3/s on average over a whole mine mission); what is left when STALE_FLIGHTS flights in a row are
# stale are frontiers the sensor cannot resolve from where the drone can fly (voxels straddling a rough
# wall, blind cones, range-noise specks), which cost a flight each for a few litres.
# A whole mission (or, for `semantic`, a run of regions) is over by the same test only after
# MISSION_STALE_FLIGHTS stale flights in a row and MISSION_STALL_S seconds: far frontiers may remain
# when the near ones stopped paying. (Six flights were too many once frontiers seen close up are no
# goals: the last ones are far, and `frontier` flew 40-48 s each for about 1 m3 for another 100 s.)
STALE_FLIGHTS = 3
MIN_GAIN_M3 = 0.5
MIN_RATE_M3_S = 0.5
MISSION_STALE_FLIGHTS = 3
MISSION_STALL_S = 60.0
# Explore also calls a region done when its last STALE_FLIGHTS flights together gained less than
# REGION_WINDOW_RATE_M3_S per second of flight (a third of a mission's average): a chamber's last
# corners trickle in a few m3 a flight, each flight just above the stale line.
REGION_WINDOW_RATE_M3_S = 1.5
# When the flights around the drone stopped paying, a frontier patch of at least OPENING_MIN_VOXELS (about
# 5 m2 at 0.2 m, half a tunnel's cross-section) still left in the region is an opening, not a leftover:
# Explore then goes on with such patches only, once (a chamber's far side held 5 % of the mine).
OPENING_MIN_VOXELS = 120
BANNED_GOAL_RADIUS_M = 1.5
# A small frontier patch facing straight up or down is a pocket of floor or ceiling the camera's
# vertical field of view has not covered yet (right under a hover point); it is seen as soon as the
# drone flies on, and chasing it costs a flight for a few litres of volume.
POCKET_MAX_VOXELS = 40
POCKET_MIN_VERTICAL = 0.8
# Any frontier patch smaller than this (0.16 m2 at 0.2 m) is a speck between wall returns, not an opening.
SPECK_MAX_VOXELS = 20
# A frontier the camera had in its field of view from closer than this and that is still a frontier is
# one the sensor cannot resolve from the flyable space around it (a voxel at a grazing angle, a gap
# behind a ledge): at 1 degree a ray every 3.5 cm at 2 m resolves any 0.2 m voxel in open view. Flights
# to such patches gained 0.1-1.2 m3 each in problem-4 traces, while every frontier worth a flight (20-140
# m3) had been seen from 2.3 m or farther.
SEEN_CLOSE_M = 2.0
# A patch smaller than an opening (OPENING_MIN_VOXELS) is a leftover already when seen from within
# SMALL_SEEN_CLOSE_M: in budget-120 traces, flights to 21-62 voxel patches seen from 2.0-2.5 m gained
# 0.1-0.8 m3 each for 3-20 s of flight (a branch's SetGoal sends the drone to the farthest one).
SMALL_SEEN_CLOSE_M = 3.0
# phi2 ranks the robot's neighbours by fMinDist less what their open frontier is worth: 0.1 m of flight
# per frontier voxel (a 3 m tunnel's cross-section, ~200 voxels, is worth 20 m: the camera sees 10 m
# down it and the drone need not fly there and back). With distance alone the drone took the east
# branch 0.6 m nearer before the chamber tunnel (796 voxels against 470) and reached the chamber when
# the battery had to take it home. Measured, semantic, 5 seeds, medians, worth 0 / 0.05 / 0.1 m per
# voxel: problem-2 coverage 0.76 / 0.83 / 0.83, problem-3 0.56 / 0.71 / 0.71, problem-4 0.35 / 0.35 /
# 0.35, problem-1 time 208 / 224 / 204 s.
FRONTIER_WORTH_M_PER_VOXEL = 0.1


def known_volume_m3(ctx: MissionContext) -> float:
    """Observed volume of the drone's map; range noise flips voxels between free and occupied, so the
    gain of a flight is measured on free + occupied, which only grows when unknown space is seen."""
    return ctx.vmap.free_volume_m3 + ctx.vmap.occupied_volume_m3


class ProgressWatch:
    """Tells when exploring has stopped paying: see STALE_FLIGHTS, MIN_GAIN_M3 and MIN_RATE_M3_S. The
    same test serves every strategy (per region and per mission for `semantic`, per mission otherwise)."""

    def __init__(self, ctx: MissionContext, stale_flights: int = STALE_FLIGHTS, stall_s: float = 0.0,
                 window_rate_m3_s: float = 0.0) -> None:
        self.ctx = ctx
        self.stale_flights = stale_flights
        self.stall_s = stall_s
        self.window_rate_m3_s = window_rate_m3_s
        self.recent: list[tuple[float, float]] = []  # (gain m3, seconds) of the last stale_flights flights
        self.volume_m3 = known_volume_m3(ctx)
        self.since_s = ctx.clock.time_s
        self.last_gain_s = ctx.clock.time_s
        self.flights = 0

    @classmethod
    def for_mission(cls, ctx: MissionContext) -> ProgressWatch:
        return cls(ctx, MISSION_STALE_FLIGHTS, MISSION_STALL_S)

    def observe(self) -> float:
        """After a flight: counts it as stale or not; returns its gain, m3."""
        volume, now = known_volume_m3(self.ctx), self.ctx.clock.time_s
        gain = volume - self.volume_m3
        self.recent = [*self.recent, (gain, now - self.since_s)][-self.stale_flights:]
        if gain >= max(MIN_GAIN_M3, MIN_RATE_M3_S * (now - self.since_s)):
            self.flights, self.last_gain_s = 0, now
        else:
            self.flights += 1
        self.volume_m3, self.since_s = volume, now
        return gain

    @property
    def stalled(self) -> bool:
        if self.window_rate_m3_s > 0 and len(self.recent) >= self.stale_flights:
            gain, seconds = (sum(v) for v in zip(*self.recent, strict=True))
            if gain < self.window_rate_m3_s * seconds:
                return True
        return self.flights >= self.stale_flights and self.ctx.clock.time_s - self.last_gain_s >= self.stall_s


def usable_clusters(ctx: MissionContext, clusters: list[FrontierCluster]) -> list[FrontierCluster]:
    """FindFrontier's filter: frontiers the drone may go to. Not excluded (PathNotFound), not a floor
    or ceiling pocket, not the skin of a rough wall (explorer/mapping/frontier_surface.py), not one the
    camera already had in view close up (`seen_close_up`), not inside a no-fly zone of a sensed
    hazard, not at a banned goal."""
    excluded = ctx.frontiers.excluded_ids
    out = []
    for c in clusters:
        if c.id in excluded:
            continue
        if c.size <= SPECK_MAX_VOXELS:
            continue
        if c.size <= POCKET_MAX_VOXELS and abs(float(np.asarray(c.direction)[2])) >= POCKET_MIN_VERTICAL:
            continue
        if ctx.surfaces is not None and ctx.surfaces.is_skin(c):
            continue
        centroid = np.asarray(c.centroid, dtype=np.float64)
        if seen_close_up(ctx, centroid, SEEN_CLOSE_M if c.size >= OPENING_MIN_VOXELS else SMALL_SEEN_CLOSE_M):
            continue
        if not ctx.hazards.empty and ctx.hazards.too_close(centroid[None], ctx.hazards.margin_m + 0.5)[0]:
            continue
        if any(np.linalg.norm(centroid - b) < BANNED_GOAL_RADIUS_M for b in ctx.banned_goals):
            continue
        out.append(c)
    return out


def usable_by_region(ctx: MissionContext) -> dict[str, list[FrontierCluster]]:
    """Region id -> its usable frontier clusters, for every region not explored yet (one pass serves
    both what a decision needs: which regions were seen completely, and what the others are worth)."""
    return {rid: usable_clusters(ctx, ctx.regions.frontiers_of(rid))
            for rid in ctx.regions.regions if rid not in ctx.explored}


def frontier_worth_m(usable: dict[str, list[FrontierCluster]]) -> dict[str, float]:
    """Region id -> what its usable frontier is worth, metres of flight (FRONTIER_WORTH_M_PER_VOXEL per
    voxel), for the regions of `usable` (usable_by_region) that have any: the worth/2 facts phi2 ranks
    neighbours with. (A region marked explored since has none: that is why it was marked.)"""
    return {rid: FRONTIER_WORTH_M_PER_VOXEL * sum(c.size for c in clusters)
            for rid, clusters in usable.items() if clusters}


def seen_close_up(ctx: MissionContext, point: np.ndarray, radius_m: float = SEEN_CLOSE_M) -> bool:
    """Whether the drone scanned from within `radius_m` of `point` ((3,) metres) with `point` inside
    the camera's vertical field of view (see SEEN_CLOSE_M): a frontier there that is still a frontier
    is not worth a flight. Straight above or below a scan origin does not count (the camera's blind
    cones)."""
    tree = ctx.scan_origins_tree()
    if tree is None:
        return False
    near = tree.query_ball_point(point, radius_m)
    if not near:
        return False
    offsets = point - tree.data[near]
    half_fov = np.radians(ctx.scene.sensor.v_fov_deg / 2.0)
    horizontal = np.hypot(offsets[:, 0], offsets[:, 1])
    return bool(np.any(np.abs(offsets[:, 2]) <= np.tan(half_fov) * horizontal))


def goal_key(target: np.ndarray) -> tuple[int, int, int]:
    """Goals are counted per cell of BANNED_GOAL_RADIUS_M, so that a frontier that persists in the
    same place counts as the same goal."""
    x, y, z = (int(v) for v in np.round(np.asarray(target, dtype=np.float64) / BANNED_GOAL_RADIUS_M))
    return x, y, z


def note_visit(ctx: MissionContext, outcome: NavOutcome) -> None:
    """A frontier the drone was sent to twice and that is still there cannot be seen from where the
    drone can fly (a floor pocket, a sensor blind cone, a speck that comes back with the range noise):
    banned, so the drone never oscillates. Two goals within BANNED_GOAL_RADIUS_M are the same goal."""
    goal = outcome.goal
    if goal is None or goal.cluster_id is None:
        return
    target = np.asarray(goal.target, dtype=np.float64)
    if any(np.linalg.norm(target - v) < BANNED_GOAL_RADIUS_M for v in ctx.visited_goals):
        ctx.banned_goals.append(target)
    ctx.visited_goals.append(target)


def note_unaffordable(ctx: MissionContext, outcome: NavOutcome) -> bool:
    """CheckPower refused this goal: never try it again (the battery only goes down). Returns whether
    there was a frontier goal to set aside (False: nothing else to try)."""
    ctx.battery_refusals += 1
    goal = outcome.goal
    if goal is None or goal.cluster_id is None:
        return False
    ctx.banned_goals.append(np.asarray(goal.target, dtype=np.float64))
    return True


def note_failure(ctx: MissionContext, outcome: NavOutcome, clusters: list[FrontierCluster]) -> None:
    """PathNotFound: exclude the frontier (until the map around it changes); a goal that fails twice
    is banned for the rest of the mission, so the drone never oscillates between two failing goals."""
    goal = outcome.goal
    if goal is not None and goal.cluster_id is not None:
        ctx.frontiers.exclude(goal.cluster_id)
        key = goal_key(goal.target)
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
    attempts = 0  # flights asked for in this Explore
    refused = 0
    watch = ProgressWatch(ctx, window_rate_m3_s=REGION_WINDOW_RATE_M3_S)
    openings_only = False
    for _ in range(MAX_GOALS_PER_REGION):
        ctx.checkpoint()
        yield from update_regions(ctx)
        if region_id not in ctx.regions.regions:  # merged into an older region (a loop closed)
            log.info("%s merged into another region while exploring it", region_id)
            break
        frontier_clusters = usable_clusters(ctx, ctx.regions.frontiers_of(region_id))
        if openings_only:
            frontier_clusters = [c for c in frontier_clusters if c.size >= OPENING_MIN_VOXELS]
        if not frontier_clusters:
            break
        region = ctx.regions.regions[region_id]
        attempts += 1
        outcome = yield from navigate(ctx.nav, NavGoal(region_type=region.type, region_id=region_id,
                                                       clusters=frontier_clusters))
        if outcome.result is NavResult.EXECUTED:
            reached = True
            note_visit(ctx, outcome)
            watch.observe()
            if watch.stalled:
                if openings_only or not any(c.size >= OPENING_MIN_VOXELS for c in frontier_clusters):
                    log.info("%s: %d flights without new space; explored", region_id, watch.flights)
                    break
                openings_only = True  # see OPENING_MIN_VOXELS
                watch = ProgressWatch(ctx, window_rate_m3_s=REGION_WINDOW_RATE_M3_S)
            continue
        if outcome.result is NavResult.PATH_NOT_FOUND:
            note_failure(ctx, outcome, frontier_clusters)
            continue
        if outcome.result is NavResult.ABORTED:
            ctx.checkpoint()
            raise MissionStop("abort")
        # BatteryLimit: this goal cannot be afforded with the way home; a nearer one may still be.
        refused += 1
        if refused >= MAX_BATTERY_REFUSALS or not note_unaffordable(ctx, outcome):
            return ExploreResult.BATTERY_LIMIT
    if sensed_hazardous(ctx, region_id):  # phi1 rejects it from now on, for what the sensors found
        log.info("%s: hazard sensed in it; not marked explored", region_id)
        ctx.left_hazardous.add(region_id)  # never explored again; see knowledge_sync.left_reason
        return ExploreResult.HAZARDOUS
    # Not reached: unreachable when its frontiers were tried and none could be flown to. A known region
    # with no usable frontier from the start was seen whole from its entrance (the camera sees 10 m):
    # explored, as mark_seen_regions would mark it at the next decision (it was reported "given up").
    region_now = ctx.regions.regions.get(region_id)
    if not reached and region_now is not None and (attempts or not region_now.known):
        ctx.unreachable.add(region_id)
        return ExploreResult.UNREACHABLE
    yield from mark_explored(ctx, region_id)
    return ExploreResult.EXPLORED


def mark_seen_regions(ctx: MissionContext,
                      usable: dict[str, list[FrontierCluster]]) -> Generator[Event, None, None]:
    """RegionExplored for the known regions that have no usable frontier left: the sensor saw all of
    them from elsewhere (a 10 m camera sees a short dead end or a chamber's far side from its
    entrance), so there is nothing to fly there for. Regions with a sensed hazard keep that as their
    reason (phi1 rejects them for it). `usable`: usable_by_region(ctx), as it is now."""
    if ctx.graph is None:
        return
    for rid, node in ctx.graph.regions.items():
        region = ctx.regions.regions.get(rid)
        if (node.explored or region is None or not region.known or rid in ctx.explored
                or sensed_hazardous(ctx, rid) or usable.get(rid)):
            continue
        yield from mark_explored(ctx, rid)


def mark_explored(ctx: MissionContext, region_id: str) -> Generator[Event, None, None]:
    """RegionExplored -> UpdateGraph(exp(rgn, explored))."""
    if region_id not in ctx.regions.regions:
        return
    ctx.explored.add(region_id)
    if ctx.graph is not None and region_id in ctx.graph.regions:
        ctx.graph.set_explored(region_id, ctx.clock.time_s)
        yield RegionEvent(ctx.clock.time_s, change="explored", region=region_dict(ctx, ctx.graph.regions[region_id]))
