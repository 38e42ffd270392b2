"""Frontier goals: FindFrontier's filter (which frontier clusters are worth a flight) and what a flight
to one taught (a goal that failed or that CheckPower refused is set aside). Every strategy shares
these, so that they differ only in how they choose among the goals."""

from __future__ import annotations

import math
from enum import StrEnum

import numpy as np

from explorer.mapping import FREE, FrontierCluster
from explorer.mission.memory import ExplorationMemory
from explorer.mission.policy import FrontierParams, KnowledgeParams
from explorer.planning import NavOutcome, cluster_target
from explorer.scene import SensorSpec
from explorer.world import WorldModel


class FrontierFate(StrEnum):
    """Why a frontier cluster is (or is not) a goal."""

    GOAL = "goal"  # reachable and seeable: worth a flight
    SMALL = "small"  # a speck between wall returns or a floor/ceiling pocket: no opening
    UNRESOLVABLE = "unresolvable"  # wall skin, seen close up or in open view, or flown to already
    NO_FLY = "no_fly"  # inside a sensed hazard's no-fly zone, or reachable only through one
    OUT_OF_REACH = "out_of_reach"  # no viewpoint the drone's clearance can reach (narrow passages, unknown)
    NOT_PLANNED = "not_planned"  # the planner found no path to it (set aside until the map changes)


def usable_clusters(world: WorldModel, memory: ExplorationMemory, clusters: list[FrontierCluster],
                    params: FrontierParams, sensor: SensorSpec) -> list[FrontierCluster]:
    """FindFrontier's filter: frontiers the drone may go to, those `fate_by_map` has no fate for."""
    excluded = world.frontiers.excluded_ids
    return [c for c in clusters if fate_by_map(world, memory, c, params, sensor, excluded) is None]


def fate_by_map(world: WorldModel, memory: ExplorationMemory, cluster: FrontierCluster, params: FrontierParams,
                sensor: SensorSpec, excluded: set[int], target: np.ndarray | None = None) -> FrontierFate | None:
    """A cluster's fate by what the map says of it alone (None: a goal if the drone can reach it): set
    aside by the planner (PathNotFound, in `excluded`), a speck or a floor or ceiling pocket, the skin of
    a rough wall (explorer/mapping/frontier_surface.py), one the camera already had in view close up
    (`seen_close_up`) or in open view from where its rays resolve a voxel (`seen_in_open_view`), a
    banned goal, or inside the no-fly zone of a sensed hazard. `target`: its cluster_target, when the
    caller has it already."""
    if cluster.id in excluded:
        return FrontierFate.NOT_PLANNED
    if is_small(cluster, params):
        return FrontierFate.SMALL
    centroid = np.asarray(cluster.centroid, dtype=np.float64)
    close_m = params.seen_close_m if cluster.size >= params.opening_min_voxels else params.small_seen_close_m
    v_fov_deg = sensor.v_fov_deg
    if (world.surfaces.is_skin(cluster) or seen_close_up(world, centroid, close_m, v_fov_deg)
            or memory.goals.is_banned(centroid)
            or seen_in_open_view(world, cluster_target(cluster, world.vmap) if target is None else target,
                                 resolving_distance_m(sensor, world.vmap.resolution_m, params.resolving_rays),
                                 v_fov_deg)):
        return FrontierFate.UNRESOLVABLE
    hazards = world.hazards
    if not hazards.empty and hazards.too_close(centroid[None], hazards.margin_m + params.hazard_clearance_m)[0]:
        return FrontierFate.NO_FLY
    return None


def is_small(cluster: FrontierCluster, params: FrontierParams) -> bool:
    """A speck between wall returns, or a floor or ceiling pocket (see FrontierParams): no opening."""
    return cluster.size <= params.speck_max_voxels or (
        cluster.size <= params.pocket_max_voxels
        and abs(float(np.asarray(cluster.direction)[2])) >= params.pocket_min_vertical)


def usable_by_region(world: WorldModel, memory: ExplorationMemory, params: FrontierParams,
                     sensor: SensorSpec) -> dict[str, list[FrontierCluster]]:
    """Region id -> its usable frontier clusters, for every region not explored yet (one pass serves
    both what a decision needs: which regions were seen completely, and what the others are worth)."""
    return {rid: usable_clusters(world, memory, world.regions.frontiers_of(rid), params, sensor)
            for rid in world.regions.regions if rid not in memory.explored}


