"""The way home, for every strategy: the affordable part of a refused flight at the end of a budget,
BestRgnHome (phi4: the cheapest chain of regions home, for `semantic`) and GoHome (fly it with the
motion planner, falling back to straight home, then to the flown trajectory in reverse, planned leg by
leg, and last to that trajectory itself, flown without the planner)."""

from __future__ import annotations

from collections.abc import Generator

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra
from scipy.spatial import cKDTree

from explorer.common.events import Event, StatusEvent
from explorer.common.results import EndReason, NavResult, Phase
from explorer.knowledge import Reasoner
from explorer.log import get_logger
from explorer.mission.high_level import decide
from explorer.mission.memory import ExplorationMemory
from explorer.mission.network import current_region, locate_robot, update_regions
from explorer.mission.policy import MissionPolicy
from explorer.planning import NavGoal, NavParams, Robot, navigate
from explorer.planning.flight import move_and_scan, scan_spacing_m
from explorer.planning.geodesic import GeodesicField
from explorer.planning.no_fly import HazardAwareValidity
from explorer.planning.robot import NavStats
from explorer.planning.validity import ValidityChecker, densify
from explorer.world import WorldModel

log = get_logger(__name__)


def fly_affordable_part(world: WorldModel, robot: Robot) -> Generator[Event, None, None]:
    """The end of a budget, for every strategy: CheckPower refused the last flights whole, but the
    battery may still afford part of one with the way home and the reserve. Fly the part that ends
    nearest its goal (its frontier comes within the camera's range), planned and power-checked anew
    like any flight; then the drone goes home."""
    parts = robot.log.parts_from(robot.drone.position)
    robot.log.refused_parts.clear()
    if not parts or robot.commands.abort.is_set() or robot.commands.recall.is_set():
        return
    part = min(parts, key=lambda p: p.short_of_goal_m)
    yield StatusEvent(robot.clock.time_s, phase=Phase.NAVIGATING,
                      message=f"battery left for {part.flown_m:.1f} m towards a goal {part.short_of_goal_m:.1f} m "
                              f"beyond its reach: flying that far before going home",
                      current_region=current_region(world))
    outcome = yield from navigate(world, robot, NavGoal.point(part.point))
    log.info("affordable part of a refused flight: %s", outcome.result.name)


def best_region_home(world: WorldModel, memory: ExplorationMemory, robot: Robot, reasoner: Reasoner,
                     policy: MissionPolicy) -> Generator[Event, None, list[np.ndarray]]:
    """BestRgnHome: phi4's cheapest chain of known regions home, as the entrances to fly through."""
    yield from update_regions(world, memory, robot, policy.knowledge)
    decision = yield from decide(world, memory, robot, reasoner, policy, home=True)
    points: list[np.ndarray] = []
    for rid in decision.route[1:]:
        region = world.regions.regions.get(rid)
        if region is None:
            continue
        for e in region.entrance_ids:
            ent = world.regions.entrances.get(e)
            if ent is not None and set(ent.regions) & set(decision.route):
                points.append(np.asarray(ent.position))
                break
    return points


def go_home(world: WorldModel, memory: ExplorationMemory, robot: Robot, reason: EndReason, policy: MissionPolicy,
            reasoner: Reasoner | None = None) -> Generator[Event, None, bool]:
    """GoHome after exploring ended for `reason`: the cheapest chain of regions home (BestRgnHome, when
    a `reasoner` is given), flown with the motion planner. Falls back to the entrances of that chain
    one by one, then to the way home CheckPower priced, then to the flown trajectory in reverse (space
    the drone has already flown through), leg by leg, and last to that trajectory itself, without the
    planner (`retrace_flown`). Returns whether the drone is home."""
    if reason is EndReason.BUDGET:
        yield from fly_affordable_part(world, robot)
    robot.commands.returning = True
    yield StatusEvent(robot.clock.time_s, phase=Phase.RETURNING, message=f"going home ({reason.value})",
                      current_region=current_region(world))
    route_points: list[np.ndarray] = []
    if world.graph is not None and reasoner is not None:
        route_points = yield from best_region_home(world, memory, robot, reasoner, policy)
    homeward = robot.params.homeward()
    attempts = (lambda: [robot.home], lambda: [*_ahead(robot, route_points), robot.home], lambda: _field_points(robot),
                lambda: _retrace_points(robot))
    for attempt in attempts:
        if robot.drone.at_home(robot.params.home_tolerance_m):
            break
        if robot.commands.abort.is_set():
            return False
        ok = yield from _fly_through(world, robot, attempt(), homeward)
        if ok:
            break
    if not robot.drone.at_home(robot.params.home_tolerance_m) and not robot.commands.abort.is_set():
        yield StatusEvent(robot.clock.time_s, phase=Phase.RETURNING,
                          message="the planner found no way home that holds; flying back along the flown "
                                  "trajectory itself", current_region=current_region(world))
        yield from retrace_flown(world, robot, homeward)
    home = robot.drone.at_home(robot.params.home_tolerance_m)
    locate_robot(world, memory, robot.drone.position)
    yield StatusEvent(robot.clock.time_s, phase=Phase.HOME if home else Phase.STRANDED,
                      message="home" if home else "could not reach home", current_region=current_region(world))
    return home


def _way_home_field(robot: Robot) -> GeodesicField:
    """Distances home through known free space as the map is now, on CheckPower's grid."""
    return GeodesicField(robot.planner.validity, robot.home, coarsen=robot.params.home_coarsen)


