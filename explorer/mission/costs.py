"""The geometric functions the rules are given as facts: fMinDist (the drone to each region through
known free space), fMinCost (between connected regions), and which regions the battery surely cannot
reach and come home from."""

from __future__ import annotations

import math

import numpy as np

from explorer.knowledge import RegionCosts
from explorer.mission.memory import ExplorationMemory
from explorer.mission.network import left_reason, region_anchor_points
from explorer.mission.policy import KnowledgeParams
from explorer.planning import GeodesicField, Robot
from explorer.world import WorldModel


def region_costs(world: WorldModel, memory: ExplorationMemory, robot: Robot, params: KnowledgeParams) -> RegionCosts:
    """fMinDist (robot to each region through known free space) and fMinCost (between connected
    regions: centroid to shared entrance to centroid), with the avoid facts the mission adds: regions
    left at a hazard, and regions beyond the battery (noted in `memory.beyond_battery`)."""
    graph = world.graph
    assert graph is not None
    field = GeodesicField(robot.planner.validity, robot.drone.position, coarsen=params.cost_field_coarsen,
                          snap_radius_m=params.cost_field_snap_m)
    robot_to_region: dict[str, float] = {}
    to_anchors: dict[str, tuple[np.ndarray, np.ndarray]] = {}
    for rid, region in world.regions.regions.items():
        if rid not in graph.regions:
            continue
        anchors = region_anchor_points(world, region)
        d = field.distance_at(anchors)
        robot_to_region[rid] = float(np.min(d)) if len(d) and rid not in memory.unreachable else math.inf
        if len(d) and rid not in memory.explored and rid != graph.home_region:
            to_anchors[rid] = (anchors, d)
    memory.beyond_battery = beyond_battery(robot, to_anchors, params)
    here = graph.robot_region
    if here in robot_to_region:
        robot_to_region[here] = 0.0
    edges: dict[tuple[str, str], float] = {}
    for a, b in graph.edges():
        ra, rb = world.regions.regions.get(a), world.regions.regions.get(b)
        if ra is None or rb is None:
            continue
        shared = [world.regions.entrances[e].position for e in ra.entrance_ids
                  if e in rb.entrance_ids and e in world.regions.entrances]
        if shared:
            e = np.asarray(shared[0])
            edges[(a, b)] = float(np.linalg.norm(ra.centroid - e) + np.linalg.norm(e - rb.centroid))
    battery_pct = 100.0 * robot.drone.battery_remaining_s / max(robot.drone.spec.endurance_s, 1e-9)
    left = [f"avoid({rid}, {left_reason(world, rid)})." for rid in sorted(memory.left_hazardous)
            if rid in graph.regions]
    left += [f"avoid({rid}, beyond_battery({round(100 * need)}, {round(100 * have)}))."
             for rid, (need, have) in sorted(memory.beyond_battery.items())]
    left += operator_facts(world, memory)
    return RegionCosts(robot_to_region_m=robot_to_region, edge_cost_m=edges, battery_pct=battery_pct,
                       flown_regions=sorted(memory.flown_regions), extra_facts=left)


def beyond_battery(robot: Robot, to_anchors: dict[str, tuple[np.ndarray, np.ndarray]],
                   params: KnowledgeParams) -> dict[str, tuple[float, float]]:
    """The candidate regions that the battery surely cannot take the drone to and back home from:
    {region: (metres there and home, metres the battery affords beyond the reserve)}. CheckPower would
    refuse every flight there; the rules reject them instead (a planner call less each, at the end of
    a budget) and say why. `to_anchors`: per region not explored (the home region left out), its anchor
    points (k, 3) and the way to each from the drone (k,), by the grid field from the drone.

    The way home from the anchors needs a second field (~5 ms); it is computed only when a region could
    be out of reach at all: the way there and home is at most twice the way there plus the way home
    from here, and that is at most the path flown (by the grid, grid_stretch longer at most)."""
    p = robot.params
    if not p.check_power or not to_anchors:
        return {}
    drone = robot.drone
    have = p.affordable_m(drone.battery_remaining_s, drone.max_speed_mps)
    farthest = max((float(np.min(d)) for _, d in to_anchors.values() if np.isfinite(np.min(d))), default=0.0)
    most = 2.0 * farthest + p.grid_stretch * drone.path_length_m + p.grid_slack_m
    if params.sure_fraction * most - params.sure_slack_m <= have:
        return {}
    home_field = GeodesicField(robot.planner.validity, robot.home, coarsen=params.cost_field_coarsen,
                               snap_radius_m=params.cost_field_snap_m)
    out = {}
    for rid, (anchors, d) in to_anchors.items():
        need = float(np.min(d + home_field.distance_at(anchors)))
        if math.isfinite(need) and params.sure_fraction * need - params.sure_slack_m > have:
            out[rid] = (need, have)
    return out


def operator_facts(world: WorldModel, memory: ExplorationMemory) -> list[str]:
    """The operator's interventions as facts: `avoid(R, operator)` for every region of the graph a
    no-go box overlaps (by its bounding box; a region found later inside a box is avoided too), and
    `prefer(R)` for the region asked to be explored next, until it is explored."""
    graph = world.graph
    facts: list[str] = []
    if graph is None:
        return facts
    if not world.no_go.empty:
        boxes = {rid: (r.bbox_min, r.bbox_max) for rid, r in world.regions.regions.items() if rid in graph.regions}
        facts += [f"avoid({rid}, operator)." for rid in world.no_go.touched(boxes)]
    if memory.preferred in memory.explored:
        memory.preferred = None
    if memory.preferred is not None and memory.preferred in graph.regions:
        facts.append(f"prefer({memory.preferred}).")
    return facts
