"""Keeps the semantic network in step with what the map, the regions and the sensors say (the
paper's AddNode / AddEdge / UpdateGraph), and computes the geometric functions the rules need
(fMinDist, fMinCost) as RegionCosts.

Hazard values come only from the hazard memory (what the sensors reported) and are attributed to the
region where they were sensed. A region's vision is `clear` once its opening was seen without a
vision hazard; its gas is `notFlammable` once the gas detector came within range of its opening
without a reading; until then both stay `unknown`, which the rules reject.
"""

from __future__ import annotations

import math

import numpy as np

from explorer.common.clock import compute_time
from explorer.common.events import RegionEvent
from explorer.knowledge import Gas, RegionCosts, RegionNode, SemanticGraph, Vision
from explorer.mapping.region_types import Region, RegionType
from explorer.mission.context import MissionContext
from explorer.planning import GeodesicField
from explorer.planning.navigate import GRID_SLACK_M, GRID_STRETCH

ATTRIBUTION_RADIUS_M = 3.0
# A region is out of the battery's reach (avoid(R, beyond_battery(Need, Have))) only when the way there
# and home, by the grid fields, is this much more than the battery affords beyond the reserve even
# after shrinking it by SURE_FRACTION and SURE_SLACK_M: the planner's paths are a little shorter than
# the grid's, and a region the drone might still afford is for CheckPower to refuse, with a plan whose
# affordable part can then be flown.
SURE_FRACTION = 0.85
SURE_SLACK_M = 1.0


def region_anchor_points(ctx: MissionContext, region: Region) -> np.ndarray:
    """(k, 3): the points that stand for a region when costs and sensing ranges are measured: its
    entrances and, for a known region, its centroid."""
    pts = [ctx.regions.entrances[e].position for e in region.entrance_ids if e in ctx.regions.entrances]
    if region.known or not pts:
        pts.append(region.centroid)
    return np.asarray(pts, dtype=np.float64).reshape(-1, 3)


def entrance_width(ctx: MissionContext, region: Region) -> float:
    """fSize: the widest entrance of the region (the way in the robot would take)."""
    widths = [ctx.regions.entrances[e].width_m for e in region.entrance_ids if e in ctx.regions.entrances]
    if widths:
        return float(max(widths))
    return 2.0 * float(max(np.min(region.bbox_max - region.bbox_min), 0.0)) if region.known else 0.0


def passable_width_m(ctx: MissionContext) -> float:
    """fDim(rob) as phi1 compares it with an entrance: the width the drone needs to fly through, its
    diameter plus the clearance its motion planner keeps on either side (radius + safety margin +
    the map's discretisation allowance, twice). An entrance narrower than that can be seen but never
    flown, so going there, even to read its gas, is wasted flight."""
    return 2.0 * float(ctx.planner.validity.required_clearance_m)


def attribute_hazards(ctx: MissionContext) -> dict[str, dict[str, str]]:
    """region id -> {"vision": value, "gas": value} for the hazards sensed in or at it."""
    cells, labels = ctx.hazards.cells()
    out: dict[str, dict[str, str]] = {}
    if not len(cells):
        return out
    anchors = {rid: region_anchor_points(ctx, r) for rid, r in ctx.regions.regions.items()}
    for point, (kind, value), rid in zip(cells, labels, ctx.regions.regions_at(cells), strict=True):
        if rid is None or rid not in ctx.regions.regions:
            best, best_d = None, ATTRIBUTION_RADIUS_M
            for other, pts in anchors.items():
                d = float(np.min(np.linalg.norm(pts - point, axis=1)))
                if d < best_d:
                    best, best_d = other, d
            rid = best
        if rid is not None:
            out.setdefault(rid, {}).setdefault(kind, value)
    return out


def note_sensing(ctx: MissionContext) -> None:
    """Remember how close the drone's gas detector has come to each region's anchor points: over every
    place it scanned from (the detector reads with every scan), so that a region first segmented after
    the drone flew past it still knows it was sensed."""
    tree = ctx.scan_origins_tree()
    if tree is None:
        return
    for rid, region in ctx.regions.regions.items():
        d = float(np.min(tree.query(region_anchor_points(ctx, region))[0]))
        if d < ctx.entrance_seen_from.get(rid, math.inf):
            ctx.entrance_seen_from[rid] = d


