"""Navigate (Algorithm 1 of the paper): SetGoal, SetMPQuery, CallMP, CheckPower, then fly the path
configuration by configuration (MoveToConf), fusing a scan at the sensor's rate (ExpandMap) and
checking every remaining configuration against the updated map (CheckCollision); on a conflict the
drone stops and re-plans from where it is (the paper's recursive Navigate call, bounded here).

EvalRgn belongs to the regions engineer (`RegionTracker.eval_region`): the caller passes the region's
type in the `NavGoal`, which keeps this module independent of how regions are found.

`navigate(ctx, goal)` is a generator of mission events whose return value is the `NavOutcome`:

    outcome = yield from navigate(ctx, NavGoal(region_type=RegionType.BRANCH, clusters=clusters))

Expected failures (no goal, goal in unknown/occupied space, start drifted too close to a wall, empty
map, planner timeout, battery) come back as a `NavResult` with a message and a log line.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Generator, Sequence
from dataclasses import dataclass, field, fields
from typing import Any

import numpy as np

from explorer.common.clock import compute_time
from explorer.common.events import (
    Event,
    FrontiersEvent,
    MapUpdateEvent,
    MoveEvent,
    PlanEvent,
    ScanEvent,
    StatusEvent,
)
from explorer.common.results import NavResult
from explorer.log import get_logger
from explorer.planning.geodesic import GeodesicField
from explorer.planning.goal_selection import Goal, set_goal
from explorer.planning.motion_planner import MotionPlanner, PlanResult, set_mp_query
from explorer.planning.power import PowerEstimate, estimate_power
from explorer.planning.validity import FREE, densify, segment_samples

log = get_logger(__name__)


@dataclass
class NavStats:
    """Where the time went (Table I of the paper). Compute times are wall-clock seconds; execution
    and think times are simulated seconds (the drone hovers while it thinks)."""

    frontier_time_s: float = 0.0
    planning_time_s: float = 0.0
    execution_time_s: float = 0.0
    think_time_s: float = 0.0
    geodesic_time_s: float = 0.0
    planner_calls: int = 0
    replans: int = 0
    validity_checks: int = 0
    scans: int = 0

    def add(self, other: NavStats) -> None:
        for f in fields(self):
            setattr(self, f.name, getattr(self, f.name) + getattr(other, f.name))


@dataclass
class NavGoal:
    """Where to go: a region (its type from EvalRgn, its frontier clusters, its entrance) for SetGoal
    to choose the point, or a given `position` (3,) (home, a waypoint of a route)."""

    region_type: Any = None
    clusters: Sequence = ()
    entrance: Any = None
    position: np.ndarray | None = None
    region_id: str | None = None

    @classmethod
    def point(cls, position: np.ndarray) -> NavGoal:
        return cls(position=np.asarray(position, dtype=np.float64).reshape(3))


@dataclass
class NavOutcome:
    """result; goal (None when none could be set); position (3,) where the drone ended; stats of this
    call; flown (k, 3) the configurations actually flown, starting at the start position."""

    result: NavResult
    goal: Goal | None
    position: np.ndarray
    message: str = ""
    stats: NavStats = field(default_factory=NavStats)
    flown: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))

    @property
    def executed(self) -> bool:
        return self.result is NavResult.EXECUTED


# A conflict this close to the goal (the map filled in around a frontier viewpoint) ends the flight where
# the path is still valid instead of re-planning: the camera sees 10 m, a metre short of the viewpoint sees
# the same frontier, and the re-plan would cost a planner call (5 of 14 re-plans in a problem-1 mission).
# Not on the way home (CheckPower off): home is where the drone must end.
STOP_SHORT_M = 1.0
# The part of a refused flight that the battery still affords (see AffordablePart): sampled every
# PART_STEP_M; worth flying from MIN_PART_M; PART_MARGIN_S kept back because the flight there is planned
# anew (its path may be a little longer than that stretch of the refused one).
PART_STEP_M = 0.5
MIN_PART_M = 2.0
PART_MARGIN_S = 2.0
# How much longer than a path the way-home field's grid distance between two of its points can be (26-
# neighbour steps: at most ~8 % off a straight line, plus the cells the points are read in), for the
# bound in _refusal_needs_no_plan: generous, so that a part that could win is always planned.
GRID_STRETCH = 1.15
GRID_SLACK_M = 1.0
# A plan longer than ROUND_FACTOR times the valid voxels' way plus ROUND_SLACK_M went round (see _goes_round).
ROUND_FACTOR = 2.0
ROUND_SLACK_M = 8.0


@dataclass
class NavParams:
    """max_replans: re-plans after conflicts before PATH_NOT_FOUND. scan_spacing_m: metres flown
    between scans (None: speed / sensor rate). reserve_s / reserve_fraction / allowance_s: CheckPower.
    think_time_s: simulated hover per decision (None: the measured compute time; set it for
    deterministic runs). planning_time_s: OMPL time limit (None: the planner's). home_coarsen: grid
    coarsening of the way-home field. max_recovery_m: how far a drifted start may be moved.
    frontiers_event_period_s: simulated seconds between two FrontiersEvents while flying (the frontier
    tracker is lazy: reading its clusters for the event is what costs; 0 = every scan).
    frontiers_event_min_wall_s: and at least this much wall-clock time between two while flying, unless
    the think time is fixed (deterministic runs keep their event stream): a console shows two updates
    a second, while a mission simulated at 20x real time would read the clusters 20 times a second for
    it (at 0.25 s, 63 reads cost 0.7 s of a 14.6 s problem-1 mission). The frontiers at the end of each
    flight always go out."""

    max_replans: int = 5
    scan_spacing_m: float | None = None
    reserve_s: float = 30.0
    reserve_fraction: float = 0.0
    allowance_s: float = 0.0
    think_time_s: float | None = None
    planning_time_s: float | None = None
    check_power: bool = True
    home_coarsen: int = 1
    max_recovery_m: float = 1.5
    display_points: int = 2000
    frontiers_event_period_s: float = 1.0
    frontiers_event_min_wall_s: float = 0.5

    def power(self, battery_s: float, path_m: float, home_m: float, speed_mps: float) -> PowerEstimate:
        """CheckPower's estimate with these reserves: `path_m` then `home_m` at `speed_mps`."""
        return estimate_power(battery_s, path_m, home_m, speed_mps, self.reserve_s, self.reserve_fraction,
                              self.allowance_s)

    def affordable_m(self, battery_s: float, speed_mps: float) -> float:
        """Metres of flight (out and home together) the battery affords beyond the reserves, >= 0."""
        return max(self.power(battery_s, 0.0, 0.0, speed_mps).margin_s * speed_mps, 0.0)


@dataclass(frozen=True)
class AffordablePart:
    """How far along a path CheckPower refused the drone could fly and still come home with the
    reserve: `point` (3,), `flown_m` along the path from `start` (3,), `short_of_goal_m` left to the
    goal. Why: under a budget the strategies' last goals are refused whole, and the drone came home with
    its margin unspent; flying part of the way still brings the goal's frontier into the camera's range."""

    start: np.ndarray
    point: np.ndarray
    flown_m: float
    short_of_goal_m: float


@dataclass
class NavContext:
    """What Navigate works with. vmap: VoxelMap; drone: explorer.sim.Drone; sensor: explorer.sim.ToFSensor;
    clock: SimClock-like; home: (3,) metres; frontiers: optional FrontierTracker updated after each
    scan; should_abort: polled between steps; on_map_update(scan, update) may return extra events
    (e.g. regions); stats: accumulated over all navigate calls; last_frontiers_event_s /
    frontiers_stale: when the last FrontiersEvent went out and whether the map changed since."""

    vmap: Any
    planner: MotionPlanner
    drone: Any
    sensor: Any
    clock: Any
    home: np.ndarray
    frontiers: Any = None
    params: NavParams = field(default_factory=NavParams)
    should_abort: Callable[[], bool] = lambda: False
    on_map_update: Callable[[Any, Any], Sequence[Event] | None] | None = None
    stats: NavStats = field(default_factory=NavStats)
    last_frontiers_event_s: float = -np.inf
    last_frontiers_event_wall_s: float = -np.inf
    frontiers_stale: bool = False
    affordable_parts: list[AffordablePart] = field(default_factory=list)  # of flights refused from here


NavGen = Generator[Event, None, NavOutcome]


def navigate(ctx: NavContext, goal: NavGoal | np.ndarray) -> NavGen:
    """Algorithm 1: reach `goal` (a NavGoal or a (3,) point); yields events, returns a NavOutcome."""
    stats = NavStats()
    checks0 = ctx.planner.validity.checks
    start = np.asarray(ctx.drone.position, dtype=np.float64).copy()
    flown = [start]
    request = goal if isinstance(goal, NavGoal) else NavGoal.point(goal)
    outcome = yield from _navigate(ctx, request, stats, flown)
    if ctx.frontiers_stale:  # the flight is over: the console gets the frontiers as they are now
        yield frontiers_event(ctx, stats)
    stats.validity_checks += ctx.planner.validity.checks - checks0
    outcome.stats, outcome.flown = stats, np.array(flown)
    ctx.stats.add(stats)
    log.info("Navigate -> %s: %s", outcome.result.name, outcome.message)
    return outcome


def _outcome(ctx: NavContext, result: NavResult, goal: Goal | None, message: str) -> NavOutcome:
    return NavOutcome(result, goal, np.asarray(ctx.drone.position, dtype=np.float64).copy(), message)


def _navigate(ctx: NavContext, request: NavGoal, stats: NavStats, flown: list) -> NavGen:
    if ctx.should_abort():
        return _outcome(ctx, NavResult.ABORTED, None, "aborted before start")
    goal = _resolve_goal(ctx, request, stats)
    yield from _think(ctx, stats, stats.frontier_time_s)
    if goal is None:
        return _outcome(ctx, NavResult.PATH_NOT_FOUND, None, "no valid goal (unknown or occupied space, or "
                        "no frontier with a valid state nearby)")
    for attempt in range(ctx.params.max_replans + 1):
        if attempt:
            stats.replans += 1
        problem = yield from _prepare_start_and_goal(ctx, goal, stats, flown)
        if problem:
            return _outcome(ctx, NavResult.PATH_NOT_FOUND, goal, problem)
        home_field = None
        if ctx.params.check_power:
            home_field = yield from _home_field(ctx, stats)
            if not _connected(home_field, ctx.drone.position, goal.position):
                return _outcome(ctx, NavResult.PATH_NOT_FOUND, goal, "no way through known free space to the "
                                "goal (the way-home grid connects the drone but not the goal)")
            if _refusal_needs_no_plan(ctx, goal, home_field):
                return _outcome(ctx, NavResult.BATTERY_LIMIT, goal, "CheckPower would refuse even a straight "
                                "flight there, and a part of it would not beat the part kept (not planned)")
        plan = yield from _plan(ctx, goal, stats)
        if not plan.ok:
            return _outcome(ctx, NavResult.PATH_NOT_FOUND, goal, f"{plan.status.name}: {plan.message}")
        if home_field is not None:
            ok, message = _check_power(ctx, plan, home_field)
            if not ok:
                yield from _note_affordable_part(ctx, plan, home_field, stats)
                return _outcome(ctx, NavResult.BATTERY_LIMIT, goal, message)
        how = yield from _execute(ctx, plan.path, stats, flown)
        if how == "done":
            return _outcome(ctx, NavResult.EXECUTED, goal, f"reached goal after {stats.replans} re-plan(s)")
        if how == "abort":
            return _outcome(ctx, NavResult.ABORTED, goal, "aborted during flight")
        yield StatusEvent(ctx.clock.time_s, phase="navigating", message=f"re-planning: {how}")
    return _outcome(ctx, NavResult.PATH_NOT_FOUND, goal, f"gave up after {ctx.params.max_replans} re-plans")


def _prepare_start_and_goal(ctx: NavContext, goal: Goal, stats: NavStats,
                            flown: list) -> Generator[Event, None, str]:
    """Before each (re-)plan: a drifted start is moved to a valid state, a goal the map now rejects is
    moved to the nearest valid state. Returns "" or what went wrong."""
    validity = ctx.planner.validity
    if not validity.is_valid(ctx.drone.position[None])[0]:
        ok = yield from _recover_start(ctx, goal, stats, flown)
        if not ok:
            return "start not valid (too close to a wall or unknown) and no valid state nearby"
    if not validity.is_valid(goal.position[None])[0]:
        moved = validity.nearest_valid_state(goal.position, toward=ctx.drone.position)
        if moved is None:
            return "goal no longer valid in the map"
        goal.position = moved
    return ""


def _resolve_goal(ctx: NavContext, request: NavGoal, stats: NavStats) -> Goal | None:
    """SetGoal for a region, or validate (and if needed move) a given point. Timed as frontier time."""
    t0 = compute_time()
    validity = ctx.planner.validity
    robot = np.asarray(ctx.drone.position, dtype=np.float64)
    if request.position is not None:
        target = np.asarray(request.position, dtype=np.float64).reshape(3)
        pos = validity.nearest_valid_state(target, toward=robot)
        goal = None if pos is None else Goal(pos, None, "given point", target)
    else:
        spec = getattr(ctx.sensor, "spec", None)
        goal = set_goal(request.region_type, request.clusters, ctx.vmap, robot, validity.robot_radius_m,
                        request.entrance, validity=validity, sensor_v_fov_deg=getattr(spec, "v_fov_deg", None))
    stats.frontier_time_s += compute_time() - t0
    if goal is not None:
        log.debug("SetGoal -> %s (%s)", goal.position.round(2).tolist(), goal.reason)
    return goal


def _think(ctx: NavContext, stats: NavStats, compute_s: float) -> Generator[Event, None, None]:
    """The drone hovers while it decides: the clock and battery pay the think time."""
    seconds = ctx.params.think_time_s if ctx.params.think_time_s is not None else compute_s
    if seconds > 0:
        ctx.drone.hover(seconds)
        ctx.clock.advance(seconds)
        stats.think_time_s += seconds
    return None
    yield  # a generator, so that the caller can `yield from` it


def _call_mp(ctx: NavContext, goal: Goal, stats: NavStats) -> Generator[Event, None, PlanResult]:
    """SetMPQuery + CallMP from the drone's current position; yields the PlanEvent."""
    planner = ctx.planner
    time_limit = ctx.params.planning_time_s
    time_limit = planner.time_limit_s if time_limit is None else time_limit
    query = set_mp_query(ctx.drone.position, goal.position, time_limit, planner.range_m)
    plan = planner.solve(query)
    stats.planning_time_s += plan.planning_time_s
    stats.planner_calls += 1
    stats.validity_checks += plan.validity_checks
    yield from _think(ctx, stats, plan.planning_time_s)
    yield PlanEvent(ctx.clock.time_s, status=plan.status.name, path=plan.path,
                    planning_time_s=plan.planning_time_s, goal=goal.position.copy())
    return plan


def _home_field(ctx: NavContext, stats: NavStats) -> Generator[Event, None, GeodesicField]:
    """Distances home through known free space as the map is now (CheckPower's way home); computing it
    is thinking time."""
    t0 = compute_time()
    field = GeodesicField(ctx.planner.validity, ctx.home, coarsen=ctx.params.home_coarsen)
    elapsed = compute_time() - t0
    stats.geodesic_time_s += elapsed
    if ctx.params.think_time_s is None:
        yield from _think(ctx, stats, elapsed)
    return field


def _connected(home_field: GeodesicField, position: np.ndarray, goal: np.ndarray) -> bool:
    """Whether the goal can be reached at all before OMPL is asked (a failed query costs its whole time
    limit, 0.5 s, where this costs nothing more): when the way-home grid reaches the drone, it reaches
    every state connected to the drone, and its cells are free when any voxel in them is (an over-
    approximation of the planner's free space), so a goal it does not reach has no path. When the grid
    does not reach the drone either (a start snapped off the grid), the planner is asked anyway."""
    at_drone, at_goal = home_field.distance_at(np.stack([position, goal]))
    return not (np.isfinite(at_drone) and not np.isfinite(at_goal))


def _plan(ctx: NavContext, goal: Goal, stats: NavStats) -> Generator[Event, None, PlanResult]:
    """CallMP, and once more when the plan went round (see _goes_round); the shorter plan is kept."""
    plan = yield from _call_mp(ctx, goal, stats)
    if plan.ok and _goes_round(ctx, plan):
        again = yield from _call_mp(ctx, goal, stats)
        log.info("the plan went round (%.1f m); asked again: %s", plan.length_m,
                 f"{again.length_m:.1f} m" if again.ok else again.status.name)
        if again.ok and again.length_m < plan.length_m:
            return again
    return plan


def _goes_round(ctx: NavContext, plan: PlanResult) -> bool:
    """Whether the plan took the long way: more than ROUND_FACTOR times the way the valid voxels know
    plus ROUND_SLACK_M. RRT-Connect returns the first path its trees find and smoothing keeps its
    course, so in a loop it can go round (mine-loops seed 1: 41 m flown to a goal 6.9 m away by the
    valid voxels, 5 m in a straight line); a second query usually takes the short way. The way is a
    Dijkstra over the valid voxels from the drone, cut off at the length that would make it a detour
    (a few milliseconds), run only when the plan is that much longer than the straight line."""
    start, goal = plan.path[0], plan.path[-1]
    limit = (plan.length_m - ROUND_SLACK_M) / ROUND_FACTOR
    if limit <= float(np.linalg.norm(goal - start)):
        return False
    way = GeodesicField(ctx.planner.validity, start, coarsen=1, max_distance_m=limit).distance_at(goal[None])[0]
    return bool(way < limit)


def _refusal_needs_no_plan(ctx: NavContext, goal: Goal, home_field: GeodesicField) -> bool:
    """Whether planning this goal could change nothing: CheckPower must refuse any path to it, and no
    affordable part of such a path could end nearer its goal than a part already kept from here (the
    one fly_affordable_part would fly). The end of a budget, where every strategy planned two or three
    more flights only to have them refused.

    CheckPower: no path is shorter than the straight line, and the way home is read where CheckPower
    reads it, at the goal (a goal off the field is planned: nothing bounds its part). The part: a point
    p of a path of length L, `along` from here and s = L - along short of the goal, is affordable when
    along + home(p) <= B (the metres the battery affords, as `affordable_part` counts them); the way
    home from p is at least home(goal) - d(p, goal) with the field's grid distance d at most
    GRID_STRETCH times the path's s plus GRID_SLACK_M, so s >= (L + home(goal) - B - slack) / (1 +
    stretch), L >= the straight line."""
    kept = parts_from_here(ctx)
    if not kept:
        return False
    here = np.asarray(ctx.drone.position, dtype=np.float64)
    straight_m = float(np.linalg.norm(goal.position - here))
    home_goal = float(home_field.distance_at(goal.position[None])[0])
    if not np.isfinite(home_goal):
        return False
    p, speed, battery = ctx.params, ctx.drone.max_speed_mps, ctx.drone.battery_remaining_s
    if p.power(battery, straight_m, home_goal, speed).ok:
        return False
    afford_m = p.affordable_m(battery - PART_MARGIN_S, speed)
    short_at_least = (straight_m + home_goal - afford_m - GRID_SLACK_M) / (1.0 + GRID_STRETCH)
    return min(k.short_of_goal_m for k in kept) <= short_at_least


def _check_power(ctx: NavContext, plan: PlanResult, home_field: GeodesicField) -> tuple[bool, str]:
    """CheckPower with the way home estimated through known free space from the path's end."""
    home_end, home_start = home_field.distance_at(np.stack([plan.path[-1], plan.path[0]]))
    home_cost = home_end if np.isfinite(home_end) else home_start + plan.length_m
    est = ctx.params.power(ctx.drone.battery_remaining_s, plan.length_m, home_cost, ctx.drone.max_speed_mps)
    message = (f"battery {est.available_s:.1f} s, need {est.required_s:.1f} s (path {est.path_s:.1f} + home "
               f"{est.home_s:.1f} + reserve {est.reserve_s:.1f} + allowance {est.allowance_s:.1f})")
    if not est.ok:
        log.info("CheckPower refused: %s", message)
    return est.ok, message


def affordable_part(path: np.ndarray, home_m: np.ndarray, battery_s: float, params: NavParams,
                    speed_mps: float) -> AffordablePart | None:
    """The farthest point of `path` (k, 3) whose length along the path plus `home_m` (k,) (the way home
    from each point) CheckPower would accept with PART_MARGIN_S less battery; None when that point is
    nearer than MIN_PART_M along the path."""
    along = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(path, axis=0), axis=1))])
    best = None
    for i in range(len(path)):
        est = params.power(battery_s - PART_MARGIN_S, float(along[i]), float(home_m[i]), speed_mps)
        if est.ok and along[i] >= MIN_PART_M:
            best = i
    if best is None:
        return None
    return AffordablePart(start=path[0].copy(), point=path[best].copy(), flown_m=float(along[best]),
                          short_of_goal_m=float(along[-1] - along[best]))


