"""Planning and Navigate in the bundled `corridor` and `tjunction` scenes: paths and flights are
collision-free against the ground-truth mesh with the robot radius."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from plan_fixtures import FAST_SENSOR, map_scene, mesh_distance, network_scan_points

from explorer.common.clock import MissionClock
from explorer.common.results import NavResult
from explorer.planning import (
    MotionPlanner,
    NavParams,
    PlanStatus,
    Robot,
    densify,
    navigate,
)
from explorer.scene import load_scene
from explorer.sim.drone import Drone
from explorer.world import WorldModel
from tests.drive import drive


def _mapped(name: str):
    scene = dataclasses.replace(load_scene(name), sensor=FAST_SENSOR)
    vmap, sensor = map_scene(scene, network_scan_points(scene, 2.0))
    return scene, vmap, sensor


@pytest.fixture(scope="module")
def tjunction():
    return _mapped("tjunction")


@pytest.fixture(scope="module")
def corridor():
    return _mapped("corridor")


def _node(scene, name, dz=0.0):
    return np.asarray(scene.network.nodes[name], float) + [0, 0, dz]


@pytest.mark.parametrize(("a", "b"), [("east", "south"), ("west", "east"), ("south", "west")])
def test_tjunction_paths_clear_the_walls(tjunction, a, b):
    scene, vmap, _ = tjunction
    planner = MotionPlanner(vmap, scene.robot.radius_m)
    start, goal = _node(scene, a) * [0.85, 0.85, 1], _node(scene, b) * [0.85, 0.85, 1]
    result = planner.plan(start, goal)
    assert result.status is PlanStatus.EXACT, result.message
    assert planner.is_valid(densify(result.path, 0.05)).all()
    assert mesh_distance(scene, densify(result.path, 0.02)).min() >= scene.robot.radius_m


def test_corridor_path_clears_the_walls(corridor):
    scene, vmap, _ = corridor
    planner = MotionPlanner(vmap, scene.robot.radius_m)
    result = planner.plan(np.asarray(scene.start, float), np.array([13.5, 0.4, 0.9]))
    assert result.status is PlanStatus.EXACT, result.message
    assert mesh_distance(scene, densify(result.path, 0.02)).min() >= scene.robot.radius_m


def test_navigate_flies_the_tjunction_collision_free(tjunction):
    scene, vmap, sensor = tjunction
    start, goal = _node(scene, "east") * [0.85, 1, 1], _node(scene, "south") * [1, 0.85, 1]
    planner = MotionPlanner(vmap, scene.robot.radius_m)
    robot = Robot(drone=Drone(start, scene.robot), sensor=sensor, clock=MissionClock(think_time_s=0.1),
                  planner=planner, home=start.copy(), params=NavParams(scan_spacing_m=0.5))
    gen = navigate(WorldModel.create(vmap, scene.robot.radius_m, scene.sensor.range_m), robot, goal)
    _, out = drive(gen)
    assert out.result is NavResult.EXECUTED, out.message
    assert mesh_distance(scene, densify(out.flown, 0.02)).min() >= scene.robot.radius_m
