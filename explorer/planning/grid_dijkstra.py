"""Shortest distances over a dense voxel grid (26-connected), the one kernel behind geodesic costs
and the search for the nearest valid state.

Why a grid Dijkstra and not a graph library: the passable voxels are already a dense boolean array,
so walking it directly with numba avoids building a sparse graph of millions of edges every time the
map grows. Steps cost their Euclidean length (1, sqrt 2, sqrt 3 voxels), so distances are metric.
"""

from __future__ import annotations

import heapq

import numpy as np
from numba import njit

_OFFSETS = np.array(
    [(di, dj, dk) for di in (-1, 0, 1) for dj in (-1, 0, 1) for dk in (-1, 0, 1)
     if (di, dj, dk) != (0, 0, 0)],
    dtype=np.int64,
)
_STEP_LENGTHS = np.sqrt((_OFFSETS**2).sum(axis=1)).astype(np.float64)


@njit(cache=True)
def _dijkstra(passable, seed_flat, seed_dist, step_m, max_dist_m, offsets, step_lengths):  # pragma: no cover
    nx, ny, nz = passable.shape
    dist = np.full(nx * ny * nz, np.inf)
    heap = [(0.0, np.int64(0))]
    heap.pop()
    for s in range(seed_flat.shape[0]):
        f = seed_flat[s]
        if seed_dist[s] < dist[f]:
            dist[f] = seed_dist[s]
            heapq.heappush(heap, (seed_dist[s], f))
    while len(heap) > 0:
        d, f = heapq.heappop(heap)
        if d > dist[f] or d > max_dist_m:
            continue
        i = f // (ny * nz)
        j = (f // nz) % ny
        k = f % nz
        for n in range(offsets.shape[0]):
            a = i + offsets[n, 0]
            b = j + offsets[n, 1]
            c = k + offsets[n, 2]
            if a < 0 or b < 0 or c < 0 or a >= nx or b >= ny or c >= nz:
                continue
            if not passable[a, b, c]:
                continue
            g = (a * ny + b) * nz + c
            nd = d + step_lengths[n] * step_m
            if nd < dist[g]:
                dist[g] = nd
                heapq.heappush(heap, (nd, g))
    return dist.reshape((nx, ny, nz))


def grid_dijkstra(
    passable: np.ndarray,
    seeds: np.ndarray,
    seed_dist_m: np.ndarray,
    step_m: float,
    max_dist_m: float = np.inf,
) -> np.ndarray:
    """Distances in metres from the seed voxels through `passable` voxels.

    passable:    (nx, ny, nz) bool: voxels that may be entered.
    seeds:       (s, 3) int64 local indices of the sources (need not be passable themselves).
    seed_dist_m: (s,) float64 starting distance of each seed (e.g. its offset from the true source).
    step_m:      the voxel edge length in metres.
    Returns (nx, ny, nz) float64, inf where unreachable or beyond `max_dist_m`.
    """
    passable = np.ascontiguousarray(passable, dtype=np.bool_)
    seeds = np.atleast_2d(np.asarray(seeds, dtype=np.int64))
    shape = np.array(passable.shape)
    inside = np.all((seeds >= 0) & (seeds < shape), axis=1)
    seeds = seeds[inside]
    flat = (seeds[:, 0] * shape[1] + seeds[:, 1]) * shape[2] + seeds[:, 2]
    dist = np.asarray(seed_dist_m, dtype=np.float64).reshape(-1)[inside]
    return _dijkstra(passable, flat.astype(np.int64), dist, float(step_m), float(max_dist_m),
                     _OFFSETS, _STEP_LENGTHS)


def ball_offsets(radius_vox: int) -> np.ndarray:
    """(m, 3) int64 voxel offsets within `radius_vox` of the origin, nearest first."""
    r = int(max(radius_vox, 0))
    ax = np.arange(-r, r + 1)
    grid = np.stack(np.meshgrid(ax, ax, ax, indexing="ij"), axis=-1).reshape(-1, 3)
    d2 = (grid**2).sum(axis=1)
    keep = d2 <= r * r
    grid, d2 = grid[keep], d2[keep]
    return grid[np.argsort(d2, kind="stable")].astype(np.int64)