def parts_from_here(ctx: NavContext) -> list[AffordablePart]:
    """The affordable parts of the flights refused where the drone is now (older ones start elsewhere)."""
    here = np.asarray(ctx.drone.position, dtype=np.float64)
    return [p for p in ctx.affordable_parts if np.linalg.norm(p.start - here) < 0.1]


def _note_affordable_part(ctx: NavContext, plan: PlanResult, home_field: GeodesicField,
                          stats: NavStats) -> Generator[Event, None, None]:
    """Keep the affordable part of a refused flight, with the others refused from the same place; the
    way home along it is read from CheckPower's field (thinking time, like the field)."""
    t0 = compute_time()
    points = densify(plan.path, PART_STEP_M)
    part = affordable_part(points, home_field.distance_at(points), ctx.drone.battery_remaining_s, ctx.params,
                           ctx.drone.max_speed_mps)
    ctx.affordable_parts[:] = parts_from_here(ctx) + ([part] if part is not None else [])
    elapsed = compute_time() - t0
    stats.geodesic_time_s += elapsed
    if ctx.params.think_time_s is None:
        yield from _think(ctx, stats, elapsed)


def _recover_start(ctx: NavContext, goal: Goal, stats: NavStats, flown: list) -> Generator[Event, None, bool]:
    """The drone drifted into a state the map now calls invalid: move to the nearest valid state
    through known free space first (a short straight move), then plan from there."""
    validity = ctx.planner.validity
    here = np.asarray(ctx.drone.position, dtype=np.float64)
    target = validity.nearest_valid_state(here, toward=goal.position, max_radius_m=ctx.params.max_recovery_m)
    if target is None:
        log.warning("start %s is not valid and no valid state is within %.1f m", here.round(2).tolist(),
                    ctx.params.max_recovery_m)
        return False
    segment = densify(np.stack([here, target]), 0.25 * validity.resolution_m)
    if not np.all(np.asarray(ctx.vmap.states_at(segment)) == FREE):
        log.warning("no free straight way from the drifted start %s to %s", here.round(2).tolist(),
                    target.round(2).tolist())
        return False
    log.info("start %s not valid: moving %.2f m to the nearest valid state first", here.round(2).tolist(),
             float(np.linalg.norm(target - here)))
    yield from _move_and_scan(ctx, target, stats, flown)
    return True


