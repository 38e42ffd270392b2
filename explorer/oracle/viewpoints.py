"""Candidate viewpoints of the oracle: feasible robot centres, one per cell of a regular lattice.

Why one per cell: the feasible centres are hundreds of thousands of voxels (a 1 km mine: 725,000 at
0.2 m); what one of them sees differs little from what its neighbours a few decimetres away see. A
lattice of `spacing_m` cells keeps the voxel nearest the middle of the centres inside each cell (the
most central place the robot can be there: away from walls, where it sees most), so candidates stay
about `spacing_m` apart along every tunnel and across it.
"""

from __future__ import annotations

import numpy as np

from explorer.sim.ground_truth import GroundTruth


def candidate_voxels(truth: GroundTruth, spacing_m: float) -> np.ndarray:
    """(n, 3) int64 voxel indices of the candidate viewpoints: in each `spacing_m` cell of the grid that
    holds feasible robot centres, the one nearest their mean. Sorted by cell (deterministic)."""
    if spacing_m <= 0:
        raise ValueError(f"viewpoint spacing must be > 0 m, got {spacing_m}")
    idx = np.argwhere(truth.feasible_centres)
    if len(idx) == 0:
        return np.zeros((0, 3), dtype=np.int64)
    per_cell = max(1, int(round(spacing_m / truth.resolution_m)))
    cells = idx // per_cell
    cell_shape = np.array(truth.shape) // per_cell + 1
    cell_id = np.asarray(np.ravel_multi_index(tuple(cells.T), tuple(cell_shape)), dtype=np.int64)
    order = np.argsort(cell_id, kind="stable")
    idx, cell_id = idx[order], cell_id[order]
    starts = np.flatnonzero(np.r_[True, cell_id[1:] != cell_id[:-1]])
    counts = np.diff(np.r_[starts, len(idx)])
    means = np.add.reduceat(idx.astype(np.float64), starts, axis=0) / counts[:, None]
    group = np.repeat(np.arange(len(starts)), counts)
    dist = np.linalg.norm(idx - means[group], axis=1)
    best = np.lexsort((dist, group))  # by group, then distance: the first of each group is its nearest
    first = np.r_[0, np.cumsum(counts)[:-1]]
    return idx[best[first]]


def voxel_centres(truth: GroundTruth, voxels: np.ndarray) -> np.ndarray:
    """(n, 3) float64 world metres of the centres of (n, 3) voxel indices."""
    return truth.origin + (np.asarray(voxels, dtype=np.float64) + 0.5) * truth.resolution_m


def nearest_feasible_centre(truth: GroundTruth, point: np.ndarray, search_m: float = 1.0) -> np.ndarray | None:
    """(3,) int64 index of the feasible-centre voxel nearest `point` (3,) metres within `search_m`, or None."""
    res = truth.resolution_m
    centre = np.floor((np.asarray(point, dtype=np.float64) - truth.origin) / res).astype(np.int64)
    reach = int(np.ceil(search_m / res))
    lo = np.maximum(centre - reach, 0)
    hi = np.minimum(centre + reach + 1, np.array(truth.shape))
    if np.any(hi <= lo):
        return None
    box = truth.feasible_centres[lo[0]:hi[0], lo[1]:hi[1], lo[2]:hi[2]]
    found = np.argwhere(box) + lo
    if len(found) == 0:
        return None
    dist = np.linalg.norm(voxel_centres(truth, found) - point, axis=1)
    best = int(np.argmin(dist))
    return found[best] if dist[best] <= search_m else None
