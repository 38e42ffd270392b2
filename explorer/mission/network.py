"""Keeps the semantic network in step with what the map, the regions and the sensors say: NewEntry
(re-segment the regions), AddNode, AddEdge and UpdateGraph of the paper.

Hazard values come only from the hazard memory (what the sensors reported) and are attributed to the
region where they were sensed. A region's vision is `clear` once its opening was seen without a
vision hazard; its gas is `notFlammable` once the gas detector came within range of its opening
without a reading; until then both stay `unknown`, which the rules reject.
"""

from __future__ import annotations

import numpy as np

from explorer.common.clock import ComputeKind, compute_time
from explorer.common.events import RegionEvent
from explorer.knowledge import Gas, RegionNode, SemanticGraph, Vision
from explorer.mission.memory import ExplorationMemory
from explorer.mission.policy import KnowledgeParams
from explorer.planning import Robot
from explorer.regions import Region, RegionType
from explorer.world import WorldModel


def region_anchor_points(world: WorldModel, region: Region) -> np.ndarray:
    """(k, 3): the points that stand for a region when costs and sensing ranges are measured: its
    entrances and, for a known region, its centroid."""
    pts = [world.regions.entrances[e].position for e in region.entrance_ids if e in world.regions.entrances]
    if region.known or not pts:
        pts.append(region.centroid)
    return np.asarray(pts, dtype=np.float64).reshape(-1, 3)


def entrance_width(world: WorldModel, region: Region) -> float:
    """fSize: the widest entrance of the region (the way in the robot would take)."""
    widths = [world.regions.entrances[e].width_m for e in region.entrance_ids if e in world.regions.entrances]
    if widths:
        return float(max(widths))
    return 2.0 * float(max(np.min(region.bbox_max - region.bbox_min), 0.0)) if region.known else 0.0


def passable_width_m(robot: Robot) -> float:
    """fDim(rob) as phi1 compares it with an entrance: the width the drone needs to fly through, its
    diameter plus the clearance its motion planner keeps on either side (radius + safety margin +
    the map's discretisation allowance, twice). An entrance narrower than that can be seen but never
    flown, so going there, even to read its gas, is wasted flight."""
    return 2.0 * float(robot.planner.validity.required_clearance_m)


def current_region(world: WorldModel) -> str | None:
    """The region the drone is in, by the last segmentation (None before the first)."""
    return world.graph.robot_region if world.graph is not None else None


def attribute_hazards(world: WorldModel, params: KnowledgeParams) -> dict[str, dict[str, str]]:
    """region id -> {"vision": value, "gas": value} for the hazards sensed in or at it."""
    cells, labels = world.hazards.cells()
    out: dict[str, dict[str, str]] = {}
    if not len(cells):
        return out
    anchors = {rid: region_anchor_points(world, r) for rid, r in world.regions.regions.items()}
    for point, (kind, value), rid in zip(cells, labels, world.regions.regions_at(cells), strict=True):
        if rid is None or rid not in world.regions.regions:
            best, best_d = None, params.attribution_radius_m
            for other, pts in anchors.items():
                d = float(np.min(np.linalg.norm(pts - point, axis=1)))
                if d < best_d:
                    best, best_d = other, d
            rid = best
        if rid is not None:
            out.setdefault(rid, {}).setdefault(kind, value)
    return out


def note_sensing(world: WorldModel) -> None:
    """Remember how close the drone's gas detector has come to each region's anchor points: over every
    place it scanned from (the detector reads with every scan), so that a region first segmented after
    the drone flew past it still knows it was sensed."""
    tree = world.scan_origins.tree
    if tree is None:
        return
    for rid, region in world.regions.regions.items():
        world.approach.note(rid, float(np.min(tree.query(region_anchor_points(world, region))[0])))


def region_node(world: WorldModel, robot: Robot, region: Region, hazards: dict[str, str], home_id: str | None,
                params: KnowledgeParams) -> RegionNode:
    """The graph node of `region`, with the readings the sensors gave of it (`hazards`)."""
    seen_from = world.approach.of(region.id)
    vision = hazards.get("vision", "clear" if seen_from <= robot.sensor.spec.range_m else "unknown")
    gas = hazards.get("gas", "notFlammable" if seen_from <= robot.sensor.gas_range_m + params.gas_reading_slack_m
                      else "unknown")
    rtype = region.type.value if isinstance(region.type, RegionType) else str(region.type)
    cx, cy, cz = (float(c) for c in region.centroid)
    return RegionNode(id=region.id, type=rtype, entrance_width_m=entrance_width(world, region),
                      centroid=(cx, cy, cz), volume_m3=float(region.volume_m3),
                      discovered_time_s=float(region.discovered_time_s), home=region.id == home_id,
                      vision=Vision(vision), gas=Gas(gas))


def forget_merged(memory: ExplorationMemory, merged: list[tuple[str, str]]) -> None:
    """(old, kept) pairs of a segmentation: `old` turned out to be the same space as `kept` and is gone.
    The kept region keeps its own explored mark: an explored region absorbed into one not explored yet
    does not make it explored, or the kept region's open frontier would never be flown to (traced in
    mine-loops seed 7: the east tunnel rgn8, the target just reached, absorbed the explored rgn13 on
    arrival and the mission went home at 0.85 coverage). A kept region with nothing left to see is
    marked explored at the next decision (`mark_seen_regions`), without a flight."""
    for old, _kept in merged:
        memory.explored.discard(old)


