"""The high-level reasoner (Algorithm 3 of the paper) and the way home (BestRgnHome, GoHome).

FusePC / GetInitMap: the first 360 degree scans at the start; InitGraph: the start region. Then, while
the mission is on: Explore the current region; when it is explored, NextBestRgn (phi2, else phi3)
picks the next region and Navigate takes the drone to its entrance; when nothing is left, or the
battery says so, BestRgnHome (phi4) gives the cheapest chain of regions home and GoHome flies it.
"""

from __future__ import annotations

from collections.abc import Generator

import numpy as np

from explorer.common.clock import compute_time
from explorer.common.events import DecisionEvent, Event, StatusEvent
from explorer.common.results import ExploreResult, NavResult
from explorer.knowledge import Decision
from explorer.log import get_logger
from explorer.mapping.region_types import RegionType
from explorer.mission.context import MissionContext, MissionStop
from explorer.mission.explore import (
    MAX_BATTERY_REFUSALS,
    ProgressWatch,
    explore,
    frontier_worth_m,
    mark_seen_regions,
    note_failure,
    note_visit,
    usable_by_region,
    usable_clusters,
)
from explorer.mission.knowledge_sync import locate_robot, region_anchor_points, region_costs, update_regions
from explorer.planning import NavGoal, NavParams, navigate
from explorer.planning.navigate import expand_map, parts_from_here

log = get_logger(__name__)


def initial_scans(ctx: MissionContext) -> Generator[Event, None, None]:
    """FusePC + GetInitMap: scan at the start (the camera sees 360 degrees at once)."""
    yield from expand_map(ctx.nav)


def decide(ctx: MissionContext, home: bool = False) -> Generator[Event, None, Decision]:
    """NextBestRgn (or BestRgnHome when `home`) on the graph as it is now; yields the DecisionEvent."""
    t0 = compute_time()
    assert ctx.graph is not None
    usable = usable_by_region(ctx) if not home else {}
    if not home:
        yield from mark_seen_regions(ctx, usable)
    costs = region_costs(ctx)
    if not home:
        costs.frontier_worth_m = frontier_worth_m(usable)
    decision = (ctx.reasoner.best_region_home(ctx.graph, costs) if home
                else ctx.reasoner.next_best_region(ctx.graph, costs))
    ctx.graph.set_derived(decision.derived)
    elapsed = compute_time() - t0
    ctx.reasoning_time_s += elapsed
    ctx.decisions += 1
    ctx.think(elapsed)
    ctx.last_decision = decision.to_dict()
    yield DecisionEvent(ctx.clock.time_s, formula=decision.formula, chosen=decision.chosen,
                        route=list(decision.route), explanation=ctx.last_decision)
    return decision


def go_to_region(ctx: MissionContext, region_id: str) -> Generator[Event, None, NavResult]:
    """Navigate to the chosen region. A region the map already holds with frontiers the drone may go to
    is flown into directly, to the goal SetGoal picks for its type (the first flight Explore would make
    after a stop at the entrance: one planner call instead of two); a region known only by its entrance
    is flown to the entrance (SetGoal for an entry: its middle), from where the camera sees into it."""
    region = ctx.regions.regions[region_id]
    clusters = ctx.regions.frontiers_of(region_id)
    usable = usable_clusters(ctx, clusters) if region.known else []
    entrance = None
    if region.entrance_ids:
        entrances = [ctx.regions.entrances[e] for e in region.entrance_ids if e in ctx.regions.entrances]
        if entrances:
            entrance = min(entrances, key=lambda e: float(np.linalg.norm(e.position - ctx.drone.position)))
    if region.known and (usable or entrance is None):
        if not usable:
            return NavResult.EXECUTED
        goal = NavGoal(region_type=region.type, clusters=usable, region_id=region_id)
    else:
        goal = NavGoal(region_type=RegionType.ENTRY, clusters=clusters, entrance=entrance, region_id=region_id)
    ctx.phase = "navigating"
    yield StatusEvent(ctx.clock.time_s, phase="navigating", message=f"to {region_id}", current_region=region_id)
    outcome = yield from navigate(ctx.nav, goal)
    if outcome.result is NavResult.EXECUTED and goal.region_type is not RegionType.ENTRY:
        note_visit(ctx, outcome)
    if outcome.result is NavResult.PATH_NOT_FOUND:
        note_failure(ctx, outcome, usable or clusters)
    return outcome.result


