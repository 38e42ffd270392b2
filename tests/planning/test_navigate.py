"""Navigate (Algorithm 1) end to end with the real map, sensor and drone on small tunnel meshes:
execution with scans, re-planning around a wall discovered in flight, CheckPower refusal, and the
robustness cases (bad goals, drifted start, empty map, planner timeout, abort) as typed results."""

from __future__ import annotations

from dataclasses import dataclass
from types import SimpleNamespace
from typing import Any

import numpy as np
import pytest
import trimesh
from plan_fixtures import (
    FREE,
    OCCUPIED,
    UNKNOWN,
    GridMap,
    boxes_mesh,
    corridor_scene,
    map_scene,
    mesh_distance,
    mesh_scene,
)

from explorer.common.clock import MissionClock
from explorer.common.events import MapUpdateEvent, MoveEvent, PlanEvent, ScanEvent
from explorer.common.results import NavResult
from explorer.mapping import VoxelMap
from explorer.planning import (
    MotionPlanner,
    NavGoal,
    NavParams,
    Robot,
    densify,
    navigate,
)
from explorer.planning.motion_planner import PlanResult, PlanStatus
from explorer.planning.navigate import _goes_round
from explorer.planning.validity import path_length
from explorer.scene.model import RobotSpec
from explorer.sim.drone import Drone
from explorer.sim.sensor import ToFSensor
from explorer.world import WorldModel
from tests.drive import drive

RADIUS = 0.3
START = np.array([1.0, 1.0, 1.2])


@dataclass
class Flight:
    """A world model and a robot to navigate in it."""

    world: Any
    robot: Robot

    def go(self, goal):
        return drive(navigate(self.world, self.robot, goal))


def make_ctx(vmap, sensor, start=START, endurance_s=900.0, **params) -> Flight:
    spec = RobotSpec(radius_m=RADIUS, max_speed_mps=1.0, endurance_s=endurance_s)
    drone = Drone(np.asarray(start, float), spec)
    planner = MotionPlanner(vmap, RADIUS, time_limit_s=params.pop("time_limit_s", 0.5))
    clock = MissionClock(think_time_s=params.pop("think_time_s", 0.1))
    params.setdefault("scan_spacing_m", 0.5)  # fewer scans than the sensor rate gives: faster tests
    robot = Robot(drone=drone, sensor=sensor, clock=clock, planner=planner, home=np.asarray(start, float).copy(),
                  params=NavParams(**params))
    # a grid fake maps nothing and is never scanned: the world model is its map alone
    world = WorldModel.create(vmap, RADIUS, 10.0) if isinstance(vmap, VoxelMap) else SimpleNamespace(vmap=vmap)
    return Flight(world, robot)


@pytest.fixture()
def corridor():
    scene = corridor_scene()
    points = [(1, 1, 1.2), (2, 1, 1.2), (6, 1, 1.2), (11, 1, 1.2), (11, 5, 1.2), (11, 9, 1.2)]
    vmap, sensor = map_scene(scene, points)
    return scene, vmap, sensor


def test_executes_path_with_scans_and_events(corridor):
    scene, vmap, sensor = corridor
    ctx = make_ctx(vmap, sensor, scan_spacing_m=None)
    goal = np.array([9.0, 1.4, 1.0])
    events, out = ctx.go(goal)
    assert out.result is NavResult.EXECUTED, out.message
    assert np.linalg.norm(ctx.robot.drone.position - goal) < 1e-6
    kinds = {type(e) for e in events}
    assert {PlanEvent, MoveEvent, ScanEvent, MapUpdateEvent} <= kinds
    assert out.stats.planner_calls == 1 and out.stats.scans == sum(isinstance(e, ScanEvent) for e in events)
    # scans every speed / rate = 0.2 m of flight
    assert out.stats.scans >= int(ctx.robot.drone.path_length_m / 0.2)
    assert ctx.robot.clock.time_s == pytest.approx(ctx.robot.drone.airborne_time_s)
    assert out.stats.execution_time_s == pytest.approx(ctx.robot.drone.flight_time_s)
    assert mesh_distance(scene, densify(out.flown, 0.02)).min() >= RADIUS
    assert ctx.robot.log.stats.planner_calls == 1  # accumulated into the robot's log


