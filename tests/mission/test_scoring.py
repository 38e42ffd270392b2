"""Scoring against ground truth: coverage of the feasible free space, hazard entry, and the ratios to
the oracle's tour."""

import numpy as np
import pytest
import trimesh

from explorer.mapping import VoxelMap
from explorer.mission.scoring import (
    coverage,
    coverage_target,
    entered_hazard,
    oracle_ratios,
    reachable_frontier_count,
)
from explorer.scene import load_scene, scene_from_mesh
from explorer.sim.ground_truth import compute_ground_truth
from explorer.sim.sensor import ToFSensor


def test_coverage_grows_with_scans_and_agrees_across_grids():
    scene = load_scene("corridor")
    truth = compute_ground_truth(scene, 0.2)
    target = coverage_target(truth)
    same = VoxelMap(scene.bounds_min, scene.bounds_max)
    shifted = VoxelMap(np.asarray(scene.bounds_min) - 0.2 * 3, scene.bounds_max)  # another origin, same voxels
    assert coverage(same, truth, target) == 0.0
    sensor = ToFSensor(scene, seed=0)
    values = []
    for x in (2.0, 8.0, 14.0):
        scan = sensor.scan(np.array([x, 0.0, 1.25]))
        same.insert_scan(scan)
        shifted.insert_scan(scan)
        values.append(coverage(same, truth, target))
    assert values == sorted(values) and values[-1] > 0.9
    assert abs(coverage(shifted, truth, target) - values[-1]) < 1e-9


def test_a_trajectory_through_a_hazard_is_caught():
    scene = load_scene("mine")
    truth = compute_ground_truth(scene, 0.2)
    assert not entered_hazard(np.array([[3.0, 0.0, 1.3], [10.0, 0.0, 1.3]]), truth)
    assert entered_hazard(np.array([[12.0, 0.0, 1.3], [12.0, -6.0, 1.3]]), truth)  # into the gas branch


def test_coverage_counted_in_place_equals_listing_the_free_voxels():
    scene = load_scene("mine")
    truth = compute_ground_truth(scene, 0.2)
    target = coverage_target(truth)
    vmap = VoxelMap(scene.bounds_min, scene.bounds_max)
    sensor = ToFSensor(scene, seed=0)
    for dx in (0.0, 6.0, 12.0):
        vmap.insert_scan(sensor.scan(np.asarray(scene.start, float) + [dx, 0.0, 0.0]))
        idx = vmap.free_voxel_indices()
        assert vmap.free_voxels_in(np.ones(tuple(vmap.shape), bool)) == len(idx) == vmap.free_voxel_count
        listed = int(np.count_nonzero(target[idx[:, 0], idx[:, 1], idx[:, 2]]))
        assert vmap.free_voxels_in(target) == listed
        assert coverage(vmap, truth, target) == listed / int(np.count_nonzero(target))


def test_a_finished_mission_is_measured_against_the_oracle(fly):
    from explorer.oracle import compute_oracle

    mission, events = fly("corridor", budget_s=30.0)
    tour = compute_oracle(mission.scene, truth=mission.truth)
    m = mission.metrics()
    assert m.path_over_oracle == pytest.approx(m.path_length_m / tour.tour_m)
    assert m.time_over_oracle == pytest.approx(m.exploration_time_s / tour.time_s)
    assert events[-1].metrics["path_over_oracle"] == m.path_over_oracle
    assert m.to_dict()["time_over_oracle"] == m.time_over_oracle


def test_an_unfinished_mission_or_a_scene_without_a_tour_has_no_ratios():
    from explorer.mission import Mission, MissionConfig

    mission = Mission(load_scene("corridor"), MissionConfig(think_time_s=0.05, budget_s=10.0))
    events = mission.run()
    next(events)
    unfinished = mission.metrics()
    events.close()
    mission.robot.sensor.close()
    assert unfinished.path_over_oracle is None and unfinished.time_over_oracle is None
    box = trimesh.creation.box(extents=[0.4, 0.4, 0.4])  # no room for the robot: no tour
    box.apply_translation([0.2, 0.2, 0.2])
    cupboard = scene_from_mesh("cupboard", box.vertices, box.faces, np.full(3, 0.2), bounds_min=np.zeros(3),
                               bounds_max=np.full(3, 0.4))
    assert oracle_ratios(cupboard, compute_ground_truth(cupboard, 0.2), 5.0, 5.0) == (None, None)


def test_a_scene_whose_oracle_tour_is_shorter_than_the_drone_has_no_ratio():
    """`tjunction`: home sees 99 % of it, the oracle's tour is 0.2 m, and a ratio to it (a 46 m
    mission read 268) says nothing."""
    scene = load_scene("tjunction")
    assert oracle_ratios(scene, compute_ground_truth(scene, 0.2), 46.0, 47.0) == (None, None)


def test_reachable_frontier_is_frontier_next_to_unseen_feasible_space():
    from explorer.mapping import FrontierTracker

    scene = load_scene("corridor")
    truth = compute_ground_truth(scene, 0.2)
    vmap = VoxelMap(scene.bounds_min, scene.bounds_max)
    frontiers = FrontierTracker(vmap)
    frontiers.note(vmap.insert_scan(ToFSensor(scene, seed=0).scan(np.array([2.0, 0.0, 1.25]))))
    frontiers.flush()
    idx = frontiers.frontier_voxel_indices()
    reachable = reachable_frontier_count(vmap, idx, truth)
    assert 0 < reachable < len(idx)  # the corridor goes on beyond the scan; the walls' skin borders nothing
    assert reachable_frontier_count(vmap, np.zeros((0, 3), np.int64), truth) == 0


def test_an_explored_end_is_early_by_the_map_at_the_turn_home():
    from explorer.mission.metrics import Metrics

    def ended(reason: str, coverage: float, at_turn: float, reachable: int) -> Metrics:
        return Metrics(end_reason=reason, coverage=coverage, coverage_at_turn=at_turn,
                       frontier_reachable_at_turn=reachable)

    done = ended("explored", 0.99, 0.97, 0)
    assert not done.explored_early
    assert ended("explored", 0.99, 0.9, 0).explored_early  # the way home raised the coverage, not exploring
    assert ended("explored", 0.99, 0.99, 4).explored_early
    assert not ended("budget", 0.5, 0.5, 9).explored_early
    assert Metrics(end_reason="explored", coverage=0.9).explored_early  # no turn scored: the end's coverage
    assert done.to_dict()["explored_early"] is False


def test_a_mission_scores_its_map_when_it_turns_home(fly):
    mission, events = fly("corridor")
    m = mission.metrics()
    assert m.end_reason.startswith("explored")
    assert m.coverage_at_turn is not None and 0.9 < m.coverage_at_turn <= m.coverage + 1e-9
    assert m.frontier_reachable_at_turn == 0 and not m.explored_early and m.frontier_reachable_left == {}
    assert events[-1].metrics["frontier_reachable_at_turn"] == 0


def test_the_frontier_a_budget_left_is_scored_by_its_fate(fly):
    mission, _ = fly("corridor", budget_s=12.0)
    m = mission.metrics()
    assert m.end_reason.startswith("budget") and m.frontier_reachable_at_turn > 0
    assert m.frontier_reachable_left and set(m.frontier_reachable_left) <= set(m.frontier_left)
    assert all(0 < n <= m.frontier_left[fate] for fate, n in m.frontier_reachable_left.items())