def _execute(ctx: NavContext, path: np.ndarray, stats: NavStats, flown: list) -> Generator[Event, None, str]:
    """Fly `path` (k, 3): one configuration every scan spacing; before each move, CheckCollision of all
    remaining configurations against the map as it is now. Returns "done", "abort" or the conflict."""
    spacing = ctx.params.scan_spacing_m
    if spacing is None:
        period = float(getattr(ctx.sensor, "period_s", 0.0)) or 0.2
        spacing = ctx.drone.max_speed_mps * period
    configurations = densify(path, max(spacing, 1e-3))[1:]
    validity = ctx.planner.validity
    step = 0.25 * validity.resolution_m
    k = 0
    while k < len(configurations):
        if ctx.should_abort():
            return "abort"
        remaining = np.vstack([ctx.drone.position[None], configurations[k:]])
        conflict = validity.first_conflict(remaining, step)
        if conflict is not None:
            bad, where = conflict
            keep = _valid_prefix(remaining, bad, step) if ctx.params.check_power else 0
            if keep and np.linalg.norm(where - configurations[-1]) <= STOP_SHORT_M:
                log.info("CheckCollision: conflict at %s next to the goal; the flight ends short of it",
                         where.round(2).tolist())
                configurations = configurations[:k + keep]
                continue
            log.info("CheckCollision: remaining path conflicts with the map at %s", where.round(2).tolist())
            return f"conflict at {where.round(2).tolist()}"
        following = configurations[k + 1] if k + 1 < len(configurations) else None
        yield from _move_and_scan(ctx, configurations[k], stats, flown, following)
        k += 1
    return "done"


