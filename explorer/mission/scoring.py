"""Scoring against ground truth (never read by the drone): coverage of the feasible free space and
whether the drone ever flew inside a hazard or an infeasible region."""

from __future__ import annotations

import numpy as np

from explorer.mapping import VoxelMap
from explorer.sim.ground_truth import GroundTruth


def coverage(vmap: VoxelMap, truth: GroundTruth) -> float:
    """Explored free volume of the feasible space over its ground-truth volume (0..1)."""
    if truth.feasible_free_volume_m3 <= 0:
        return 0.0
    idx = vmap.free_voxel_indices()
    if not len(idx):
        return 0.0
    centres = vmap.index_to_world(idx)
    covered = np.count_nonzero(truth.is_feasible_at(centres)) * vmap.voxel_volume_m3
    return float(min(1.0, covered / truth.feasible_free_volume_m3))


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
