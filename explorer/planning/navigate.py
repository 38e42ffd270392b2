"""Navigate (Algorithm 1 of the paper): SetGoal, SetMPQuery, CallMP, CheckPower, then fly the path
configuration by configuration (MoveToConf), fusing a scan at the sensor's rate (ExpandMap) and
checking every remaining configuration against the updated map (CheckCollision); on a conflict the
drone stops and re-plans from where it is (the paper's recursive Navigate call, bounded here). The
flight itself is `explorer.planning.flight`.

EvalRgn belongs to the regions (`RegionTracker.eval_region`): the caller passes the region's type in
the `NavGoal`, which keeps this module independent of how regions are found.

`navigate(world, robot, goal)` is a generator of mission events whose return value is the NavOutcome:

    outcome = yield from navigate(world, robot, NavGoal(region_type=RegionType.BRANCH, clusters=clusters))

Expected failures (no goal, goal in unknown/occupied space, start drifted too close to a wall, empty
map, planner timeout, battery) come back as a NavResult with a message and a log line.
"""

from __future__ import annotations

from collections.abc import Generator, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from explorer.common.clock import ComputeKind, compute_time
from explorer.common.events import Event, PlanEvent, StatusEvent
from explorer.common.results import NavResult, Phase
from explorer.log import get_logger
from explorer.planning.affordable import affordable_part, sure_refusal
from explorer.planning.flight import execute, frontiers_event, recover_to
from explorer.planning.geodesic import GeodesicField
from explorer.planning.goal_selection import Goal, set_goal
from explorer.planning.motion_planner import PlanResult, set_mp_query
from explorer.planning.params import NavParams
from explorer.planning.robot import NavStats, Robot
from explorer.planning.validity import densify
from explorer.world import WorldModel

log = get_logger(__name__)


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


@dataclass
class _Flight:
    """One Navigate call: what it works with and keeps."""

    world: WorldModel
    robot: Robot
    params: NavParams
    stats: NavStats
    flown: list


NavGen = Generator[Event, None, NavOutcome]


def navigate(world: WorldModel, robot: Robot, goal: NavGoal | np.ndarray, params: NavParams | None = None) -> NavGen:
    """Algorithm 1: reach `goal` (a NavGoal or a (3,) point); yields events, returns a NavOutcome.
    `params`: how to navigate (default the robot's own)."""
    stats = NavStats()
    checks0 = robot.planner.validity.checks
    start = np.asarray(robot.drone.position, dtype=np.float64).copy()
    flight = _Flight(world, robot, params or robot.params, stats, [start])
    request = goal if isinstance(goal, NavGoal) else NavGoal.point(goal)
    outcome = yield from _navigate(flight, request)
    if robot.log.feed.stale:  # the flight is over: the console gets the frontiers as they are now
        yield frontiers_event(world, robot, stats)
    stats.validity_checks += robot.planner.validity.checks - checks0
    outcome.stats, outcome.flown = stats, np.array(flight.flown)
    robot.log.stats.add(stats)
    log.info("Navigate -> %s: %s", outcome.result.name, outcome.message)
    return outcome


def _outcome(flight: _Flight, result: NavResult, goal: Goal | None, message: str) -> NavOutcome:
    return NavOutcome(result, goal, np.asarray(flight.robot.drone.position, dtype=np.float64).copy(), message)


def _navigate(flight: _Flight, request: NavGoal) -> NavGen:
    robot, params, stats = flight.robot, flight.params, flight.stats
    if robot.commands.stop_flying():
        return _outcome(flight, NavResult.ABORTED, None, "aborted before start")
    goal = _resolve_goal(flight, request)
    if goal is None:
        return _outcome(flight, NavResult.PATH_NOT_FOUND, None, "no valid goal (unknown or occupied space, or "
                        "no frontier with a valid state nearby)")
    for attempt in range(params.max_replans + 1):
        if attempt:
            stats.replans += 1
        problem = yield from _prepare_start_and_goal(flight, goal)
        if problem:
            return _outcome(flight, NavResult.PATH_NOT_FOUND, goal, problem)
        home_field = None
        if params.check_power:
            home_field = _home_field(flight)
            if not _connected(home_field, robot.drone.position, goal.position):
                return _outcome(flight, NavResult.PATH_NOT_FOUND, goal, "no way through known free space to the "
                                "goal (the way-home grid connects the drone but not the goal)")
            if _refusal_needs_no_plan(flight, goal, home_field):
                return _outcome(flight, NavResult.BATTERY_LIMIT, goal, "CheckPower would refuse even a straight "
                                "flight there, and a part of it would not beat the part kept (not planned)")
        plan = yield from _plan(flight, goal)
        if not plan.ok:
            return _outcome(flight, NavResult.PATH_NOT_FOUND, goal, f"{plan.status.name}: {plan.message}")
        if home_field is not None:
            ok, message = _check_power(flight, plan, home_field)
            if not ok:
                _note_affordable_part(flight, plan, home_field)
                return _outcome(flight, NavResult.BATTERY_LIMIT, goal, message)
        how = yield from execute(flight.world, robot, plan.path, params, stats, flight.flown)
        if how == "done":
            return _outcome(flight, NavResult.EXECUTED, goal, f"reached goal after {stats.replans} re-plan(s)")
        if how == "abort":
            return _outcome(flight, NavResult.ABORTED, goal, "aborted during flight")
        yield StatusEvent(robot.clock.time_s, phase=Phase.NAVIGATING, message=f"re-planning: {how}")
    return _outcome(flight, NavResult.PATH_NOT_FOUND, goal, f"gave up after {params.max_replans} re-plans")


