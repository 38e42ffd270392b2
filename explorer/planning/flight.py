"""Flying a planned path (the inner loop of Algorithm 1): MoveToConf one configuration at a time,
ExpandMap after each (a scan fused into the world model), and CheckCollision of what is left of the
path against the map as it is now. These are generators of mission events, like Navigate."""

from __future__ import annotations

import time
from collections.abc import Generator
from typing import Any

import numpy as np

from explorer.common.clock import ComputeKind, compute_time
from explorer.common.commands import MissionStop, StopKind
from explorer.common.events import Event, FrontiersEvent, MapUpdateEvent, MoveEvent, ScanEvent
from explorer.log import get_logger
from explorer.mapping import FREE, MapUpdate
from explorer.planning.params import NavParams
from explorer.planning.robot import NavStats, Robot
from explorer.planning.validity import densify, segment_samples
from explorer.world import WorldModel

log = get_logger(__name__)


def execute(world: WorldModel, robot: Robot, path: np.ndarray, params: NavParams, stats: NavStats,
            flown: list) -> Generator[Event, None, str]:
    """Fly `path` (k, 3): one configuration every scan spacing; before each move, CheckCollision of all
    remaining configurations against the map as it is now. Returns "done", "abort" or the conflict."""
    configurations = densify(path, scan_spacing_m(robot, params))[1:]
    validity = robot.planner.validity
    step = 0.25 * validity.resolution_m
    k = 0
    while k < len(configurations):
        if robot.commands.stop_flying():
            return "abort"
        remaining = np.vstack([robot.drone.position[None], configurations[k:]])
        conflict = validity.first_conflict(remaining, step)
        if conflict is not None:
            bad, where = conflict
            keep = _valid_prefix(remaining, bad, step) if params.check_power else 0
            if keep and np.linalg.norm(where - configurations[-1]) <= params.stop_short_m:
                log.info("CheckCollision: conflict at %s next to the goal; the flight ends short of it",
                         where.round(2).tolist())
                configurations = configurations[:k + keep]
                continue
            log.info("CheckCollision: remaining path conflicts with the map at %s", where.round(2).tolist())
            return f"conflict at {where.round(2).tolist()}"
        following = configurations[k + 1] if k + 1 < len(configurations) else None
        yield from move_and_scan(world, robot, configurations[k], params, stats, flown, following)
        k += 1
    return "done"


def scan_spacing_m(robot: Robot, params: NavParams) -> float:
    """Metres flown between scans: params.scan_spacing_m, or what the drone flies at full speed in
    one sensor period."""
    spacing = params.scan_spacing_m
    if spacing is None:
        period = float(getattr(robot.sensor, "period_s", 0.0)) or 0.2
        spacing = robot.drone.max_speed_mps * period
    return max(float(spacing), 1e-3)


def _valid_prefix(remaining: np.ndarray, bad: int, step_m: float) -> int:
    """How many configurations after the drone's position (remaining[0]) can still be flown when the
    first invalid sample of densify(remaining, step_m) is `bad`: every vertex before the segment holding
    it, and that segment's start vertex unless it is the invalid sample itself."""
    counts = segment_samples(remaining, step_m)
    starts = np.cumsum(counts) - counts
    segment = int(np.searchsorted(starts, bad, side="right") - 1)
    return segment if starts[segment] < bad else segment - 1


def move_and_scan(world: WorldModel, robot: Robot, q: np.ndarray, params: NavParams, stats: NavStats,
                  flown: list, following: np.ndarray | None = None) -> Generator[Event, None, None]:
    """MoveToConf(q) then ExpandMap; yields the events. `following`: the configuration after q, where
    the sensor may start the next scan's ray cast while this one is fused (see ToFSensor.scan)."""
    yield from move_to_conf(robot, q, stats)
    flown.append(np.asarray(robot.drone.position, dtype=np.float64).copy())
    yield from expand_map(world, robot, params, stats, next_origin=following)


def recover_to(world: WorldModel, robot: Robot, target: np.ndarray, params: NavParams, stats: NavStats,
               flown: list) -> Generator[Event, None, bool]:
    """A drifted start: a short straight move to `target` (3,) through known free space, then a scan.
    Returns False, having not moved, when the straight way is not all free."""
    here = np.asarray(robot.drone.position, dtype=np.float64)
    segment = densify(np.stack([here, target]), 0.25 * robot.planner.validity.resolution_m)
    if not np.all(np.asarray(world.vmap.states_at(segment)) == FREE):
        log.warning("no free straight way from the drifted start %s to %s", here.round(2).tolist(),
                    target.round(2).tolist())
        return False
    log.info("start %s not valid: moving %.2f m to the nearest valid state first", here.round(2).tolist(),
             float(np.linalg.norm(target - here)))
    yield from move_and_scan(world, robot, target, params, stats, flown)
    return True


