"""Regions on synthetic occupancy grids with known answers (junctions, chambers, squeezes, loops)."""

from __future__ import annotations

import networkx as nx
import numpy as np
import pytest
from test_regions_support import GridMap, carve, frontier_clusters, tunnel_x, tunnel_y

from explorer.regions import RegionTracker, RegionType, RingParams, Shape
from explorer.regions.rings import count_arcs, eval_point
from explorer.regions.segment import coarsen_states, segment_states

RES = 0.2
T_BOXES = [tunnel_x(1, 29, 10, 2.5), tunnel_y(10, 29, 15, 2.5)]
CHAMBER_BOXES = [((10, 11, 1), (20, 19, 5)), tunnel_x(20, 29, 15, 3, 2.6), tunnel_y(1, 11, 15, 3.0, 2.6),
                 tunnel_y(19, 22, 17, 0.5, h=0.6), tunnel_y(22, 29, 17, 2.5)]


def test_count_arcs_is_circular():
    ring = np.array([1, 1, 0, 0, 1, 1, 1, 0, 1], bool)  # the last run wraps onto the first
    assert count_arcs(ring, 1) == 2
    assert count_arcs(np.ones(8, bool), 1) == 0
    assert count_arcs(np.array([1, 1, 0, 0, 0, 1, 0, 0], bool), 2) == 1  # a one-ray arc is no exit


@pytest.mark.parametrize("factor", [1, 2])
def test_t_junction_is_one_junction_and_three_tunnels(factor):
    states = coarsen_states(carve((30, 30, 5), RES, T_BOXES), factor)
    seg = segment_states(states, RES * factor)
    shapes = sorted(s.shape.value for s in seg.segments.values())
    assert shapes == ["junction", "tunnel", "tunnel", "tunnel"]
    junction = next(k for k, s in seg.segments.items() if s.shape == Shape.JUNCTION)
    assert len(seg.entrances) == 3
    assert all(junction in (e.a, e.b) for e in seg.entrances)


def test_eval_point_by_ray_casting():
    states = carve((30, 30, 6), RES, CHAMBER_BOXES)
    assert eval_point(states, np.array([75, 75, 15]), RES) == Shape.CHAMBER   # chamber centre (15, 15, 3)
    assert eval_point(states, np.array([130, 75, 9]), RES) == Shape.TUNNEL    # east tunnel (26, 15, 1.8)
    t = carve((30, 30, 5), RES, T_BOXES)
    assert eval_point(t, np.array([75, 50, 12]), RES, RingParams(), 1.25) == Shape.JUNCTION


def test_chamber_is_void_and_squeeze_is_narrower_than_the_drone():
    vmap = GridMap(carve((30, 30, 6), RES, CHAMBER_BOXES), RES)
    tracker = RegionTracker(vmap, robot_radius_m=0.3, sensor_range_m=10.0)
    tracker.update(np.array([15.0, 15.0, 2.5]), [], 0.0)
    chamber = tracker.region_at(np.array([15.0, 15.0, 3.0]))
    assert tracker.regions[chamber].type == RegionType.VOID
    assert tracker.eval_region(np.array([15.0, 15.0, 3.0])) == RegionType.VOID
    east = tracker.region_at(np.array([26.0, 15.0, 2.0]))
    assert tracker.regions[east].type == RegionType.BRANCH and east != chamber
    assert 250 < tracker.regions[chamber].volume_m3 < 380  # 10 x 8 x 4 m plus its mouths
    beyond = tracker.region_at(np.array([17.0, 26.0, 2.0]))
    squeeze = [e for e in tracker.entrances.values() if chamber in e.regions and e.width_m < 0.6]
    assert len(squeeze) == 1 and 0.2 < squeeze[0].width_m < 0.6
    assert frozenset((chamber, east)) in tracker.connections
    wide = [e for e in tracker.entrances.values() if e.width_m >= 0.6]
    assert all(2.2 < e.width_m < 3.2 for e in wide)
    assert beyond is not None and beyond != chamber