def _valid_prefix(remaining: np.ndarray, bad: int, step_m: float) -> int:
    """How many configurations after the drone's position (remaining[0]) can still be flown when the
    first invalid sample of densify(remaining, step_m) is `bad`: every vertex before the segment holding
    it, and that segment's start vertex unless it is the invalid sample itself."""
    counts = segment_samples(remaining, step_m)
    starts = np.cumsum(counts) - counts
    segment = int(np.searchsorted(starts, bad, side="right") - 1)
    return segment if starts[segment] < bad else segment - 1


def _move_and_scan(ctx: NavContext, q: np.ndarray, stats: NavStats,
                   flown: list, following: np.ndarray | None = None) -> Generator[Event, None, None]:
    """MoveToConf(q) then ExpandMap; yields the events. `following`: the configuration after q, where
    the sensor may start the next scan's ray cast while this one is fused (see ToFSensor.scan)."""
    yield from move_to_conf(ctx, q, stats)
    flown.append(np.asarray(ctx.drone.position, dtype=np.float64).copy())
    yield from expand_map(ctx, stats, next_origin=following)


def move_to_conf(ctx: NavContext, q: np.ndarray, stats: NavStats | None = None) -> Generator[Event, None, float]:
    """MoveToConf: fly straight to q (3,) at max speed; the clock advances by the flight time.
    Yields the MoveEvent, returns the seconds flown. The caller has checked the segment."""
    seconds = ctx.drone.move_to(q)
    ctx.clock.advance(seconds)
    (stats or ctx.stats).execution_time_s += seconds
    yield MoveEvent(ctx.clock.time_s, position=ctx.drone.position.copy(),
                    battery_remaining_s=ctx.drone.battery_remaining_s, path_length_m=ctx.drone.path_length_m)
    return seconds


