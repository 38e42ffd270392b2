"""Regions end to end on bundled scenes: scans from scripted positions (test scaffolding: tunnel
centres from the scene's network nodes), the real sensor, map and frontier tracker."""

from __future__ import annotations

import networkx as nx
import numpy as np
import pytest

from explorer.mapping import FrontierTracker, VoxelMap
from explorer.mapping.region_types import RegionType, Shape
from explorer.mapping.regions import RegionTracker
from explorer.scene import load_scene
from explorer.sim.sensor import ToFSensor


def _fly(name: str, route: list[str], margin_m: float = 0.0, step_m: float = 4.0) -> RegionTracker:
    scene = load_scene(name)
    nodes = scene.network.nodes
    vmap = VoxelMap(scene.bounds_min - margin_m, scene.bounds_max + margin_m)
    sensor = ToFSensor(scene, seed=0)
    frontiers = FrontierTracker(vmap)
    tracker = RegionTracker(vmap, scene.robot.radius_m, scene.sensor.range_m)
    points = [np.asarray(scene.start, float)]
    for a, b in zip(route[:-1], route[1:], strict=True):
        pa, pb = np.asarray(nodes[a], float), np.asarray(nodes[b], float)
        k = max(1, int(np.ceil(np.linalg.norm(pb - pa) / step_m)))
        points += [pa + (pb - pa) * t for t in np.linspace(0, 1, k + 1)[1:]]
    for i, p in enumerate(points):
        frontiers.update(vmap.insert_scan(sensor.scan(p, time_s=float(i))))
        tracker.update(p, frontiers.clusters, float(i))
    return tracker


def test_tjunction_from_its_centre_is_three_branches_at_one_junction():
    # the scene's bounds lie on its walls; a map with a margin records those walls
    tracker = _fly("tjunction", [], margin_m=1.0)
    known = [r for r in tracker.regions.values() if r.known]
    junctions = [r for r in known if r.shape == Shape.JUNCTION]
    branches = [r for r in known if r.shape != Shape.JUNCTION]
    assert len(junctions) == 1 and len(branches) == 3
    assert all(r.type == RegionType.BRANCH for r in known)
    j = junctions[0].id
    assert {frozenset((j, b.id)) for b in branches} <= tracker.connections
    assert tracker.region_at(np.array([0.0, 0.0, 1.25])) == j
    widths = sorted(e.width_m for e in tracker.entrances.values() if j in e.regions)
    assert len(widths) == 3 and widths[0] > 0.6 and widths[-1] < 2.8  # 2.5 m tunnels: feasible
    assert widths[1] > 2.0


@pytest.mark.timeout(120)
def test_mine_loops_loops_are_cycles_without_duplicates():
    tracker = _fly("mine-loops", ["west", "a", "b", "e", "f", "c", "d", "a"])
    known = [r for r in tracker.regions.values() if r.known]
    graph = nx.Graph()
    graph.add_nodes_from(r.id for r in known)
    graph.add_edges_from(tuple(c) for c in tracker.connections if all(tracker.regions[x].known for x in c))
    cycles = nx.cycle_basis(graph)
    assert len(cycles) == 2  # a-b-c-d and b-e-f-c, each once
    # the four junctions a, b, c, d are four regions, each once
    scene = load_scene("mine-loops")
    at = {n: tracker.region_at(np.asarray(scene.network.nodes[n], float)) for n in "abcd"}
    assert len(set(at.values())) == 4
    assert all(tracker.regions[r].shape == Shape.JUNCTION for r in at.values())
    # no two regions share space: their volumes add up to at most the mapped free volume
    assert sum(r.volume_m3 for r in known) <= tracker.vmap.free_volume_m3 + 1e-6
