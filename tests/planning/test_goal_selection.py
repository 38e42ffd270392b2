"""SetGoal per region type on hand-built maps (a known box room, a room half unknown)."""

from __future__ import annotations

from enum import Enum

import numpy as np
import pytest
from plan_fixtures import FREE, OCCUPIED, UNKNOWN, GridMap, cluster_at, room_grid

from explorer.planning import ValidityChecker, set_goal

RADIUS = 0.3
ROBOT = np.array([2.0, 4.0, 1.5])


class Kind(Enum):  # any enum whose values are the paper's names will do (RegionType is one)
    VOID = "void"
    BRANCH = "branch"
    ENTRY = "entry"


@pytest.fixture()
def room():
    vmap = room_grid()  # 12 x 8 x 3 m, walls one voxel thick
    clusters = [
        cluster_at(1, vmap, (11.7, 4.0, 1.5), obstacle_distance_m=0.2),  # far wall, far from robot
        cluster_at(2, vmap, (6.0, 7.7, 1.5), obstacle_distance_m=0.3),   # side wall, nearer the robot
        cluster_at(3, vmap, (6.0, 4.0, 1.5), obstacle_distance_m=3.0),   # mid-room, nearest the robot
    ]
    return vmap, clusters


def _check_valid(vmap, goal):
    assert ValidityChecker(vmap, RADIUS).is_valid(goal.position[None])[0]


def test_void_takes_near_wall_frontier_nearest_robot(room):
    vmap, clusters = room
    goal = set_goal(Kind.VOID, clusters, vmap, ROBOT, RADIUS)
    assert goal.cluster_id == 2 and goal.reason.startswith("void")
    _check_valid(vmap, goal)
    # held at the safety distance from the side wall (y = 7.8), on the robot's side of the frontier
    assert 7.8 - goal.position[1] >= RADIUS + 0.1 and np.linalg.norm(goal.position - goal.target) < 1.0


def test_branch_takes_frontier_farthest_from_robot_and_obstacles(room):
    vmap, clusters = room
    goal = set_goal("branch", clusters, vmap, ROBOT, RADIUS)
    assert goal.cluster_id == 1
    _check_valid(vmap, goal)
    assert goal.position[0] < 11.8 - RADIUS and goal.position[0] > 10.5


def test_no_type_takes_nearest_frontier(room):
    vmap, clusters = room
    goal = set_goal(None, clusters, vmap, ROBOT, RADIUS)
    assert goal.cluster_id == 3
    assert np.allclose(goal.position, clusters[2].centroid)  # mid-room: already valid, not moved


def test_entry_goes_to_middle_of_entrance(room):
    vmap, clusters = room
    entrance = type("Entrance", (), {"position": np.array([11.9, 4.0, 1.5])})()
    goal = set_goal(Kind.ENTRY, clusters, vmap, ROBOT, RADIUS, entrance=entrance)
    assert goal.cluster_id is None and "entrance" in goal.reason
    _check_valid(vmap, goal)
    assert np.linalg.norm(goal.position - entrance.position) < 1.0
    without = set_goal("entry", clusters, vmap, ROBOT, RADIUS)
    assert without.cluster_id == 3  # all the same size: the nearest
    clusters[0].size, clusters[2].size = 120, 15  # the far wall is where the region opens up
    opening = set_goal("entry", clusters, vmap, ROBOT, RADIUS)
    assert opening.cluster_id == 1 and "largest frontier, 120 voxels" in opening.reason
    _check_valid(vmap, opening)


def test_frontier_at_unknown_border_moves_into_known_free_space():
    g = np.full((60, 40, 15), OCCUPIED, np.int8)
    g[1:-1, 1:-1, 1:-1] = FREE
    g[40:, 1:-1, 1:-1] = UNKNOWN  # beyond x = 8 m nothing is known
    vmap = GridMap(g)
    frontier = cluster_at(7, vmap, (7.9, 4.0, 1.5), obstacle_distance_m=2.0)
    goal = set_goal("branch", [frontier], vmap, ROBOT, RADIUS)
    assert goal.cluster_id == 7
    _check_valid(vmap, goal)
    assert 8.0 - goal.position[0] >= RADIUS + 0.1  # kept off the unknown like off a wall
    assert goal.position[0] > 6.8  # but as near the frontier as validity allows


def test_falls_back_to_next_frontier_and_none_when_nothing_valid():
    g = np.full((60, 40, 15), OCCUPIED, np.int8)
    g[1:30, 1:-1, 1:-1] = FREE
    g[40:44, 20, 7] = FREE  # a sealed one-voxel pocket: no valid state near it
    vmap = GridMap(g)
    pocket = cluster_at(1, vmap, (8.4, 4.1, 1.5), obstacle_distance_m=0.0)
    reachable = cluster_at(2, vmap, (5.0, 4.0, 1.5), obstacle_distance_m=2.0)
    goal = set_goal("branch", [pocket, reachable], vmap, ROBOT, RADIUS)
    assert goal.cluster_id == 2
    assert set_goal("branch", [pocket], vmap, ROBOT, RADIUS) is None
    assert set_goal("void", [], vmap, ROBOT, RADIUS) is None


def test_unknown_region_type_is_misuse(room):
    with pytest.raises(ValueError):
        set_goal("cave", room[1], room[0], ROBOT, RADIUS)


def test_floor_and_ceiling_frontiers_come_last(room):
    vmap, clusters = room
    ceiling = cluster_at(9, vmap, (11.0, 6.0, 2.7), obstacle_distance_m=0.2)
    ceiling.direction = np.array([0.0, 0.0, 1.0])
    sideways = cluster_at(8, vmap, (4.0, 4.0, 1.5), obstacle_distance_m=0.5)
    sideways.direction = np.array([1.0, 0.0, 0.0])
    for kind in ("branch", "void", None, "entry"):
        assert set_goal(kind, [ceiling, sideways], vmap, ROBOT, RADIUS).cluster_id == 8
    floor = cluster_at(7, vmap, (ROBOT[0], ROBOT[1], 0.3), obstacle_distance_m=0.2)  # right under the robot
    floor.direction = np.array([0.0, 0.0, -1.0])
    assert set_goal("entry", [floor, sideways], vmap, ROBOT, RADIUS).cluster_id == 8  # the opening, not the pocket
    assert set_goal("entry", [floor], vmap, ROBOT, RADIUS).cluster_id == 7
    assert set_goal("branch", [ceiling], vmap, ROBOT, RADIUS).cluster_id == 9  # still taken when alone


def test_floor_frontier_goal_is_placed_where_the_camera_sees_it(room):
    vmap, _ = room
    floor = cluster_at(5, vmap, (6.0, 4.0, 0.3), obstacle_distance_m=0.1)
    floor.direction = np.array([0.0, 0.0, -1.0])
    blind = set_goal("branch", [floor], vmap, ROBOT, RADIUS)
    assert np.linalg.norm(blind.position[:2] - [6.1, 4.1]) < 0.3  # right over it: never seen
    seen = set_goal("branch", [floor], vmap, ROBOT, RADIUS, sensor_v_fov_deg=90.0)
    _check_valid(vmap, seen)
    d = seen.target - seen.position
    assert abs(d[2]) <= np.linalg.norm(d[:2])  # within 45 degrees of the horizontal
