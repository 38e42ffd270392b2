"""The oracle on tiny scenes whose answer can be checked by hand, and its sight against the drone's map."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import trimesh

from explorer.mapping import VoxelMap
from explorer.oracle import compute_oracle, coverage_target
from explorer.oracle.visibility import Visibility
from explorer.scene import load_scene, scene_from_mesh
from explorer.sim.ground_truth import compute_ground_truth
from explorer.sim.sensor import ToFSensor

DEAD_END_X = 16.25  # the corridor's end wall (the tunnel runs to x = 15, half its 2.5 m width beyond)


@pytest.fixture(scope="module")
def corridor_tour():
    return compute_oracle(load_scene("corridor"), disk_cache=False)


def with_range(scene, range_m: float):
    return dataclasses.replace(scene, sensor=dataclasses.replace(scene.sensor, range_m=range_m))


def test_a_dead_end_is_entered_until_the_sensor_reaches_its_end(corridor_tour) -> None:
    scene = load_scene("corridor")
    tour = corridor_tour
    need_x = DEAD_END_X - scene.sensor.range_m  # from there the end wall is within range
    hand = 2 * (need_x - scene.start[0])  # there and back: 8.5 m
    assert tour.n_viewpoints == 1
    assert need_x - 0.3 <= tour.viewpoints[1][0] <= need_x + 0.6
    assert hand - 0.6 <= tour.tour_m <= hand + 1.2
    assert tour.coverage >= 0.99 and tour.coverage_goal == 0.99
    assert tour.time_s == pytest.approx(tour.tour_m / scene.robot.max_speed_mps)


def test_the_coverage_curve_steps_up_along_the_tour(corridor_tour) -> None:
    curve = np.array(corridor_tour.coverage_curve())
    assert curve[0, 0] == 0.0 and curve[0, 1] == pytest.approx(corridor_tour.home_coverage, abs=1e-6)
    assert np.all(np.diff(curve[:, 0]) >= 0) and np.all(np.diff(curve[:, 1]) >= 0)
    assert curve[-1, 0] == pytest.approx(corridor_tour.time_s)
    assert curve[-1, 1] == pytest.approx(corridor_tour.coverage, abs=1e-6)


def test_each_arm_of_a_junction_is_entered_to_within_range_of_its_end() -> None:
    scene = with_range(load_scene("tjunction"), 4.0)
    tour = compute_oracle(scene, disk_cache=False)
    arm_end = 8.0 + 1.25  # each arm: 8 m from the junction plus half its width
    need = arm_end - scene.sensor.range_m
    xy = tour.viewpoints[:, :2]
    depth = {"east": xy[:, 0].max(), "west": -xy[:, 0].min(), "south": -xy[:, 1].min()}
    assert all(need - 0.8 <= d <= need + 0.5 for d in depth.values()), depth
    out_and_back = 2 * 3 * need  # each arm there and back from the junction: 31.5 m
    assert 0.8 * out_and_back <= tour.tour_m <= out_and_back + 1.0  # less: legs cut the junction's corners
    assert tour.coverage >= 0.99


def test_home_that_sees_nearly_everything_leaves_a_short_tour() -> None:
    tour = compute_oracle(load_scene("tjunction"), disk_cache=False)  # 10 m range, 9.25 m arms
    assert tour is not None and tour.home_coverage > 0.95 and tour.tour_m < 2.0 and tour.coverage >= 0.99


def test_what_a_viewpoint_sees_is_what_the_map_marks_free_from_there() -> None:
    scene = load_scene("mine")
    scene = dataclasses.replace(scene, sensor=dataclasses.replace(scene.sensor, noise_std_m=0.0))
    truth = compute_ground_truth(scene)
    target = coverage_target(truth)
    vis = Visibility(scene, target, truth.origin, truth.resolution_m)
    sensor = ToFSensor(scene, seed=0)
    for point in ([3.0, 0.0, 1.3], [30.0, 16.0, 1.3]):
        vmap = VoxelMap(scene.bounds_min, scene.bounds_max)
        vmap.insert_scan(sensor.scan(np.array(point)))
        free = np.zeros(target.shape, dtype=bool)
        free[tuple(vmap.free_voxel_indices().T)] = True
        mapped = set(np.flatnonzero(free[target]).tolist())
        seen = set(vis.seen_from(np.array(point)).tolist())
        assert len(mapped ^ seen) <= 0.02 * len(mapped)
    sensor.close()


def test_no_room_for_the_robot_means_no_oracle() -> None:
    box = trimesh.creation.box(extents=[0.4, 0.4, 0.4])  # narrower than the robot's 0.6 m
    box.apply_translation([0.2, 0.2, 0.2])
    scene = scene_from_mesh("cupboard", box.vertices, box.faces, np.array([0.2, 0.2, 0.2]),
                            bounds_min=np.zeros(3), bounds_max=np.full(3, 0.4))
    assert compute_oracle(scene, disk_cache=False) is None