def region_node(ctx: MissionContext, region: Region, hazards: dict[str, str], home_id: str | None) -> RegionNode:
    seen_from = ctx.entrance_seen_from.get(region.id, math.inf)
    vision = hazards.get("vision", "clear" if seen_from <= ctx.sensor.spec.range_m else "unknown")
    gas = hazards.get("gas", "notFlammable" if seen_from <= ctx.sensor.gas_range_m + 0.5 else "unknown")
    rtype = region.type.value if isinstance(region.type, RegionType) else str(region.type)
    cx, cy, cz = (float(c) for c in region.centroid)
    return RegionNode(id=region.id, type=rtype, entrance_width_m=entrance_width(ctx, region),
                      centroid=(cx, cy, cz), volume_m3=float(region.volume_m3),
                      discovered_time_s=float(region.discovered_time_s), home=region.id == home_id,
                      vision=Vision(vision), gas=Gas(gas))


def forget_merged(ctx: MissionContext, merged: list[tuple[str, str]]) -> None:
    """(old, kept) pairs of a segmentation: `old` turned out to be the same space as `kept` and is gone.
    The kept region keeps its own explored mark: an explored region absorbed into one not explored yet
    does not make it explored, or the kept region's open frontier would never be flown to (traced in
    mine-loops seed 7: the east tunnel rgn8, the target just reached, absorbed the explored rgn13 on
    arrival and the mission went home at 0.85 coverage). A kept region with nothing left to see is
    marked explored at the next decision (`mark_seen_regions`), without a flight."""
    for old, _kept in merged:
        ctx.explored.discard(old)


def sync_graph(ctx: MissionContext, merged: list[tuple[str, str]] | None = None) -> list[RegionEvent]:
    """Bring the semantic graph up to date; returns the region events for what changed."""
    tracker = ctx.regions
    now = ctx.clock.time_s
    forget_merged(ctx, merged or [])
    note_sensing(ctx)
    home_id = tracker.region_at(ctx.home)
    if ctx.graph is not None and ctx.graph.home_region in tracker.regions:
        home_id = ctx.graph.home_region
    hazards = attribute_hazards(ctx)
    events: list[RegionEvent] = []
    graph = ctx.graph
    if graph is None:
        if home_id is None:
            return events
        graph = SemanticGraph.init_graph(region_node(ctx, tracker.regions[home_id], {}, home_id),
                                         passable_width_m(ctx))
        ctx.graph = graph
    for rid in [r for r in graph.regions if r not in tracker.regions]:
        graph.remove_node(rid)
        events.append(RegionEvent(now, change="merged", region={"id": rid}))
    for rid, region in tracker.regions.items():
        event = _sync_node(ctx, graph, region_node(ctx, region, hazards.get(rid, {}), home_id))
        if event is not None:
            events.append(event)
    for pair in tracker.connections:
        a, b = sorted(pair)
        if a in graph.regions and b in graph.regions and pair not in graph.connections:
            graph.add_edge(a, b)
    locate_robot(ctx, home_id)
    return events


def locate_robot(ctx: MissionContext, home_id: str | None = None) -> None:
    """The region the drone is in now, by the last segmentation (no re-segmenting): the graph's robot
    location, the regions flown through and `ctx.current_region`. Called after each segmentation and
    when the drone lands, so that a mission that ends at home says so (it named the region the flight
    home started from)."""
    graph = ctx.graph
    if graph is None:
        return
    home_id = home_id if home_id is not None else graph.home_region
    here = ctx.regions.region_at(ctx.drone.position)
    if here is not None and here in graph.regions:
        graph.set_robot_location(here)
        ctx.flown_regions.add(here)
    elif graph.robot_region not in graph.regions and home_id in graph.regions:
        graph.set_robot_location(home_id)
    ctx.current_region = graph.robot_region


