"""SetGoal (Algorithm 1, line 3): the goal configuration for a region, chosen by the region's type.

- void:   first the frontiers nearest the obstacles (to find the region's borders; the goal is held
          at a safety distance from the walls by the validity requirement), then, among those, the
          one nearest the robot;
- branch: the best frontier as far as possible from the robot and from the obstacles
          (score = distance to the robot + the frontier's distance to obstacles, both metres);
- entry:  the middle of the entrance (its position; without one, the mean of the region's opening:
          its largest frontier, where the region runs on into unknown space; a small patch is a niche
          in the wall, not the way on).
- None:   the frontier nearest the robot (classic frontier exploration; the paper's App2 baseline).

Frontiers that face the floor or the ceiling (the sensor's blind cones above and below the drone)
come after all sideways ones, whatever the type.

A frontier voxel borders unknown space, so it is usually not a valid state: the goal is moved to the
nearest valid state reached through known free space, preferring the robot's side
(`ValidityChecker.nearest_valid_state`). When the preferred frontier has no valid state nearby, the
next one in the same order is taken. The returned goal is always valid in the map at call time.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from explorer.log import get_logger
from explorer.planning.validity import ValidityChecker

log = get_logger(__name__)


@dataclass
class Goal:
    """position: (3,) float64 metres, a valid state; target: (3,) the frontier or entrance point it
    stands for; cluster_id: the frontier cluster chosen (None for an entrance or a given point)."""

    position: np.ndarray
    cluster_id: int | None
    reason: str
    target: np.ndarray


def region_type_name(region_type: object) -> str | None:
    """"void" / "branch" / "entry" from a RegionType enum or a string; None stays None."""
    if region_type is None:
        return None
    name = str(getattr(region_type, "value", region_type)).lower()
    if name not in ("void", "branch", "entry"):
        raise ValueError(f"unknown region type {region_type!r}; expected void, branch or entry")
    return name


def cluster_target(cluster, vmap) -> np.ndarray:
    """(3,) the frontier voxel of `cluster` nearest its centroid (the centroid itself may be unknown)."""
    centroid = np.asarray(cluster.centroid, dtype=np.float64).reshape(3)
    voxels = np.asarray(getattr(cluster, "voxels", np.zeros((0, 3))), dtype=np.int64).reshape(-1, 3)
    if not len(voxels):
        return centroid
    centres = np.asarray(vmap.index_to_world(voxels), dtype=np.float64)
    return centres[int(np.argmin(np.linalg.norm(centres - centroid, axis=1)))]


def _is_floor_or_ceiling(cluster, max_vertical: float) -> bool:
    """A frontier facing straight up or down: the sensor's blind cones above and below the drone (its
    vertical field of view is limited) leave such patches wherever it hovers, and flying to one only
    opens the other. They are tried after every frontier that faces sideways."""
    direction = np.asarray(getattr(cluster, "direction", np.zeros(3)), dtype=np.float64).reshape(-1)
    return direction.size == 3 and abs(float(direction[2])) > max_vertical


def _sees(target: np.ndarray, v_fov_deg: float, margin_m: float):
    """Filter of positions from which a camera with vertical FOV `v_fov_deg` sees `target` (3,): the
    target must lie outside the blind cones above and below, i.e. at an elevation within v_fov / 2."""
    tan_half = np.tan(np.radians(min(max(v_fov_deg, 1.0), 179.0) / 2.0))

    def accept(positions: np.ndarray) -> np.ndarray:
        d = np.asarray(target, dtype=np.float64) - positions
        horizontal = np.linalg.norm(d[:, :2], axis=1)
        return np.abs(d[:, 2]) + margin_m <= horizontal * tan_half

    return accept


def _ordered_candidates(kind: str | None, clusters: Sequence, targets: np.ndarray, robot: np.ndarray,
                        wall_tolerance_m: float, max_vertical: float) -> list[tuple[int, str]]:
    """(cluster index, reason) in order of preference for the region type (sideways frontiers first)."""
    d_robot = np.linalg.norm(targets - robot, axis=1)
    d_obst = np.array([float(getattr(c, "obstacle_distance_m", 0.0)) for c in clusters])
    vertical = [_is_floor_or_ceiling(c, max_vertical) for c in clusters]
    if kind == "void":
        near_wall = d_obst <= d_obst.min() + wall_tolerance_m
        order = sorted(range(len(clusters)), key=lambda i: (vertical[i], not near_wall[i], d_robot[i]))
        return [(i, f"void: frontier near the walls ({d_obst[i]:.2f} m from obstacles), nearest the robot "
                 f"({d_robot[i]:.2f} m)") for i in order]
    if kind == "branch":
        score = d_robot + d_obst
        order = sorted(range(len(clusters)), key=lambda i: (vertical[i], -score[i]))
        return [(i, f"branch: frontier farthest from robot and obstacles ({d_robot[i]:.2f} m + "
                 f"{d_obst[i]:.2f} m)") for i in order]
    if kind == "entry":
        size = [int(getattr(c, "size", 0)) for c in clusters]
        order = sorted(range(len(clusters)), key=lambda i: (vertical[i], -size[i], d_robot[i]))
        return [(i, f"entry: middle of the opening (the largest frontier, {size[i]} voxels)") for i in order]
    order = sorted(range(len(clusters)), key=lambda i: (vertical[i], d_robot[i]))
    return [(i, f"{kind or 'nearest'}: frontier nearest the robot ({d_robot[i]:.2f} m)") for i in order]


def set_goal(region_type, clusters: Sequence, vmap, robot_position: np.ndarray, robot_radius_m: float,
             entrance=None, *, validity: ValidityChecker | None = None, safety_margin_m: float = 0.1,
             wall_tolerance_m: float = 1.0, max_snap_m: float = 3.0, max_vertical: float = 0.8,
             sensor_v_fov_deg: float | None = None, roomy_margin_m: float = 0.2) -> Goal | None:
    """SetGoal: a valid goal for a region of `region_type` (see the module docstring), or None.

    clusters: FrontierCluster-like objects (id, voxels, centroid, obstacle_distance_m) of the region.
    entrance: an Entrance (with `.position`) or a (3,) point, used for `entry` regions.
    validity: the planner's checker, so that the goal meets the same clearance as the plan; by default
              one is made from `robot_radius_m` and `safety_margin_m`.
    wall_tolerance_m: in a void, frontiers within this much of the nearest-to-obstacles one count as
              "near the walls".
    max_vertical: frontiers whose `direction` has |z| above this face the floor or ceiling and are
              tried last (see `_is_floor_or_ceiling`).
    sensor_v_fov_deg: the camera's vertical field of view. When given, the goal for a floor/ceiling
              frontier is placed where the camera sees it (off to the side, outside the blind cone),
              not right under or over it, where it can never be seen.
    roomy_margin_m: goals with this much clearance beyond the planner's requirement are preferred
              (see `ValidityChecker.nearest_valid_state`): fewer conflicts and re-plans on arrival.
    """
    kind = region_type_name(region_type)
    validity = validity or ValidityChecker(vmap, robot_radius_m, safety_margin_m)
    robot = np.asarray(robot_position, dtype=np.float64).reshape(3)
    if kind == "entry" and entrance is not None:
        target = np.asarray(getattr(entrance, "position", entrance), dtype=np.float64).reshape(3)
        pos = validity.nearest_valid_state(target, toward=robot, max_radius_m=max_snap_m,
                                           roomy_margin_m=roomy_margin_m)
        if pos is not None:
            return Goal(pos, None, "entry: middle of the entrance", target)
        log.info("SetGoal: no valid state within %.1f m of the entrance at %s", max_snap_m, target.round(2))
    clusters = list(clusters)
    if not clusters:
        log.info("SetGoal: no frontier clusters for a %s region", kind)
        return None
    targets = np.stack([cluster_target(c, vmap) for c in clusters])
    candidates = _ordered_candidates(kind, clusters, targets, robot, wall_tolerance_m, max_vertical)
    if kind == "entry":  # no entrance given: the middle (frontier mean) of the region's opening
        targets = np.stack([np.asarray(c.centroid, dtype=np.float64) for c in clusters])
    for i, reason in candidates:
        accept = None
        if sensor_v_fov_deg is not None and _is_floor_or_ceiling(clusters[i], max_vertical):
            accept = _sees(targets[i], sensor_v_fov_deg, validity.resolution_m)
        pos = validity.nearest_valid_state(targets[i], toward=robot, max_radius_m=max_snap_m, accept=accept,
                                           roomy_margin_m=roomy_margin_m)
        if pos is not None:
            log.debug("SetGoal: frontier %s at %s facing %s (%s)", getattr(clusters[i], "id", i),
                      targets[i].round(2).tolist(), np.round(getattr(clusters[i], "direction", ()), 2).tolist(), reason)
            return Goal(pos, int(getattr(clusters[i], "id", i)), reason, targets[i].copy())
        log.debug("SetGoal: frontier %s has no valid state within %.1f m", getattr(clusters[i], "id", i),
                  max_snap_m)
    log.info("SetGoal: none of %d frontier(s) has a valid state nearby", len(clusters))
    return None
