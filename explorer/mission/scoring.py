"""Scoring against ground truth (never read by the drone): coverage of the feasible free space,
whether the drone ever flew inside a hazard or an infeasible region, and how the flight compares with
the full-knowledge oracle's tour (`explorer.oracle`). This is the one module of the mission package
that may import the oracle: it scores a mission after the fact."""

from __future__ import annotations

import numpy as np

from explorer.log import get_logger
from explorer.mapping import UNKNOWN, VoxelMap
from explorer.scene.model import Scene
from explorer.sim.ground_truth import GroundTruth

log = get_logger(__name__)


def coverage_target(truth: GroundTruth) -> np.ndarray:
    """(nx, ny, nz) bool: the feasible free voxels that a perfect occupancy map at the ground truth's
    resolution marks free, those whose centre lies more than half a voxel from every wall. The voxels
    that straddle a wall are occupied in any occupancy map (OctoMap's too), so counting them would cap
    coverage at about 0.85 in a 3 m tunnel at 0.2 m; scanning from every feasible point reaches 0.99+
    of this target."""
    return truth.feasible & truth.interior


def coverage(vmap: VoxelMap, truth: GroundTruth, target: np.ndarray | None = None) -> float:
    """Share of `coverage_target(truth)` that the drone's map marks free (0..1)."""
    target = coverage_target(truth) if target is None else target
    total = int(np.count_nonzero(target))
    if total == 0 or vmap.free_voxel_count == 0:
        return 0.0
    same_grid = np.allclose(vmap.origin, truth.origin) and abs(vmap.resolution_m - truth.resolution_m) < 1e-9
    if same_grid and target.shape == tuple(int(n) for n in vmap.shape):
        covered = vmap.free_voxels_in(target)  # the same grid: count in place, nothing listed
    else:
        idx = vmap.free_voxel_indices()
        cells = np.floor((vmap.index_to_world(idx) - truth.origin) / truth.resolution_m).astype(np.int64)
        inside = np.all((cells >= 0) & (cells < np.array(target.shape)), axis=1)
        cells = cells[inside]
        covered = int(np.count_nonzero(target[cells[:, 0], cells[:, 1], cells[:, 2]]))
    return float(min(1.0, covered / total))


def entered_hazard(trajectory: np.ndarray, truth: GroundTruth, step_m: float = 0.1) -> bool:
    """Did the flown trajectory ((k, 3) or (k, 4) with time first) pass inside a hazard or an
    infeasible region? The segments are sampled every `step_m`."""
    pts = np.asarray(trajectory, dtype=np.float64)
    if pts.ndim != 2 or len(pts) == 0:
        return False
    if pts.shape[1] == 4:
        pts = pts[:, 1:]
    samples = [pts[:1]]
    for a, b in zip(pts[:-1], pts[1:], strict=True):
        n = max(1, int(np.ceil(np.linalg.norm(b - a) / step_m)))
        samples.append(a + (b - a) * (np.arange(1, n + 1)[:, None] / n))
    return bool(np.any(truth.in_hazard_or_infeasible(np.vstack(samples))))


def oracle_ratios(scene: Scene, truth: GroundTruth, path_length_m: float, exploration_time_s: float
                  ) -> tuple[float | None, float | None]:
    """(path_over_oracle, time_over_oracle): the mission's flown path over the oracle's tour length,
    and its exploration time over the oracle's time at the robot's max speed. (None, None) when the
    scene has no oracle tour (no feasible space, or home sees the coverage goal by itself), when its
    tour is shorter than the drone is wide (home sees nearly all of it, and a ratio to a few
    centimetres says nothing: `tjunction`'s tour is 0.2 m), or it cannot be computed."""
    from explorer.oracle import compute_oracle  # the oracle loads OR-Tools: only when a mission is scored

    try:
        tour = compute_oracle(scene, truth=truth)
    except (RuntimeError, ValueError, MemoryError) as exc:
        log.warning("no oracle for %s: %s", scene.name, exc)
        return None, None
    if tour is None or tour.tour_m < 2.0 * scene.robot.radius_m:
        return None, None
    return float(path_length_m) / tour.tour_m, float(exploration_time_s) / tour.time_s


def reachable_frontier_count(vmap: VoxelMap, frontier_idx: np.ndarray, truth: GroundTruth,
                             target: np.ndarray | None = None) -> int:
    """How many of the (k, 3) frontier voxels of `vmap` border, on a face, an unknown voxel of the
    coverage target (feasible free space, by ground truth: scoring only): frontier the drone could have
    flown to and looked into. Frontier voxels against the walls' skin or the bounds border nothing of
    the target, so they do not count. `target`: `coverage_target(truth)`, when the caller has it."""
    idx = np.asarray(frontier_idx, dtype=np.int64).reshape(-1, 3)
    if not len(idx):
        return 0
    target = coverage_target(truth) if target is None else target
    counts = np.zeros(len(idx), dtype=bool)
    for axis in range(3):
        for sign in (-1, 1):
            nb = idx.copy()
            nb[:, axis] += sign
            unknown = np.asarray(vmap.states(nb)) == UNKNOWN
            if not unknown.any():
                continue
            points = np.asarray(vmap.index_to_world(nb[unknown]), dtype=np.float64).reshape(-1, 3)
            cells = np.floor((points - truth.origin) / truth.resolution_m).astype(np.int64)
            ok = np.all((cells >= 0) & (cells < np.array(target.shape)), axis=1)
            hit = np.zeros(len(points), dtype=bool)
            hit[ok] = target[cells[ok, 0], cells[ok, 1], cells[ok, 2]]
            counts[np.flatnonzero(unknown)[hit]] = True
    return int(np.count_nonzero(counts))