def test_check_power_refuses_path_it_could_not_return_from(corridor):
    _, vmap, sensor = corridor
    goal = np.array([11.0, 8.0, 1.2])  # about 17 m out, as far back home
    ctx = make_ctx(vmap, sensor, endurance_s=25.0, reserve_s=0.0)
    _, out = ctx.go(goal)
    assert out.result is NavResult.BATTERY_LIMIT and "home" in out.message
    assert ctx.robot.drone.path_length_m == 0.0  # nothing flown
    part, = ctx.robot.log.refused_parts  # 25 s: about 11 m out and back along the refused path, less the margin
    assert np.allclose(part.start, START) and 8.0 <= part.flown_m <= 12.5 and part.short_of_goal_m > 2.0
    _, out = ctx.go(part.point)  # what the mission flies at the end of a budget
    assert out.result is NavResult.EXECUTED
    assert ctx.robot.drone.battery_remaining_s >= part.flown_m  # still enough to fly back
    ctx = make_ctx(vmap, sensor, endurance_s=60.0, reserve_s=5.0)
    _, out = ctx.go(goal)
    assert out.result is NavResult.EXECUTED



def test_a_refusal_planning_could_not_change_costs_no_planner_call(corridor):
    """The end of a budget: the first refused flight is planned (its path gives the affordable part);
    a further goal that CheckPower must refuse even in a straight line, and whose part could not end
    nearer its goal than the part kept, is refused without a planner call. Without a kept part, or
    when its part might be better, the goal is planned."""
    _, vmap, sensor = corridor
    ctx = make_ctx(vmap, sensor, endurance_s=9.0, reserve_s=0.0)
    _, out = ctx.go(np.array([6.0, 1.0, 1.2]))  # 5 m out and 5 back: 10 s of the 9
    assert out.result is NavResult.BATTERY_LIMIT and out.stats.planner_calls == 1
    kept, = ctx.robot.log.refused_parts
    assert kept.short_of_goal_m < 3.0
    far = np.array([11.0, 8.0, 1.2])  # round the corner: no part of any path there ends within 3 m
    events, out = ctx.go(far)
    assert out.result is NavResult.BATTERY_LIMIT and "not planned" in out.message
    assert out.stats.planner_calls == 0 and not any(isinstance(e, PlanEvent) for e in events)
    assert ctx.robot.log.refused_parts == [kept]  # what fly_affordable_part will fly
    _, out = ctx.go(np.array([6.5, 1.0, 1.2]))  # refused too, but its part might be better
    assert out.result is NavResult.BATTERY_LIMIT and out.stats.planner_calls == 1
    _, out = ctx.go(np.array([3.0, 1.0, 1.2]))  # affordable: planned and flown as ever
    assert out.result is NavResult.EXECUTED and out.stats.planner_calls == 1
    fresh = make_ctx(vmap, sensor, endurance_s=9.0, reserve_s=0.0)
    _, out = fresh.go(far)  # nothing kept: planned, for its part
    assert out.result is NavResult.BATTERY_LIMIT and out.stats.planner_calls == 1



def test_a_plan_round_a_loop_is_told_from_one_along_the_short_way():
    """RRT-Connect can return a path round a loop when the valid voxels know a way a tenth as long;
    Navigate then asks once more (navigate._plan). The ring: four 1.4 m corridors round a 12 m square."""
    g = np.full((60, 60, 10), OCCUPIED, np.int8)
    for xs, ys in ((slice(1, 59), slice(1, 8)), (slice(1, 59), slice(52, 59)),
                   (slice(1, 8), slice(1, 59)), (slice(52, 59), slice(1, 59))):
        g[xs, ys, 1:9] = FREE
    ctx = make_ctx(GridMap(g), None, start=(0.9, 0.9, 1.0))
    round_the_loop = np.array([[0.9, 0.9, 1.0], [0.9, 11.1, 1.0], [11.1, 11.1, 1.0], [11.1, 0.9, 1.0],
                               [4.0, 0.9, 1.0]])
    assert ctx.robot.planner.validity.path_is_valid(round_the_loop)
    long_plan = PlanResult(PlanStatus.EXACT, round_the_loop, length_m=path_length(round_the_loop))
    assert _goes_round(ctx.robot, long_plan, ctx.robot.params)
    short = round_the_loop[[0, -1]]
    assert not _goes_round(ctx.robot, PlanResult(PlanStatus.EXACT, short, length_m=path_length(short)),
                           ctx.robot.params)

def _wall_world(wall_y_max: float):
    """A straight 16 x 4 x 2.4 m tunnel mapped without its wall at x = 8 (y from 0 to wall_y_max)."""
    tunnel = boxes_mesh([((0, 0, 0), (16, 4, 2.4))])
    open_scene = mesh_scene("open", tunnel, START)
    vmap, _ = map_scene(open_scene, [(x, y, 1.2) for x in (1, 2, 5, 8, 11, 14) for y in (1.0, 3.0)])
    wall = trimesh.creation.box(bounds=np.array([[7.9, 0.0, 0.0], [8.1, wall_y_max, 2.4]]))
    walled = mesh_scene("walled", trimesh.util.concatenate([tunnel, wall]), START)
    return walled, vmap, ToFSensor(walled, seed=2), wall


