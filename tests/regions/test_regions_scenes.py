"""Regions end to end on bundled scenes: scans from scripted positions (test scaffolding: tunnel
centres from the scene's network nodes), the real sensor, map and frontier tracker."""

from __future__ import annotations

import networkx as nx
import numpy as np
import pytest

from explorer.mapping import FrontierTracker, VoxelMap
from explorer.regions import RegionParams, RegionTracker, RegionType, Shape
from explorer.scene import load_scene
from explorer.sim.sensor import ToFSensor


def _assert_no_dangling(tracker: RegionTracker) -> None:
    for e in tracker.entrances.values():
        assert all(r in tracker.regions for r in e.regions if r is not None), e
    for c in tracker.connections:
        assert all(r in tracker.regions for r in c), c
    for r in tracker.regions.values():
        assert all(e in tracker.entrances for e in r.entrance_ids), r


def _fly(name: str, route: list[str], margin_m: float = 0.0, step_m: float = 4.0,
         extra: tuple = ()) -> RegionTracker:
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
    points += [np.asarray(p, float) for p in extra]
    for i, p in enumerate(points):
        frontiers.update(vmap.insert_scan(sensor.scan(p, time_s=float(i))))
        tracker.update(p, frontiers.clusters, float(i))
        _assert_no_dangling(tracker)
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
    # ... then back to f and up to the mouth of the 0.5 m passage to n0
    tracker = _fly("mine-loops", ["west", "a", "b", "e", "f", "c", "d", "a"],
                   extra=([35.0, 12.0, 1.2], [37.0, 12.0, 1.2]))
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
    # the 0.5 m passage f -> n0 (scene.yaml) is an entrance narrower than the drone (0.6 m) from the
    # region at f to a known region that reaches into the passage (f is at x = 36 m, n0 at 42 m)
    at_f = tracker.region_at(np.asarray(scene.network.nodes["f"], float))
    narrow = [e for e in tracker.entrances.values() if at_f in e.regions and e.width_m < 0.6
              and e.position[0] > 36.5 and abs(e.position[1] - 12.0) < 1.0]
    assert len(narrow) == 1
    beyond = next(r for r in narrow[0].regions if r != at_f)
    assert tracker.regions[beyond].known and tracker.regions[beyond].bbox_max[0] > 39.0
    assert frozenset((at_f, beyond)) in tracker.connections


@pytest.mark.timeout(120)
def test_mine_chamber_is_a_void_and_the_squeeze_an_entrance_narrower_than_the_drone():
    # west portal -> a -> b -> the chamber at c, then towards its east wall, where the 0.5 m passage
    # to n0 leaves (scene.yaml: c -> n0, width 0.5, height 0.6)
    tracker = _fly("mine", ["west", "a", "b", "c"], extra=([33.0, 16.0, 1.3], [34.0, 16.0, 1.3]))
    scene = load_scene("mine")
    nodes = {k: np.asarray(v, float) for k, v in scene.network.nodes.items()}
    chamber = tracker.region_at(nodes["c"])
    assert tracker.regions[chamber].type == RegionType.VOID
    for n in "ab":
        r = tracker.regions[tracker.region_at(nodes[n])]
        assert r.type == RegionType.BRANCH and r.shape == Shape.JUNCTION
    tunnel = tracker.region_at((nodes["a"] + nodes["b"]) / 2)
    assert tracker.regions[tunnel].type == RegionType.BRANCH and tracker.regions[tunnel].shape == Shape.TUNNEL
    assert len({tracker.region_at(nodes[n]) for n in "abc"} | {tunnel}) == 4
    # the squeeze: an entrance of the chamber narrower than the drone (diameter 0.6 m), leading to a
    # known region that reaches beyond the chamber's east wall (x = 35 m)
    narrow = [e for e in tracker.entrances.values() if chamber in e.regions and e.width_m < 0.6
              and abs(e.position[1] - 16.0) < 1.0 and e.position[0] > 34.0]
    assert len(narrow) == 1
    beyond = next(r for r in narrow[0].regions if r != chamber)
    assert tracker.regions[beyond].known and tracker.regions[beyond].bbox_max[0] > 36.5
    assert frozenset((chamber, beyond)) in tracker.connections
    # the 3 m tunnels' entrances measure about their width (twice the inscribed radius; 2.6 m high)
    route = {tracker.region_at(nodes[n]) for n in "abc"} | {tunnel, tracker.region_at((nodes["b"] + nodes["c"]) / 2)}
    wide = [e for e in tracker.entrances.values() if set(e.regions) <= route]
    assert len(wide) >= 4 and all(2.1 <= e.width_m <= 3.75 for e in wide)
    known = [r for r in tracker.regions.values() if r.known]
    assert sum(r.volume_m3 for r in known) <= tracker.vmap.free_volume_m3 + 1e-6


def test_incremental_update_matches_a_full_recomputation():
    # the reused rings, widths and opening geometry must give what recomputing everything gives
    scene = load_scene("mine-loops")
    nodes = scene.network.nodes
    vmap = VoxelMap(scene.bounds_min, scene.bounds_max)
    sensor = ToFSensor(scene, seed=0)
    frontiers = FrontierTracker(vmap)
    inc = RegionTracker(vmap, scene.robot.radius_m, scene.sensor.range_m)
    full = RegionTracker(vmap, scene.robot.radius_m, scene.sensor.range_m, RegionParams(incremental=False))
    route = ["west", "a", "b", "c", "f"]
    points = [np.asarray(scene.start, float)]
    for a, b in zip(route[:-1], route[1:], strict=True):
        pa, pb = np.asarray(nodes[a], float), np.asarray(nodes[b], float)
        points += [pa + (pb - pa) * t for t in np.linspace(0, 1, 5)[1:]]
    for i, p in enumerate(points):
        frontiers.update(vmap.insert_scan(sensor.scan(p, time_s=float(i))))
        inc.update(p, frontiers.clusters, float(i))
        full.update(p, frontiers.clusters, float(i))
        assert sorted(inc.regions) == sorted(full.regions)
        assert {k: r.shape for k, r in inc.regions.items()} == {k: r.shape for k, r in full.regions.items()}
        widths = {k: e.width_m for k, e in inc.entrances.items()}
        assert widths.keys() == {k for k in full.entrances}
        assert all(abs(widths[k] - e.width_m) < 0.05 for k, e in full.entrances.items())
    assert inc.last_stats["rings_cast"] < inc.last_stats["ridge"]  # some rings were reused