_LEFT_BECAUSE = {ExploreResult.UNREACHABLE: "no frontier of it can be reached; given up",
                 ExploreResult.HAZARDOUS: "hazard sensed in it; the rest of it stays out of bounds"}


def semantic_strategy(ctx: MissionContext) -> Generator[Event, None, str]:
    """Algorithm 3 with Explore (Algorithm 2); returns the reason exploration ended."""
    yield from initial_scans(ctx)
    yield from update_regions(ctx)  # InitGraph
    if ctx.graph is None:
        return "nothing_reachable"
    region_id = ctx.graph.robot_region
    failures: dict[str, int] = {}
    refusals = 0
    watch = ProgressWatch.for_mission(ctx)
    while True:
        ctx.checkpoint()
        if region_id is not None and region_id in ctx.regions.regions:
            res = yield from explore(ctx, region_id)
            if res is ExploreResult.BATTERY_LIMIT:
                return "budget"
            if res in _LEFT_BECAUSE:
                yield StatusEvent(ctx.clock.time_s, phase="exploring", message=f"{region_id}: {_LEFT_BECAUSE[res]}")
        yield from update_regions(ctx)
        if region_id is not None:
            # Diminishing returns, as in Explore: regions visited one after another without the map
            # learning anything new are the sensor's blind spots and noise, not unexplored space.
            watch.observe()
            if watch.stalled:
                log.info("%d regions in a row without new space: exploration done", watch.flights)
                return "explored"
        decision = yield from decide(ctx)
        if decision.chosen is None:
            inspected = yield from inspect_unknown_hazards(ctx, decision)
            if inspected == "budget":
                return "budget"
            if inspected == "inspected":
                region_id = None
                continue
            return "explored"
        target = decision.chosen
        result = yield from go_to_region(ctx, target)
        if result is NavResult.ABORTED:
            ctx.checkpoint()
            raise MissionStop("abort")
        if result is not NavResult.EXECUTED:
            refusals += result is NavResult.BATTERY_LIMIT
            if refusals >= MAX_BATTERY_REFUSALS:
                return "budget"
            set_aside(ctx, target, result, failures)
            region_id = None
            continue
        yield from update_regions(ctx)
        region_id = region_to_explore(ctx, target)


def region_to_explore(ctx: MissionContext, target: str) -> str | None:
    """The region to Explore on arrival: the target, or where the drone is when the target merged
    into another region; None (decide again) when Explore ran on that one before (whatever its
    result), so that no region is explored twice."""
    region_id = target if target in ctx.regions.regions else ctx.current_region
    return None if region_id in ctx.explored or ctx.explore_calls[region_id] else region_id


def set_aside(ctx: MissionContext, target: str, result: NavResult, failures: dict[str, int]) -> None:
    """The chosen region could not be reached. BatteryLimit: out of the battery's reach with the way
    home (a nearer one may not be). PathNotFound twice: excluded. Either way the rules then reject it
    as unreachable."""
    if result is NavResult.BATTERY_LIMIT:
        ctx.battery_refusals += 1
        ctx.unreachable.add(target)
        return
    failures[target] = failures.get(target, 0) + 1
    if failures[target] >= 2:
        ctx.unreachable.add(target)
        log.info("%s unreachable twice: given up", target)


def inspectable(decision: Decision) -> list[str]:
    """Regions the rules reject only because a hazard value is still unknown: worth a closer look."""
    out = []
    for rid, reasons in decision.explanation.items():
        rejections = [r for r in reasons if r.startswith("rejected(")]
        if rejections and all(",gas(unknown)" in r or ",vision(unknown)" in r for r in rejections):
            out.append(rid)
    return out


def inspect_unknown_hazards(ctx: MissionContext, decision: Decision) -> Generator[Event, None, str]:
    """The gas detector reads only a few metres: before giving up on a region whose gas (or vision)
    is unknown, fly towards its entrance, without entering, so the sensors can tell. Each region is
    inspected at most twice. Returns "inspected", "none" (nothing to inspect) or "budget"."""
    todo = [rid for rid in inspectable(decision)
            if ctx.inspections[rid] < 2 and rid in ctx.regions.regions and rid not in ctx.unreachable]
    if not todo:
        return "none"
    anchors = {rid: region_anchor_points(ctx, ctx.regions.regions[rid]) for rid in todo}
    rid = min(todo, key=lambda r: float(np.min(np.linalg.norm(anchors[r] - ctx.drone.position, axis=1))))
    ctx.inspections[rid] += 1
    target = anchors[rid][int(np.argmin(np.linalg.norm(anchors[rid] - ctx.drone.position, axis=1)))]
    yield StatusEvent(ctx.clock.time_s, phase="inspecting",
                      message=f"{rid}: hazard values unknown; approaching its entrance to sense them",
                      current_region=ctx.current_region)
    outcome = yield from navigate(ctx.nav, NavGoal.point(target))
    if outcome.result is NavResult.ABORTED:
        ctx.checkpoint()
        raise MissionStop("abort")
    return "budget" if outcome.result is NavResult.BATTERY_LIMIT else "inspected"