def _think(flight: _Flight, kind: ComputeKind, compute_s: float) -> None:
    """The drone hovers while it decides: the clock and battery pay the think time."""
    flight.stats.think_time_s += flight.robot.think(kind, compute_s)


def _resolve_goal(flight: _Flight, request: NavGoal) -> Goal | None:
    """SetGoal for a region, or validate (and if needed move) a given point; thinking, of the
    frontiers kind."""
    t0 = compute_time()
    robot = flight.robot
    validity = robot.planner.validity
    position = np.asarray(robot.drone.position, dtype=np.float64)
    if request.position is not None:
        target = np.asarray(request.position, dtype=np.float64).reshape(3)
        pos = validity.nearest_valid_state(target, toward=position)
        goal = None if pos is None else Goal(pos, None, "given point", target)
    else:
        goal = set_goal(request.region_type, request.clusters, flight.world.vmap, position, validity.robot_radius_m,
                        request.entrance, validity=validity, sensor_v_fov_deg=robot.sensor.spec.v_fov_deg)
    elapsed = compute_time() - t0
    flight.stats.frontier_time_s += elapsed
    _think(flight, ComputeKind.FRONTIERS, elapsed)
    if goal is not None:
        log.debug("SetGoal -> %s (%s)", goal.position.round(2).tolist(), goal.reason)
    return goal


def _prepare_start_and_goal(flight: _Flight, goal: Goal) -> Generator[Event, None, str]:
    """Before each (re-)plan: a drifted start is moved to a valid state, a goal the map now rejects is
    moved to the nearest valid state. Returns "" or what went wrong."""
    robot = flight.robot
    validity = robot.planner.validity
    if not validity.plannable(robot.drone.position[None])[0]:
        here = np.asarray(robot.drone.position, dtype=np.float64)
        target = validity.nearest_valid_state(here, toward=goal.position, max_radius_m=flight.params.max_recovery_m)
        if target is None:
            log.warning("start %s is not valid and no valid state is within %.1f m", here.round(2).tolist(),
                        flight.params.max_recovery_m)
            ok = False
        else:
            ok = yield from recover_to(flight.world, robot, target, flight.params, flight.stats, flight.flown)
        if not ok:
            return "start not valid (too close to a wall or unknown) and no valid state nearby"
    if not validity.plannable(goal.position[None])[0]:
        moved = validity.nearest_valid_state(goal.position, toward=robot.drone.position)
        if moved is None:
            return "goal no longer valid in the map"
        goal.position = moved
    return ""


def _call_mp(flight: _Flight, goal: Goal) -> Generator[Event, None, PlanResult]:
    """SetMPQuery + CallMP from the drone's current position; yields the PlanEvent."""
    robot, stats = flight.robot, flight.stats
    planner = robot.planner
    time_limit = flight.params.planning_time_s
    time_limit = planner.time_limit_s if time_limit is None else time_limit
    query = set_mp_query(robot.drone.position, goal.position, time_limit, planner.range_m)
    plan = planner.solve(query)
    stats.planning_time_s += plan.planning_time_s
    stats.planner_calls += 1
    stats.validity_checks += plan.validity_checks
    _think(flight, ComputeKind.PLANNING, plan.planning_time_s)
    yield PlanEvent(robot.clock.time_s, status=plan.status.name, path=plan.path,
                    planning_time_s=plan.planning_time_s, goal=goal.position.copy(), call_plan=stats.planner_calls)
    return plan


def _plan(flight: _Flight, goal: Goal) -> Generator[Event, None, PlanResult]:
    """CallMP up to `plan_tries` times while the plan is more than `retry_excess_m` longer than the
    straight line (a shorter one may exist), and once more when the plan went round (see _goes_round);
    the shortest plan is kept."""
    plan = yield from _call_mp(flight, goal)
    straight_m = float(np.linalg.norm(goal.position - flight.robot.drone.position))
    for _ in range(flight.params.plan_tries - 1):
        if not plan.ok or plan.length_m <= straight_m + flight.params.retry_excess_m:
            break
        again = yield from _call_mp(flight, goal)
        if again.ok and again.length_m < plan.length_m:
            plan = again
    if plan.ok and _goes_round(flight.robot, plan, flight.params):
        again = yield from _call_mp(flight, goal)
        log.info("the plan went round (%.1f m); asked again: %s", plan.length_m,
                 f"{again.length_m:.1f} m" if again.ok else again.status.name)
        if again.ok and again.length_m < plan.length_m:
            return again
    return plan