def _sync_node(ctx: MissionContext, graph: SemanticGraph, node: RegionNode) -> RegionEvent | None:
    """AddNode for a new region, UpdateGraph for a changed one; the explored mark is the mission's."""
    now = ctx.clock.time_s
    old = graph.regions.get(node.id)
    if node.id in ctx.explored:
        node.exp = "explored"  # type: ignore[assignment]
        node.explored_time_s = old.explored_time_s if old and old.explored_time_s is not None else now
        node.__post_init__()
    if old is None:
        graph.add_node(node)
        return RegionEvent(now, change="added", region=region_dict(ctx, node))
    if _differs(old, node):
        graph.add_node(node)
        return RegionEvent(now, change="updated", region=region_dict(ctx, node))
    return None


def _differs(a: RegionNode, b: RegionNode) -> bool:
    return (a.type, a.exp, a.vision, a.gas, round(a.entrance_width_m, 2), round(a.volume_m3)) != (
        b.type, b.exp, b.vision, b.gas, round(b.entrance_width_m, 2), round(b.volume_m3))


def region_dict(ctx: MissionContext, node: RegionNode) -> dict:
    """The region as the console shows it: the graph node plus its geometry."""
    region = ctx.regions.regions.get(node.id)
    out = {"id": node.id, "type": node.type, "exp": str(node.exp.value), "vision": str(node.vision.value),
           "gas": str(node.gas.value), "entrance_width_m": node.entrance_width_m,
           "centroid": list(node.centroid), "volume_m3": node.volume_m3, "home": node.home}
    if region is not None:
        out.update(bbox_min=region.bbox_min.tolist(), bbox_max=region.bbox_max.tolist(), known=region.known,
                   shape=getattr(region.shape, "value", str(region.shape)))
    return out


def region_costs(ctx: MissionContext) -> RegionCosts:
    """fMinDist (robot to each region through known free space) and fMinCost (between connected
    regions: centroid to shared entrance to centroid)."""
    graph = ctx.graph
    assert graph is not None
    field = GeodesicField(ctx.planner.validity, ctx.drone.position, coarsen=2, snap_radius_m=1.5)
    robot_to_region: dict[str, float] = {}
    to_anchors: dict[str, tuple[np.ndarray, np.ndarray]] = {}
    for rid, region in ctx.regions.regions.items():
        if rid not in graph.regions:
            continue
        anchors = region_anchor_points(ctx, region)
        d = field.distance_at(anchors)
        robot_to_region[rid] = float(np.min(d)) if len(d) and rid not in ctx.unreachable else math.inf
        if len(d) and rid not in ctx.explored and rid != graph.home_region:
            to_anchors[rid] = (anchors, d)
    ctx.beyond_battery = beyond_battery(ctx, to_anchors)
    here = graph.robot_region
    if here in robot_to_region:
        robot_to_region[here] = 0.0
    edges: dict[tuple[str, str], float] = {}
    for a, b in graph.edges():
        ra, rb = ctx.regions.regions.get(a), ctx.regions.regions.get(b)
        if ra is None or rb is None:
            continue
        shared = [ctx.regions.entrances[e].position for e in ra.entrance_ids
                  if e in rb.entrance_ids and e in ctx.regions.entrances]
        if shared:
            e = np.asarray(shared[0])
            edges[(a, b)] = float(np.linalg.norm(ra.centroid - e) + np.linalg.norm(e - rb.centroid))
    battery_pct = 100.0 * ctx.drone.battery_remaining_s / max(ctx.drone.spec.endurance_s, 1e-9)
    left = [f"avoid({rid}, {left_reason(ctx, rid)})." for rid in sorted(ctx.left_hazardous) if rid in graph.regions]
    left += [f"avoid({rid}, beyond_battery({round(100 * need)}, {round(100 * have)}))."
             for rid, (need, have) in sorted(ctx.beyond_battery.items())]
    return RegionCosts(robot_to_region_m=robot_to_region, edge_cost_m=edges, battery_pct=battery_pct,
                       flown_regions=sorted(ctx.flown_regions), extra_facts=left)


