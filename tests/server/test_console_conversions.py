"""The pure parts of the console: conversions to API dicts and 3D arrays, and the 3D view's event data."""

from __future__ import annotations

import numpy as np

from explorer.common.events import MoveEvent, PlanEvent, ScanEvent
from explorer.knowledge.semantic_graph import RegionNode, SemanticGraph
from explorer.scene.model import Box, Hazard, Scene, SensorSpec
from server import conversions as conv
from server.scene3d_data import CLOUD_VOXEL_M, EventData


def _graph() -> SemanticGraph:
    g = SemanticGraph.init_graph(RegionNode("rgn1", "entry", 3.0, (0, 0, 1), 10.0), 0.6)
    g.add_region(RegionNode("rgn2", "branch", 2.0, (5, 0, 1), 5.0, exp="explored", vision="clear",
                            gas="notFlammable"))
    g.add_region(RegionNode("rgn3", "branch", 0.45, (0, 5, 1)))
    g.add_region(RegionNode("rgn4", "void", 4.0, (0, -5, 1), gas="flammable"))
    g.add_region(RegionNode("rgn5", "branch", 2.0, (9, 0, 1), vision="clear", gas="notFlammable"))
    for r in ("rgn2", "rgn3", "rgn4"):
        g.add_edge("rgn1", r)
    g.add_edge("rgn2", "rgn5")
    return g


def test_region_states_follow_what_the_graph_knows():
    decision = {"chosen": "rgn5", "route": ["rgn1", "rgn2", "rgn5"], "formula": "phi3",
                "explanation": {"regions": {"rgn4": {"reasons": ["rejected(rgn4,gas(flammable))"],
                                                     "sentence": "flammable gas"}}}}
    view = conv.graph_view(_graph(), decision, 12.0)
    nodes = {n["id"]: n for n in view["nodes"]}
    assert {k: n["state"] for k, n in nodes.items()} == {
        "rgn1": "current", "rgn2": "explored", "rgn3": "infeasible", "rgn4": "infeasible", "rgn5": "unexplored"}
    assert nodes["rgn4"]["label"] == "rgn4 · void · gas"
    assert nodes["rgn4"]["explanation"]["sentence"] == "flammable gas"
    assert nodes["rgn5"]["chosen"] and not nodes["rgn2"]["chosen"]
    assert nodes["rgn1"]["predicates"]["conn"] == ["rgn2", "rgn3", "rgn4"]
    assert nodes["rgn3"]["predicates"]["vis"] == "unknown"  # never reported: not "clear"
    assert len(view["edges"]) == 4
    segments = conv.edge_segments(view)
    assert segments.shape == (4, 2, 3)


def test_colours_by_height_run_from_blue_to_yellow():
    points = np.array([[0, 0, 0.0], [0, 0, 1.0], [0, 0, 2.0]])
    colours = conv.colours_by_height(points)
    assert colours.dtype == np.uint8
    assert colours[0].tolist() == [40, 90, 220] and colours[2].tolist() == [250, 220, 60]
    assert conv.colours_by_height(np.zeros((0, 3))).shape == (0, 3)


def test_polyline_segments_and_downsampling():
    segs = conv.polyline_segments(np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0.0]]))
    assert segs.shape == (2, 2, 3) and segs[1, 0].tolist() == [1, 0, 0]
    assert conv.polyline_segments(np.zeros((0, 3))).shape == (1, 2, 3)
    cloud = np.array([[0.01, 0.01, 0.01], [0.02, 0.03, 0.04], [0.5, 0.5, 0.5]], np.float32)
    assert len(conv.voxel_downsample(cloud, 0.1)) == 2


def test_event_stream_form_drops_the_scan_points():
    scan = ScanEvent(time_s=1.5, origin=np.array([1.0, 2.0, 3.0]), points=np.ones((500, 3), np.float32))
    item = conv.event_to_stream(scan)
    assert item == {"kind": "scan", "time_s": 1.5, "origin": [1.0, 2.0, 3.0], "points": 500,
                    "vision": "clear", "gas": "notFlammable"}
    item, line = conv.stream_line(conv.event_to_stream(MoveEvent(time_s=2.0, battery_remaining_s=float("nan"))))
    assert item["battery_remaining_s"] is None and "NaN" not in line


def _scene() -> Scene:
    hazards = (Hazard("gas-pocket", Box(np.array([10.0, -1, 0]), np.array([12.0, 1, 3])), gas="flammable"),
               Hazard("dusty", Box(np.array([-30.0, -1, 0]), np.array([-28.0, 1, 3])), vision="dust"))
    return Scene("t", "", np.zeros((3, 3)), np.array([[0, 1, 2]]), np.zeros(3), np.array([-40.0, -5, 0]),
                 np.array([40.0, 5, 4]), hazards=hazards, sensor=SensorSpec(range_m=10.0))


def test_hazards_appear_only_once_sensed_within_range():
    data, scene = EventData(), _scene()
    data.take(ScanEvent(time_s=0, origin=np.array([0.0, 0, 1])), scene, set())  # clear: nothing
    data.take(ScanEvent(time_s=1, origin=np.array([5.0, 0, 1]), gas="flammable"), scene, set())
    assert [h.name for h in data.hazards_seen] == ["gas-pocket"]  # 5 m away; the dust is 33 m away
    data.take(ScanEvent(time_s=2, origin=np.array([5.0, 0, 1]), gas="flammable"), scene, set())
    assert len(data.hazards_seen) == 1
    data.take(ScanEvent(time_s=3, origin=np.array([-15.0, 0, 1]), vision="dust"), scene, {"gas-pocket"})
    assert [h.name for h in data.hazards_seen] == ["gas-pocket"]  # 13 m: out of range
    data.take(ScanEvent(time_s=4, origin=np.array([-20.0, 0, 1]), vision="dust"), scene, {"gas-pocket"})
    assert [h.name for h in data.hazards_seen] == ["gas-pocket", "dusty"]


def test_fused_cloud_keeps_one_point_per_cell():
    data = EventData()
    rng = np.random.default_rng(0)
    pts = rng.uniform(0, 1, (5000, 3)).astype(np.float32)
    data.take(ScanEvent(time_s=0, points=pts), None, set())
    first = data.merge_cloud()
    cells = int(round(1 / CLOUD_VOXEL_M)) ** 3
    assert first is not None and 0.9 * cells <= len(first) <= cells
    data.take(ScanEvent(time_s=1, points=pts[:100]), None, set())
    assert data.merge_cloud() is None  # nothing new
    data.take(MoveEvent(time_s=2, position=np.array([1.0, 0, 0])), None, set())
    data.take(PlanEvent(time_s=2, path=np.zeros((3, 3))), None, set())
    assert data.dirty == {"drone", "trajectory", "plan"}