def test_wall_discovered_in_flight_triggers_replan_and_is_never_crossed():
    scene, vmap, sensor, wall = _wall_world(wall_y_max=2.5)  # leaves a 1.5 m gap at y > 2.5
    ctx = make_ctx(vmap, sensor, start=(1.0, 1.0, 1.2))
    goal = np.array([14.0, 1.0, 1.2])
    assert ctx.robot.planner.plan(ctx.robot.drone.position, goal).message == "direct"  # the map believes it is open
    events, out = ctx.go(goal)
    assert out.result is NavResult.EXECUTED, out.message
    assert out.stats.replans >= 1 and out.stats.planner_calls >= 2
    assert sum(isinstance(e, PlanEvent) for e in events) == out.stats.planner_calls
    samples = densify(out.flown, 0.02)
    crossing = samples[np.abs(samples[:, 0] - 8.0) < 0.1]
    assert len(crossing) and crossing[:, 1].min() > 2.5 + RADIUS, "went through the wall"
    assert mesh_distance(scene, samples).min() >= RADIUS


def test_wall_closing_the_tunnel_gives_path_not_found_before_it():
    _, vmap, sensor, _ = _wall_world(wall_y_max=4.0)
    ctx = make_ctx(vmap, sensor, start=(1.0, 1.0, 1.2), time_limit_s=0.2)
    _, out = ctx.go(np.array([14.0, 1.0, 1.2]))
    assert out.result is NavResult.PATH_NOT_FOUND
    assert out.flown[:, 0].max() < 8.0 - RADIUS


def test_goal_in_wall_moves_to_valid_state_goal_far_in_unknown_fails(corridor):
    _, vmap, sensor = corridor
    ctx = make_ctx(vmap, sensor)
    _, out = ctx.go(np.array([6.0, 2.05, 1.2]))  # in the side wall
    assert out.result is NavResult.EXECUTED, out.message
    assert ctx.robot.planner.is_valid(out.goal.position[None])[0]
    assert np.linalg.norm(out.goal.position - [6, 2, 1.2]) < 1
    _, out = ctx.go(np.array([6.0, 9.0, 1.2]))  # unknown, metres from any free voxel
    assert out.result is NavResult.PATH_NOT_FOUND and out.goal is None


def test_drifted_start_recovers_to_nearest_valid_state(corridor):
    _, vmap, sensor = corridor
    drifted = np.array([5.0, 0.3, 1.2])  # 0.3 m from the wall y = 0: too close
    ctx = make_ctx(vmap, sensor, start=drifted)
    assert not ctx.robot.planner.is_valid(drifted[None])[0]
    _, out = ctx.go(np.array([9.0, 1.0, 1.2]))
    assert out.result is NavResult.EXECUTED, out.message
    assert ctx.robot.planner.is_valid(out.flown[1][None])[0] and np.linalg.norm(out.flown[1] - drifted) < 1.5


def test_empty_map_and_timeout_are_typed_results():
    empty = GridMap(np.zeros((30, 30, 10), np.int8))
    _, out = make_ctx(empty, None, start=(1, 1, 1)).go(np.array([3.0, 3.0, 1.0]))
    assert out.result is NavResult.PATH_NOT_FOUND
    g = np.full((40, 20, 10), OCCUPIED, np.int8)
    g[1:15, 1:-1, 1:-1] = FREE
    g[25:39, 1:-1, 1:-1] = FREE
    g[15:25] = UNKNOWN
    ctx = make_ctx(GridMap(g), None, start=(1.5, 2.0, 1.0), time_limit_s=0.05, check_power=False)
    events, out = ctx.go(np.array([6.5, 2.0, 1.0]))
    assert out.result is NavResult.PATH_NOT_FOUND
    assert out.message.startswith(("TIMEOUT", "NOT_FOUND"))
    assert isinstance(events[-1], PlanEvent) and events[-1].status in ("TIMEOUT", "NOT_FOUND")


def test_a_goal_the_way_home_grid_does_not_connect_costs_no_planner_call():
    g = np.full((40, 20, 10), OCCUPIED, np.int8)
    g[1:15, 1:-1, 1:-1] = FREE
    g[25:39, 1:-1, 1:-1] = FREE  # a second free room behind unknown space: no way there
    g[15:25] = UNKNOWN
    ctx = make_ctx(GridMap(g), None, start=(1.5, 2.0, 1.0))
    events, out = ctx.go(np.array([6.5, 2.0, 1.0]))
    assert out.result is NavResult.PATH_NOT_FOUND and "known free space" in out.message
    assert out.stats.planner_calls == 0 and not any(isinstance(e, PlanEvent) for e in events)