def _goes_round(robot: Robot, plan: PlanResult, params: NavParams) -> bool:
    """Whether the plan took the long way: more than round_factor times the way the valid voxels know
    plus round_slack_m. RRT-Connect returns the first path its trees find and smoothing keeps its
    course, so in a loop it can go round (mine-loops seed 1: 41 m flown to a goal 6.9 m away by the
    valid voxels, 5 m in a straight line); a second query usually takes the short way. The way is a
    Dijkstra over the valid voxels from the drone, cut off at the length that would make it a detour
    (a few milliseconds), run only when the plan is that much longer than the straight line."""
    start, goal = plan.path[0], plan.path[-1]
    limit = (plan.length_m - params.round_slack_m) / params.round_factor
    if limit <= float(np.linalg.norm(goal - start)):
        return False
    way = GeodesicField(robot.planner.validity, start, coarsen=1, max_distance_m=limit).distance_at(goal[None])[0]
    return bool(way < limit)


def _home_field(flight: _Flight) -> GeodesicField:
    """Distances home through known free space as the map is now (CheckPower's way home); computing it
    is thinking time (planning)."""
    robot = flight.robot
    t0 = compute_time()
    home_field = GeodesicField(robot.planner.validity, robot.home, coarsen=flight.params.home_coarsen)
    elapsed = compute_time() - t0
    flight.stats.geodesic_time_s += elapsed
    _think(flight, ComputeKind.PLANNING, elapsed)
    return home_field


def _connected(home_field: GeodesicField, position: np.ndarray, goal: np.ndarray) -> bool:
    """Whether the goal can be reached at all before OMPL is asked (a failed query costs its whole time
    limit, 0.5 s, where this costs nothing more): when the way-home grid reaches the drone, it reaches
    every state connected to the drone, and its cells are free when any voxel in them is (an over-
    approximation of the planner's free space), so a goal it does not reach has no path. When the grid
    does not reach the drone either (a start snapped off the grid), the planner is asked anyway."""
    at_drone, at_goal = home_field.distance_at(np.stack([position, goal]))
    return not (np.isfinite(at_drone) and not np.isfinite(at_goal))


def _refusal_needs_no_plan(flight: _Flight, goal: Goal, home_field: GeodesicField) -> bool:
    """Whether planning this goal could change nothing (see `sure_refusal`)."""
    robot = flight.robot
    kept = robot.log.parts_from(robot.drone.position)
    if not kept:
        return False
    home_goal = float(home_field.distance_at(goal.position[None])[0])
    return sure_refusal(kept, np.asarray(robot.drone.position, dtype=np.float64), goal.position, home_goal,
                        robot.drone.battery_remaining_s, robot.drone.max_speed_mps, flight.params)


def _check_power(flight: _Flight, plan: PlanResult, home_field: GeodesicField) -> tuple[bool, str]:
    """CheckPower with the way home estimated through known free space from the path's end."""
    drone = flight.robot.drone
    home_end, home_start = home_field.distance_at(np.stack([plan.path[-1], plan.path[0]]))
    home_cost = home_end if np.isfinite(home_end) else home_start + plan.length_m
    est = flight.params.power(drone.battery_remaining_s, plan.length_m, home_cost, drone.max_speed_mps)
    message = (f"battery {est.available_s:.1f} s, need {est.required_s:.1f} s (path {est.path_s:.1f} + home "
               f"{est.home_s:.1f} + reserve {est.reserve_s:.1f} + allowance {est.allowance_s:.1f})")
    if not est.ok:
        log.info("CheckPower refused: %s", message)
    return est.ok, message


def _note_affordable_part(flight: _Flight, plan: PlanResult, home_field: GeodesicField) -> None:
    """Keep the affordable part of a refused flight, with the others refused from the same place; the
    way home along it is read from CheckPower's field (thinking time, like the field)."""
    robot = flight.robot
    t0 = compute_time()
    points = densify(plan.path, flight.params.part_step_m)
    part = affordable_part(points, home_field.distance_at(points), robot.drone.battery_remaining_s, flight.params,
                           robot.drone.max_speed_mps)
    robot.log.refused_parts[:] = robot.log.parts_from(robot.drone.position) + ([part] if part is not None else [])
    elapsed = compute_time() - t0
    flight.stats.geodesic_time_s += elapsed
    _think(flight, ComputeKind.PLANNING, elapsed)