def expand_map(ctx: NavContext, stats: NavStats | None = None, emit_frontiers: bool = False,
               next_origin: np.ndarray | None = None) -> Generator[Event, None, Any]:
    """ExpandMap: one scan at the drone's position, fused into the map (the planner's validity is told
    what changed), the change noted by the frontier tracker, `on_map_update` called. Yields Scan and
    MapUpdate events (and the callback's), and a FrontiersEvent at most once per
    `params.frontiers_event_period_s` of simulated time (always with `emit_frontiers`), returns the
    MapUpdate. Use it for scans outside Navigate too (the first scan at the start), so that the
    planner's snapshot stays in step with the map. `next_origin`: where the next scan is expected
    (passed on to the sensor, which may start that scan's ray cast in the background)."""
    stats = stats or ctx.stats
    scan = ctx.sensor.scan(ctx.drone.position, time_s=ctx.clock.time_s, next_origin=next_origin)
    update = ctx.vmap.insert_scan(scan)
    ctx.planner.validity.note_update(update)
    stats.scans += 1
    returns = np.flatnonzero(scan.hit)  # scan.points[::step] without copying every return first
    step = max(1, len(returns) // max(ctx.params.display_points, 1))
    yield ScanEvent(ctx.clock.time_s, origin=np.asarray(scan.origin).copy(),
                    points=np.asarray(scan.endpoints)[returns[::step]],
                    vision=scan.vision, gas=scan.gas)
    res = float(ctx.vmap.resolution_m)
    lo, hi = np.asarray(update.lo), np.asarray(update.hi)
    yield MapUpdateEvent(ctx.clock.time_s, free_volume_m3=float(ctx.vmap.free_volume_m3),
                         occupied_volume_m3=float(ctx.vmap.occupied_volume_m3),
                         changed_min=ctx.vmap.origin + lo * res, changed_max=ctx.vmap.origin + (hi + 1) * res)
    if ctx.frontiers is not None and not getattr(update, "empty", False):
        t0 = compute_time()
        if hasattr(ctx.frontiers, "note"):
            ctx.frontiers.note(update)  # lazy: the clusters catch up when someone reads them
        else:
            ctx.frontiers.update(update)
        stats.frontier_time_s += compute_time() - t0
        ctx.frontiers_stale = True
    if ctx.frontiers_stale and (emit_frontiers or _frontiers_event_due(ctx)):
        yield frontiers_event(ctx, stats)
    if ctx.on_map_update is not None:
        yield from ctx.on_map_update(scan, update) or ()
    return update


def _frontiers_event_due(ctx: NavContext) -> bool:
    """Whether a FrontiersEvent is due while flying: see NavParams.frontiers_event_min_wall_s."""
    p = ctx.params
    if ctx.clock.time_s - ctx.last_frontiers_event_s < p.frontiers_event_period_s - 1e-9:
        return False
    return p.think_time_s is not None or time.perf_counter() - ctx.last_frontiers_event_wall_s >= \
        p.frontiers_event_min_wall_s


def frontiers_event(ctx: NavContext, stats: NavStats | None = None) -> FrontiersEvent:
    """The FrontiersEvent of the clusters now (reading them brings the lazy tracker up to date)."""
    t0 = compute_time()
    clusters = ctx.frontiers.clusters
    (stats or ctx.stats).frontier_time_s += compute_time() - t0
    ctx.last_frontiers_event_s = float(ctx.clock.time_s)
    ctx.last_frontiers_event_wall_s = time.perf_counter()
    ctx.frontiers_stale = False
    return FrontiersEvent(ctx.clock.time_s, clusters=[_cluster_dict(c) for c in clusters])


def _cluster_dict(cluster: Any) -> dict[str, Any]:
    return {"id": int(cluster.id), "centroid": np.asarray(cluster.centroid).tolist(),
            "size": int(cluster.size), "opening_width_m": float(getattr(cluster, "opening_width_m", 0.0))}