def _ahead(robot: Robot, points: list[np.ndarray]) -> list[np.ndarray]:
    """The waypoints of a way home that lie nearer home than the drone does now, by the way-home
    field's distance. phi4's route is found where GoHome began; when the straight attempt failed after
    it had flown most of the way (its re-plans give up, not the drone), the route's first waypoints lie
    behind the drone, and flying back to them emptied the battery (three medium mines of the corpus)."""
    if not points:
        return points
    distance = _way_home_field(robot).distance_at(np.vstack([np.asarray(robot.drone.position, dtype=np.float64)[None],
                                            np.asarray(points, dtype=np.float64)]))
    here, theirs = float(distance[0]), distance[1:]
    if not np.isfinite(here):
        return points
    return [p for p, d in zip(points, theirs, strict=True) if not np.isfinite(d) or d < here]


def _fly_through(world: WorldModel, robot: Robot, points: list[np.ndarray],
                 params: NavParams) -> Generator[Event, None, bool]:
    for p in points:
        outcome = yield from navigate(world, robot, NavGoal.point(np.asarray(p, dtype=np.float64)), params)
        if outcome.result is NavResult.ABORTED and robot.commands.abort.is_set():
            return False
        if outcome.result is not NavResult.EXECUTED:
            return False
    return True


def _thinned(points: list[np.ndarray], spacing_m: float, home: np.ndarray) -> list[np.ndarray]:
    """`points` with one kept every `spacing_m` metres (straight-line from the last kept), then home."""
    out: list[np.ndarray] = []
    for p in points:
        if not out or np.linalg.norm(p - out[-1]) >= spacing_m:
            out.append(p)
    out.append(home)
    return out


def _field_points(robot: Robot) -> list[np.ndarray]:
    """The way home CheckPower priced: the field's shortest way through known free space from here,
    thinned to a waypoint every retrace_spacing_m (each leg planned by the motion planner). Where one
    long query home failed in a rough cave, short legs along this way succeed."""
    way = _way_home_field(robot).way_to_source(robot.drone.position)
    return _thinned(list(way[1:]), robot.params.retrace_spacing_m, robot.home)


def _retrace_points(robot: Robot) -> list[np.ndarray]:
    """The flown way home (`_flown_way`), thinned to a point every retrace_spacing_m, ending at home,
    each leg planned by the motion planner. A mission that wandered for kilometres does not fly them
    all again."""
    return _thinned(_flown_way(robot), robot.params.retrace_spacing_m, robot.home)


def retrace_flown(world: WorldModel, robot: Robot, params: NavParams) -> Generator[Event, None, bool]:
    """The last way home, when every planned one gave up (a passage the drone flew through that noisy
    returns have since narrowed below the planner's clearance, so that its plans went round a loop and
    conflicted there): the flown way itself (`_flown_way`), configuration by configuration, with no
    planner. Every configuration was flown and the rock has not moved, so each move is checked only
    against the drone's own radius from the walls the map knows (no safety margin) and against the
    no-fly zones; a move that fails that check ends it there. Returns whether the drone is home."""
    validity = robot.planner.validity
    body = HazardAwareValidity(ValidityChecker(world.vmap, validity.robot_radius_m, 0.0, 0.0),
                               world.hazards, world.no_go)
    way = np.asarray([robot.drone.position, *_flown_way(robot), robot.home], dtype=np.float64)
    stats, flown = NavStats(), [np.asarray(robot.drone.position, dtype=np.float64).copy()]
    for q in densify(way, scan_spacing_m(robot, params))[1:]:
        if robot.commands.stop_flying():
            break
        if body.first_conflict(np.vstack([robot.drone.position, q])) is not None:
            log.warning("retracing the flown way: %s is too close to the walls or in a no-fly zone now",
                        np.round(q, 2).tolist())
            break
        yield from move_and_scan(world, robot, q, params, stats, flown)
    robot.log.stats.add(stats)
    return robot.drone.at_home(robot.params.home_tolerance_m)


def _flown_way(robot: Robot) -> list[np.ndarray]:
    """The shortest way home through the flown trajectory, from the drone to home: its configurations
    joined one to the next and wherever two of them (of any times) lie within half of
    retrace_spacing_m, so the loops and the there-and-back excursions of a wandering flight are cut
    out. Every point was flown."""
    spacing_m = robot.params.retrace_spacing_m
    pts = np.asarray([p[1:] for p in robot.trajectory], dtype=np.float64).reshape(-1, 3)  # oldest first
    if len(pts) < 2:
        return list(pts)
    pairs = cKDTree(pts).query_pairs(0.5 * spacing_m, output_type="ndarray")
    steps = np.stack([np.arange(len(pts) - 1), np.arange(1, len(pts))], axis=1)
    edges = np.concatenate([steps, pairs]) if len(pairs) else steps
    lengths = np.linalg.norm(pts[edges[:, 0]] - pts[edges[:, 1]], axis=1) + 1e-9  # 0 would drop an edge
    graph = coo_matrix((lengths, (edges[:, 0], edges[:, 1])), shape=(len(pts), len(pts))).tocsr()
    _, previous = dijkstra(graph, directed=False, indices=len(pts) - 1, return_predecessors=True)
    way, node = [], 0  # the first configuration is home's: walk back from it to here
    while node >= 0:
        way.append(pts[node])
        node = int(previous[node])
    return way[::-1]