def test_opening_becomes_an_unexplored_region_then_the_region_behind_it():
    full = carve((30, 30, 5), RES, T_BOXES)
    seen = carve((30, 30, 5), RES, T_BOXES, unknown_boxes=[((0, 16, 0), (30, 30, 5))])
    vmap = GridMap(seen, RES)
    tracker = RegionTracker(vmap, 0.3, 10.0)
    tracker.update(np.array([15.0, 10.0, 2.5]), frontier_clusters(seen, RES), 0.0)
    unexplored = [r for r in tracker.regions.values() if not r.known]
    assert len(unexplored) == 1 and unexplored[0].type == RegionType.ENTRY
    hidden = unexplored[0].id
    assert tracker.frontiers_of(hidden)
    ent = tracker.entrances[unexplored[0].entrance_ids[0]]
    assert ent.width_m > 2.0 and hidden in ent.regions
    known_before = {r.id for r in tracker.regions.values() if r.known}
    vmap.states_grid = full
    upd = tracker.update(np.array([15.0, 20.0, 2.5]), frontier_clusters(full, RES), 1.0)
    assert hidden in tracker.regions or any(old == hidden for old, _ in upd.merged)
    assert known_before <= set(tracker.regions)  # ids stay
    assert all(r.known for r in tracker.regions.values())
    assert not any(tracker.frontiers_of(r) for r in tracker.regions)


def test_regions_at_many_points_equals_region_at_each():
    seen = carve((30, 30, 5), RES, T_BOXES, unknown_boxes=[((0, 16, 0), (30, 30, 5))])
    tracker = RegionTracker(GridMap(seen, RES), 0.3, 10.0)
    tracker.update(np.array([15.0, 10.0, 2.5]), frontier_clusters(seen, RES), 0.0)
    points = np.random.default_rng(0).uniform([0, 0, 0], [30, 30, 5], (400, 3))
    points[:3] = [[15.0, 10.0, 2.5], [15.0, 17.5, 2.0], [3.0, 10.0, 1.5]]  # a tunnel, the opening, an end
    got = tracker.regions_at(points)
    assert got == [tracker.region_at(p) for p in points]
    assert any(r is not None and not tracker.regions[r].known for r in got)  # an unexplored one, too
    assert None in got and len(set(got)) >= 3


def test_loop_closing_is_recognised_without_duplicates():
    # two T junctions joined by two parallel tunnels: a loop, seen first from one side only
    boxes = [tunnel_x(1, 29, 5, 2.5), tunnel_x(1, 29, 25, 2.5), tunnel_y(5, 25, 8, 2.5), tunnel_y(5, 25, 22, 2.5)]
    full = carve((30, 30, 5), RES, boxes)
    half = carve((30, 30, 5), RES, boxes, unknown_boxes=[((0, 15, 0), (30, 30, 5))])
    vmap = GridMap(half, RES)
    tracker = RegionTracker(vmap, 0.3, 10.0)
    tracker.update(np.array([15.0, 5.0, 2.5]), frontier_clusters(half, RES), 0.0)
    first = set(tracker.regions)
    vmap.states_grid = full
    tracker.update(np.array([15.0, 25.0, 2.5]), frontier_clusters(full, RES), 1.0)
    known = [r for r in tracker.regions.values() if r.known]
    assert all(r.known for r in tracker.regions.values())
    graph = nx.Graph(list(tuple(c) for c in tracker.connections))
    assert len(nx.cycle_basis(graph)) == 1
    assert sum(r.shape == Shape.JUNCTION for r in known) == 4
    # every known voxel is in exactly one region: the volumes add up to the free volume
    assert sum(r.volume_m3 for r in known) == pytest.approx((full == 1).sum() * RES**3, rel=0.02)
    assert tracker.regions.keys() & first  # some ids survived the update