def move_to_conf(robot: Robot, q: np.ndarray, stats: NavStats | None = None) -> Generator[Event, None, float]:
    """MoveToConf: fly straight to q (3,) at max speed; the clock advances by the flight time.
    Yields the MoveEvent, returns the seconds flown. The caller has checked the segment. A battery that
    runs out on the way brings the drone down there: MissionStop(BATTERY) after the MoveEvent."""
    if robot.drone.battery_empty:
        raise MissionStop(StopKind.BATTERY)
    seconds = robot.drone.move_to(q)
    robot.clock.advance(seconds)
    (stats or robot.log.stats).execution_time_s += seconds
    yield MoveEvent(robot.clock.time_s, position=robot.drone.position.copy(),
                    battery_remaining_s=robot.drone.battery_remaining_s, path_length_m=robot.drone.path_length_m)
    if robot.drone.battery_empty and not robot.drone.at_home(robot.params.home_tolerance_m):
        raise MissionStop(StopKind.BATTERY)
    return seconds


def expand_map(world: WorldModel, robot: Robot, params: NavParams | None = None, stats: NavStats | None = None,
               emit_frontiers: bool = False, next_origin: np.ndarray | None = None
               ) -> Generator[Event, None, MapUpdate]:
    """ExpandMap: one scan at the drone's position, fused into the world model (the planner's validity
    is told what changed, the frontier tracker notes the change, hazards and wall returns are kept).
    Yields Scan and MapUpdate events, and a FrontiersEvent at most once per
    `params.frontiers_event_period_s` of simulated time (always with `emit_frontiers`), returns the
    MapUpdate. Use it for scans outside Navigate too (the first scan at the start), so that the
    planner's snapshot stays in step with the map. `next_origin`: where the next scan is expected
    (passed on to the sensor, which may start that scan's ray cast in the background)."""
    params = params or robot.params
    stats = stats or robot.log.stats
    clock = robot.clock
    scan = robot.sensor.scan(robot.drone.position, time_s=clock.time_s, next_origin=next_origin)
    update = world.vmap.insert_scan(scan)
    robot.planner.note_update(update)
    stats.scans += 1
    returns = np.flatnonzero(scan.hit)  # scan.points[::step] without copying every return first
    step = max(1, len(returns) // max(params.display_points, 1))
    yield ScanEvent(clock.time_s, origin=np.asarray(scan.origin).copy(),
                    points=np.asarray(scan.endpoints)[returns[::step]], vision=scan.vision, gas=scan.gas)
    res = float(world.vmap.resolution_m)
    lo, hi = np.asarray(update.lo), np.asarray(update.hi)
    yield MapUpdateEvent(clock.time_s, free_volume_m3=float(world.vmap.free_volume_m3),
                         occupied_volume_m3=float(world.vmap.occupied_volume_m3),
                         changed_min=world.vmap.origin + lo * res, changed_max=world.vmap.origin + (hi + 1) * res)
    feed = robot.log.feed
    if not update.empty:
        t0 = compute_time()
        world.frontiers.note(update)  # lazy: the clusters catch up when someone reads them
        elapsed = compute_time() - t0
        stats.frontier_time_s += elapsed
        clock.spent(ComputeKind.FRONTIERS, elapsed)
        feed.stale = True
    if feed.stale and (emit_frontiers or _frontiers_event_due(robot, params)):
        yield frontiers_event(world, robot, stats)
    world.note_scan(scan)
    return update


def _frontiers_event_due(robot: Robot, params: NavParams) -> bool:
    """Whether a FrontiersEvent is due while flying: see NavParams.frontiers_event_min_wall_s."""
    feed = robot.log.feed
    if robot.clock.time_s - feed.last_event_s < params.frontiers_event_period_s - 1e-9:
        return False
    return robot.clock.deterministic or time.perf_counter() - feed.last_event_wall_s >= \
        params.frontiers_event_min_wall_s


def frontiers_event(world: WorldModel, robot: Robot, stats: NavStats | None = None) -> FrontiersEvent:
    """The FrontiersEvent of the clusters now (reading them brings the lazy tracker up to date)."""
    t0 = compute_time()
    clusters = world.frontiers.clusters
    elapsed = compute_time() - t0
    (stats or robot.log.stats).frontier_time_s += elapsed
    robot.clock.spent(ComputeKind.FRONTIERS, elapsed)
    feed = robot.log.feed
    feed.last_event_s = float(robot.clock.time_s)
    feed.last_event_wall_s = time.perf_counter()
    feed.stale = False
    return FrontiersEvent(robot.clock.time_s, clusters=[_cluster_dict(c) for c in clusters])


def _cluster_dict(cluster: Any) -> dict[str, Any]:
    return {"id": int(cluster.id), "centroid": np.asarray(cluster.centroid).tolist(),
            "size": int(cluster.size), "opening_width_m": float(getattr(cluster, "opening_width_m", 0.0))}