def sync_graph(world: WorldModel, memory: ExplorationMemory, robot: Robot, params: KnowledgeParams,
               merged: list[tuple[str, str]] | None = None) -> list[RegionEvent]:
    """Bring the semantic graph up to date; returns the region events for what changed."""
    tracker = world.regions
    now = robot.clock.time_s
    forget_merged(memory, merged or [])
    note_sensing(world)
    home_id = tracker.region_at(robot.home)
    if world.graph is not None and world.graph.home_region in tracker.regions:
        home_id = world.graph.home_region
    hazards = attribute_hazards(world, params)
    events: list[RegionEvent] = []
    graph = world.graph
    if graph is None:
        if home_id is None:
            return events
        graph = SemanticGraph.init_graph(region_node(world, robot, tracker.regions[home_id], {}, home_id, params),
                                         passable_width_m(robot))
        world.graph = graph
    for rid in [r for r in graph.regions if r not in tracker.regions]:
        graph.remove_node(rid)
        events.append(RegionEvent(now, change="merged", region={"id": rid}))
    for rid, region in tracker.regions.items():
        node = region_node(world, robot, region, hazards.get(rid, {}), home_id, params)
        event = _sync_node(world, graph, node, memory, now)
        if event is not None:
            events.append(event)
    for pair in tracker.connections:
        a, b = sorted(pair)
        if a in graph.regions and b in graph.regions and pair not in graph.connections:
            graph.add_edge(a, b)
    locate_robot(world, memory, robot.drone.position, home_id)
    return events


def locate_robot(world: WorldModel, memory: ExplorationMemory, position: np.ndarray,
                 home_id: str | None = None) -> None:
    """The region the drone is in now, by the last segmentation (no re-segmenting): the graph's robot
    location and the regions flown through. Called after each segmentation and when the drone lands,
    so that a mission that ends at home says so (it named the region the flight home started from)."""
    graph = world.graph
    if graph is None:
        return
    home_id = home_id if home_id is not None else graph.home_region
    here = world.regions.region_at(position)
    if here is not None and here in graph.regions:
        graph.set_robot_location(here)
        memory.flown_regions.add(here)
    elif graph.robot_region not in graph.regions and home_id in graph.regions:
        graph.set_robot_location(home_id)


def _sync_node(world: WorldModel, graph: SemanticGraph, node: RegionNode, memory: ExplorationMemory,
               now: float) -> RegionEvent | None:
    """AddNode for a new region, UpdateGraph for a changed one; the explored mark is the mission's."""
    old = graph.regions.get(node.id)
    if node.id in memory.explored:
        node.exp = "explored"  # type: ignore[assignment]
        node.explored_time_s = old.explored_time_s if old and old.explored_time_s is not None else now
        node.__post_init__()
    if old is None:
        graph.add_node(node)
        return RegionEvent(now, change="added", region=region_dict(world, node))
    if _differs(old, node):
        graph.add_node(node)
        return RegionEvent(now, change="updated", region=region_dict(world, node))
    return None


def _differs(a: RegionNode, b: RegionNode) -> bool:
    return (a.type, a.exp, a.vision, a.gas, round(a.entrance_width_m, 2), round(a.volume_m3)) != (
        b.type, b.exp, b.vision, b.gas, round(b.entrance_width_m, 2), round(b.volume_m3))


def region_dict(world: WorldModel, node: RegionNode) -> dict:
    """The region as the console shows it: the graph node plus its geometry."""
    region = world.regions.regions.get(node.id)
    out = {"id": node.id, "type": node.type, "exp": str(node.exp.value), "vision": str(node.vision.value),
           "gas": str(node.gas.value), "entrance_width_m": node.entrance_width_m,
           "centroid": list(node.centroid), "volume_m3": node.volume_m3, "home": node.home}
    if region is not None:
        out.update(bbox_min=region.bbox_min.tolist(), bbox_max=region.bbox_max.tolist(), known=region.known,
                   shape=getattr(region.shape, "value", str(region.shape)))
    return out


def sensed_hazardous(world: WorldModel, region_id: str) -> bool:
    """Whether the graph now says `region_id` holds flammable gas or degraded vision (a reading at its
    entrance can be clean while the gas sits deeper in). The home region never counts: the drone
    starts in it and every way home ends in it; its hazards are no-fly zones like any other."""
    node = world.graph.regions.get(region_id) if world.graph is not None else None
    return node is not None and not node.home and (
        node.gas.value == "flammable" or node.vision.value not in ("clear", "unknown"))


def left_reason(world: WorldModel, region_id: str) -> str:
    """Why a region whose Explore ended on a hazard stays no candidate (it is never explored twice):
    `hazard_sensed` while the hazard is still placed in it; `hazard_beyond` once re-segmentation
    placed it in a region of its own (the branch behind the hazard was cut off from the tunnel whose
    end it first looked like), so the explanation does not call a clean region hazardous."""
    return "hazard_sensed" if sensed_hazardous(world, region_id) else "hazard_beyond"


def update_regions(world: WorldModel, memory: ExplorationMemory, robot: Robot, params: KnowledgeParams,
                   charge: bool = True) -> list[RegionEvent]:
    """NewEntry: re-segment regions from the map and frontiers, then AddNode / AddEdge. `charge`: the
    drone thinks while it does this (False for the baselines, which track regions only for display
    and scoring, not to decide)."""
    key = world.map_key()
    if key == world.segmented_at and world.graph is not None:
        return sync_graph(world, memory, robot, params)  # the map has not changed since the last segmentation
    world.segmented_at = key
    t0 = compute_time()
    clusters = [c for c in world.frontiers.all_clusters if not world.surfaces.is_skin(c)]  # skin: no opening
    upd = world.regions.update(robot.drone.position, clusters, robot.clock.time_s)
    events = sync_graph(world, memory, robot, params, upd.merged)
    elapsed = compute_time() - t0
    if charge:
        robot.think(ComputeKind.REGIONS, elapsed)
    return events