def fly_affordable_part(ctx: MissionContext) -> Generator[Event, None, None]:
    """The end of a budget, for every strategy: CheckPower refused the last flights whole, but the
    battery may still afford part of one with the way home and the reserve. Fly the part that ends
    nearest its goal (its frontier comes within the camera's range), planned and power-checked anew
    like any flight; then the drone goes home."""
    parts = parts_from_here(ctx.nav)
    ctx.nav.affordable_parts.clear()
    if not parts or ctx.abort_event.is_set() or ctx.recall_event.is_set():
        return
    part = min(parts, key=lambda p: p.short_of_goal_m)
    yield StatusEvent(ctx.clock.time_s, phase="navigating",
                      message=f"battery left for {part.flown_m:.1f} m towards a goal {part.short_of_goal_m:.1f} m "
                              f"beyond its reach: flying that far before going home",
                      current_region=ctx.current_region)
    outcome = yield from navigate(ctx.nav, NavGoal.point(part.point))
    log.info("affordable part of a refused flight: %s", outcome.result.name)


def go_home(ctx: MissionContext, reason: str) -> Generator[Event, None, bool]:
    """BestRgnHome + GoHome: the cheapest chain of regions home, flown with the motion planner. Falls
    back to the entrances of that chain one by one, then to the flown trajectory in reverse (space
    the drone has already flown through). Returns whether the drone is home."""
    if reason == "budget":
        yield from fly_affordable_part(ctx)
    ctx.returning = True
    ctx.phase = "returning"
    yield StatusEvent(ctx.clock.time_s, phase="returning", message=f"going home ({reason})",
                      current_region=ctx.current_region)
    route_points: list[np.ndarray] = []
    if ctx.graph is not None and ctx.config.strategy == "semantic":
        yield from update_regions(ctx)
        decision = yield from decide(ctx, home=True)
        for rid in decision.route[1:]:
            region = ctx.regions.regions.get(rid)
            if region is None:
                continue
            for e in region.entrance_ids:
                ent = ctx.regions.entrances.get(e)
                if ent is not None and set(ent.regions) & set(decision.route):
                    route_points.append(np.asarray(ent.position))
                    break
    saved = ctx.nav.params
    ctx.nav.params = NavParams(**{**saved.__dict__, "check_power": False, "planning_time_s": 2.0})
    try:
        for attempt in (lambda: [ctx.home], lambda: [*route_points, ctx.home], lambda: _retrace_points(ctx)):
            if ctx.drone.at_home(0.5):
                break
            if ctx.abort_event.is_set():
                return False
            ok = yield from _fly_through(ctx, attempt())
            if ok:
                break
    finally:
        ctx.nav.params = saved
    home = ctx.drone.at_home(0.5)
    ctx.phase = "home" if home else "stranded"
    locate_robot(ctx)
    yield StatusEvent(ctx.clock.time_s, phase=ctx.phase, message="home" if home else "could not reach home",
                      current_region=ctx.current_region)
    return home


def _fly_through(ctx: MissionContext, points: list[np.ndarray]) -> Generator[Event, None, bool]:
    for p in points:
        outcome = yield from navigate(ctx.nav, NavGoal.point(np.asarray(p, dtype=np.float64)))
        if outcome.result is NavResult.ABORTED and ctx.abort_event.is_set():
            return False
        if outcome.result is not NavResult.EXECUTED:
            return False
    return True


def _retrace_points(ctx: MissionContext, spacing_m: float = 3.0) -> list[np.ndarray]:
    """The flown trajectory backwards, thinned to one point every `spacing_m`, ending at home."""
    pts = [np.asarray(p[1:]) for p in reversed(ctx.trajectory)]
    out: list[np.ndarray] = []
    for p in pts:
        if not out or np.linalg.norm(p - out[-1]) >= spacing_m:
            out.append(p)
    out.append(ctx.home)
    return out