def beyond_battery(ctx: MissionContext,
                   to_anchors: dict[str, tuple[np.ndarray, np.ndarray]]) -> dict[str, tuple[float, float]]:
    """The candidate regions that the battery surely cannot take the drone to and back home from:
    {region: (metres there and home, metres the battery affords beyond the reserve)}. CheckPower would
    refuse every flight there; the rules reject them instead (a planner call less each, at the end of
    a budget) and say why. `to_anchors`: per region not explored (the home region left out), its anchor
    points (k, 3) and the way to each from the drone (k,), by the grid field from the drone.

    The way home from the anchors needs a second field (~5 ms); it is computed only when a region could
    be out of reach at all: the way there and home is at most twice the way there plus the way home
    from here, and that is at most the path flown (by the grid, GRID_STRETCH longer at most)."""
    p = ctx.nav.params
    if not p.check_power or not to_anchors:
        return {}
    have = p.affordable_m(ctx.drone.battery_remaining_s, ctx.drone.max_speed_mps)
    farthest = max((float(np.min(d)) for _, d in to_anchors.values() if np.isfinite(np.min(d))), default=0.0)
    most = 2.0 * farthest + GRID_STRETCH * ctx.drone.path_length_m + GRID_SLACK_M
    if SURE_FRACTION * most - SURE_SLACK_M <= have:
        return {}
    home_field = GeodesicField(ctx.planner.validity, ctx.home, coarsen=2, snap_radius_m=1.5)
    out = {}
    for rid, (anchors, d) in to_anchors.items():
        need = float(np.min(d + home_field.distance_at(anchors)))
        if math.isfinite(need) and SURE_FRACTION * need - SURE_SLACK_M > have:
            out[rid] = (need, have)
    return out


def sensed_hazardous(ctx: MissionContext, region_id: str) -> bool:
    """Whether the graph now says `region_id` holds flammable gas or degraded vision (a reading at its
    entrance can be clean while the gas sits deeper in). The home region never counts: the drone
    starts in it and every way home ends in it; its hazards are no-fly zones like any other."""
    node = ctx.graph.regions.get(region_id) if ctx.graph is not None else None
    return node is not None and not node.home and (
        node.gas.value == "flammable" or node.vision.value not in ("clear", "unknown"))


def left_reason(ctx: MissionContext, region_id: str) -> str:
    """Why a region whose Explore ended on a hazard stays no candidate (it is never explored twice):
    `hazard_sensed` while the hazard is still placed in it; `hazard_beyond` once re-segmentation
    placed it in a region of its own (the branch behind the hazard was cut off from the tunnel whose
    end it first looked like), so the explanation does not call a clean region hazardous."""
    return "hazard_sensed" if sensed_hazardous(ctx, region_id) else "hazard_beyond"


def update_regions(ctx: MissionContext, charge: bool = True) -> list[RegionEvent]:
    """NewEntry: re-segment regions from the map and frontiers, then AddNode / AddEdge. `charge`: the
    drone thinks while it does this (False for the baselines, which track regions only for display
    and scoring, not to decide)."""
    key = (ctx.vmap.free_voxel_count, ctx.vmap.occupied_voxel_count, ctx.frontiers.excluded_ids.__len__())
    if key == ctx.regions_key and ctx.graph is not None:
        return sync_graph(ctx)  # the map has not changed since the last segmentation
    ctx.regions_key = key
    t0 = compute_time()
    clusters = ctx.frontiers.all_clusters
    if ctx.surfaces is not None:  # the skin of a rough wall is no opening (explorer/mapping/frontier_surface.py)
        clusters = [c for c in clusters if not ctx.surfaces.is_skin(c)]
    upd = ctx.regions.update(ctx.drone.position, clusters, ctx.clock.time_s)
    events = sync_graph(ctx, upd.merged)
    elapsed = compute_time() - t0
    if charge:
        ctx.region_time_s += elapsed
        ctx.think(elapsed)
    return events