def frontier_worth_m(usable: dict[str, list[FrontierCluster]], params: KnowledgeParams) -> dict[str, float]:
    """Region id -> what its usable frontier is worth, metres of flight (frontier_worth_m_per_voxel per
    voxel), for the regions of `usable` (usable_by_region) that have any: the worth/2 facts phi2 ranks
    neighbours with. (A region marked explored since has none: that is why it was marked.)"""
    return {rid: params.frontier_worth_m_per_voxel * sum(c.size for c in clusters)
            for rid, clusters in usable.items() if clusters}


def seen_close_up(world: WorldModel, point: np.ndarray, radius_m: float, v_fov_deg: float) -> bool:
    """Whether the drone scanned from within `radius_m` of `point` ((3,) metres) with `point` inside
    the camera's vertical field of view (see FrontierParams.seen_close_m): a frontier there that is
    still a frontier is not worth a flight. Straight above or below a scan origin does not count (the
    camera's blind cones)."""
    return len(origins_in_view(world, point, radius_m, v_fov_deg)) > 0


def origins_in_view(world: WorldModel, point: np.ndarray, radius_m: float, v_fov_deg: float) -> np.ndarray:
    """(k, 3): the places the drone scanned from within `radius_m` of `point` that had it inside the
    camera's vertical field of view (360 degrees around; not in the blind cones above and below)."""
    tree = world.scan_origins.tree
    if tree is None:
        return np.zeros((0, 3))
    near = tree.query_ball_point(point, radius_m)
    if not near:
        return np.zeros((0, 3))
    origins = tree.data[near]
    offsets = point - origins
    horizontal = np.hypot(offsets[:, 0], offsets[:, 1])
    return origins[np.abs(offsets[:, 2]) <= math.tan(math.radians(v_fov_deg / 2.0)) * horizontal]


def resolving_distance_m(sensor: SensorSpec, resolution_m: float, rays: float) -> float:
    """How far the camera's rays still fall `rays` apart across a map voxel: resolution / (rays x the
    tangent of its angular step). At 1 degree and 0.2 m, two rays a voxel reach 5.7 m."""
    step = math.radians(max(sensor.h_res_deg, sensor.v_res_deg, 1e-3))
    return float(resolution_m / (rays * math.tan(step)))


def seen_in_open_view(world: WorldModel, point: np.ndarray, radius_m: float, v_fov_deg: float,
                      batch: int = 8) -> bool:
    """Whether the camera had `point` ((3,) metres, a frontier voxel) in open view from within
    `radius_m`: from a place it scanned at that distance, with `point` inside its vertical field of
    view and nothing but known free space between them (the voxel and a half next to `point` aside:
    the frontier voxel itself and its rim). Its rays then fell close enough to resolve the voxel; a
    frontier that is still one is a leftover no flight resolves (a gap at a grazing ledge, a crack).
    Origins are tried nearest first, `batch` at a time, until one has the view."""
    origins = origins_in_view(world, point, radius_m, v_fov_deg)
    if not len(origins):
        return False
    offsets = point - origins
    distance = np.linalg.norm(offsets, axis=1)
    order = np.argsort(distance, kind="stable")
    resolution = world.vmap.resolution_m
    samples = np.linspace(0.0, 1.0, max(2, int(math.ceil(float(distance.max()) / (resolution / 2.0))) + 1))
    for first in range(0, len(order), batch):
        pick = order[first:first + batch]
        points = origins[pick, None, :] + samples[None, :, None] * offsets[pick, None, :]  # (b, s, 3)
        rim = np.linalg.norm(points - point, axis=2) <= 1.5 * resolution
        states = np.asarray(world.vmap.states_at(points.reshape(-1, 3))).reshape(rim.shape)
        if np.any(np.all((states == FREE) | rim, axis=1)):
            return True
    return False


def note_failure(world: WorldModel, memory: ExplorationMemory, outcome: NavOutcome,
                 clusters: list[FrontierCluster]) -> None:
    """PathNotFound: exclude the frontier (until the map around it changes); a goal that fails twice
    is banned for the rest of the mission. When no goal could even be set, none of `clusters` is
    reachable now: all are excluded."""
    goal = outcome.goal
    if goal is not None and goal.cluster_id is not None:
        world.frontiers.exclude(goal.cluster_id)
        memory.goals.note_failure(goal.target)
    else:
        for c in clusters:
            world.frontiers.exclude(c.id)


def note_unaffordable(memory: ExplorationMemory, outcome: NavOutcome) -> bool:
    """CheckPower refused this goal: never try it again (the battery only goes down). Returns whether
    there was a frontier goal to set aside (False: nothing else to try)."""
    memory.battery_refusals += 1
    goal = outcome.goal
    if goal is None or goal.cluster_id is None:
        return False
    memory.goals.ban(goal.target)
    return True