def test_abort_flag_stops_flight(corridor):
    _, vmap, sensor = corridor
    ctx = make_ctx(vmap, sensor)
    polls = iter(range(1000))
    ctx.robot.commands.stop_flying = lambda: next(polls) >= 5  # type: ignore[method-assign]
    _, out = ctx.go(np.array([11.0, 8.0, 1.2]))
    assert out.result is NavResult.ABORTED
    assert 0 < ctx.robot.drone.path_length_m < 2.0


def test_region_goal_uses_set_goal(corridor):
    _, vmap, sensor = corridor
    from plan_fixtures import cluster_at

    clusters = [cluster_at(4, vmap, (11.0, 9.9, 1.2), 0.2), cluster_at(5, vmap, (3.0, 1.0, 1.2), 0.9)]
    ctx = make_ctx(vmap, sensor)
    _, out = ctx.go(NavGoal(region_type="branch", clusters=clusters))
    assert out.result is NavResult.EXECUTED and out.goal.cluster_id == 4
    assert out.stats.frontier_time_s > 0


def test_expand_map_scans_in_place_and_keeps_the_snapshot_in_step(corridor):
    from explorer.planning import expand_map

    _, vmap, sensor = corridor
    ctx = make_ctx(vmap, sensor)
    ctx.robot.planner.validity.snapshot()
    events, update = drive(expand_map(ctx.world, ctx.robot))
    assert [type(e) for e in events][:2] == [ScanEvent, MapUpdateEvent]
    assert ctx.robot.log.stats.scans == 1 and ctx.robot.drone.path_length_m == 0.0
    assert update.changed_voxels == 0 or ctx.robot.planner.validity._dirty  # noted for the next snapshot


def test_frontiers_are_noted_each_scan_and_sent_once_per_simulated_second(corridor):
    """The frontier tracker is lazy: Navigate notes each scan's change and sends a FrontiersEvent at most
    once per simulated second (plus one when the flight ends); the clusters read then are what an
    eager update every scan gives."""
    from explorer.common.events import FrontiersEvent
    from explorer.mapping import FrontierTracker

    _, vmap, sensor = corridor
    ctx = make_ctx(vmap, sensor, scan_spacing_m=None)
    ctx.world.frontiers.recompute_all()
    events, out = ctx.go(np.array([9.0, 1.4, 1.0]))
    assert out.result is NavResult.EXECUTED, out.message
    sent = [e for e in events if isinstance(e, FrontiersEvent)]
    scans = [e for e in events if isinstance(e, ScanEvent)]
    assert len(scans) >= 30 and 2 <= len(sent) < len(scans) / 3
    times = [e.time_s for e in sent]
    assert all(b - a >= 1.0 - 1e-6 for a, b in zip(times[:-2], times[1:-1], strict=True))
    assert events[-1] is sent[-1] or not ctx.robot.log.feed.stale
    eager = FrontierTracker(vmap)
    eager.recompute_all()
    assert np.array_equal(eager.frontier_voxel_indices(), ctx.world.frontiers.frontier_voxel_indices())
    assert {c["id"] for c in sent[-1].clusters} == {c.id for c in ctx.world.frontiers.clusters}


def test_frontier_events_are_rate_limited_in_wall_time_only_with_measured_thinking(corridor):
    """With measured think time a FrontiersEvent while flying also waits frontiers_event_min_wall_s of
    wall-clock time (a viewer sees a few a second); the one at the end of the flight always goes out.
    A fixed think time keeps the simulated-time schedule, so its event stream does not depend on the
    machine."""
    from explorer.common.events import FrontiersEvent

    _, vmap, sensor = corridor
    counts = {}
    for think in (None, 0.1):
        ctx = make_ctx(vmap, sensor, scan_spacing_m=None, think_time_s=think, frontiers_event_min_wall_s=1e9)
        ctx.world.frontiers.recompute_all()
        events, out = ctx.go(np.array([9.0, 1.4, 1.0]))
        assert out.result is NavResult.EXECUTED, out.message
        counts[think] = sum(isinstance(e, FrontiersEvent) for e in events)
    assert counts[None] <= 2 < counts[0.1]


def test_valid_prefix_counts_the_configurations_before_the_conflict():
    from explorer.planning.flight import _valid_prefix

    remaining = np.array([[0.0, 0, 0], [1, 0, 0], [2, 0, 0], [3, 0, 0]])  # 4 samples a segment at 0.25 m
    assert _valid_prefix(remaining, 9, 0.25) == 2  # inside the last segment: its start vertex is fine
    assert _valid_prefix(remaining, 8, 0.25) == 1  # the last segment's start vertex itself is invalid
    assert _valid_prefix(remaining, 2, 0.25) == 0  # already the first segment: nothing to fly
