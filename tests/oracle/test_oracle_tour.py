"""The oracle's tour: OR-Tools on a cost matrix, the travel graph's geodesics and straightened legs."""

from __future__ import annotations

import numpy as np
import pytest

from explorer.oracle.tour import solve_tour, tour_cost
from explorer.oracle.travel import build_travel_graph, polyline_length, segment_clear, shortcut_path
from explorer.scene import load_scene
from explorer.sim.ground_truth import compute_ground_truth


def test_points_on_a_circle_are_toured_round_the_circle() -> None:
    angles = np.random.default_rng(3).permutation(np.linspace(0, 2 * np.pi, 12, endpoint=False))
    points = np.c_[np.cos(angles), np.sin(angles)] * 10.0
    cost = np.linalg.norm(points[:, None] - points[None], axis=2)
    order = solve_tour(cost, time_limit_s=0.5)
    assert order[0] == 0 and sorted(order) == list(range(12))
    assert tour_cost(cost, order) == pytest.approx(12 * 2 * 10.0 * np.sin(np.pi / 12), rel=1e-3)  # the 12-gon


def test_tiny_tours_need_no_solver_and_a_quick_solve_is_a_tour() -> None:
    assert solve_tour(np.zeros((1, 1))) == [0]
    assert solve_tour(np.array([[0.0, 2.0], [2.0, 0.0]])) == [0, 1]
    cost = np.abs(np.subtract.outer(np.arange(6.0), np.arange(6.0)))  # points on a line
    order = solve_tour(cost, quick=True)
    assert tour_cost(cost, order) == pytest.approx(10.0)  # out to the far end and back
    with pytest.raises(ValueError):
        solve_tour(np.zeros((2, 3)))


def test_geodesics_along_the_corridor_are_its_straight_length() -> None:
    scene = load_scene("corridor")
    truth = compute_ground_truth(scene)
    graph = build_travel_graph(truth, 2)
    a, b = np.array([2.1, 0.1, 1.3]), np.array([14.1, 0.1, 1.3])
    voxels = np.floor((np.stack([a, b]) - truth.origin) / truth.resolution_m).astype(np.int64)
    nodes = graph.node_at_voxels(voxels)
    assert np.all(nodes >= 0)
    grid_m = float(graph.distances(nodes[:1])[0, nodes[1]])
    assert grid_m == pytest.approx(12.0, abs=0.5)
    (cells,) = graph.paths(int(nodes[0]), nodes[1:])
    raw = np.vstack([a[None], graph.cell_centres(cells[1:-1]), b[None]])
    straight = shortcut_path(truth, raw)
    assert polyline_length(straight) == pytest.approx(12.0, abs=0.05) and len(straight) == 2


def test_a_segment_through_the_wall_is_not_clear() -> None:
    scene = load_scene("tjunction")
    truth = compute_ground_truth(scene)
    east, south = np.array([6.0, 0.0, 1.25]), np.array([0.0, -6.0, 1.25])
    assert not segment_clear(truth, east, south)  # the straight line cuts the rock between the arms
    assert segment_clear(truth, east, np.array([0.0, 0.0, 1.25]))
    path = shortcut_path(truth, np.array([east, [0.0, 0.0, 1.25], south]))
    assert polyline_length(path) == pytest.approx(12.0, abs=1e-6)  # the corner stays
