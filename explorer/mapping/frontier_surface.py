"""Which frontiers are openings and which are the skin of a rough wall.

A voxel that straddles a rough wall, floor or ceiling is hit by some rays and crossed by others; when
the crossings win, the occupancy map calls it free, and the rock behind it is never seen, so it
borders unknown space: a frontier voxel that no viewpoint can resolve, because every ray that reaches
it ends at the surface inside it. A frontier voxel of a real opening (a tunnel going on into unknown
space, a blind cone of the camera) has never held a return: the rays that reached it ran on to the
sensor's range, or none reached it yet.

`SurfaceMemory` remembers which voxels ever held a return (a bit per voxel, in blocks allocated as
returns arrive, so memory follows the explored walls, not the map's bounds), and `surface_share` tells
how much of a frontier cluster is such wall skin. The mission treats a cluster that is mostly skin as
resolved (explorer/mission/explore.py): chasing one costs a flight and teaches the map nothing.
"""

from __future__ import annotations

import numba
import numpy as np

BLOCK = 8
BLOCK3 = BLOCK ** 3
# A frontier cluster whose voxels held returns at least this often is wall skin, not an opening
# (openings measured in `mine` hold 0.2-0.6: their rim touches the walls; skin patches 0.7-1.0).
SKIN_SHARE = 0.7


class SurfaceMemory:
    """A bit per voxel of the map's grid (`shape` (3,) int64, `origin` (3,) metres, `resolution_m`):
    whether a sensor return ever fell inside it."""

    def __init__(self, origin: np.ndarray, shape: np.ndarray, resolution_m: float) -> None:
        self.origin = np.asarray(origin, dtype=np.float64).reshape(3)
        self.shape = np.asarray(shape, dtype=np.int64).reshape(3)
        self.resolution_m = float(resolution_m)
        nblocks = (self.shape + BLOCK - 1) // BLOCK
        self._btab = np.full(tuple(int(n) for n in nblocks), -1, dtype=np.int32)
        self._pool = np.zeros((64, BLOCK3), dtype=bool)
        self._rows = 0

    @classmethod
    def for_map(cls, vmap) -> SurfaceMemory:
        return cls(vmap.origin, vmap.shape, vmap.resolution_m)

    @property
    def memory_bytes(self) -> int:
        return int(self._btab.nbytes + self._pool.nbytes)

    def note_returns(self, endpoints: np.ndarray, hit: np.ndarray | None = None) -> None:
        """Remember the voxels of the returns of one scan: `endpoints` (n, 3) metres, world frame, and
        `hit` (n,) bool (True = a return; None = all are). Compiled: a scan has ~30,000 rays."""
        p = np.ascontiguousarray(endpoints, dtype=np.float32).reshape(-1, 3)
        h = np.ones(len(p), dtype=np.bool_) if hit is None else np.ascontiguousarray(hit, dtype=np.bool_)
        inv = np.float32(1.0 / self.resolution_m)
        origin = self.origin.astype(np.float32)
        while True:
            rows = _mark_returns(p, h, origin, inv, self.shape, self._btab, self._pool, self._rows)
            if rows >= 0:
                self._rows = rows
                return
            self._rows = -rows - 1  # the pool filled up part way: grow it and go on (marking is idempotent)
            grown = np.zeros((2 * len(self._pool), BLOCK3), dtype=bool)
            grown[: self._rows] = self._pool[: self._rows]
            self._pool = grown

    def held_return(self, voxels: np.ndarray) -> np.ndarray:
        """(k,) bool for voxel indices (k, 3) int64: did a return ever fall inside?"""
        v = np.ascontiguousarray(voxels, dtype=np.int64).reshape(-1, 3)
        return _held(v, self.shape, self._btab, self._pool)

    def surface_share(self, cluster) -> float:
        """Share (0-1) of a frontier cluster's voxels that held a return (wall skin)."""
        voxels = np.asarray(cluster.voxels, dtype=np.int64).reshape(-1, 3)
        return float(self.held_return(voxels).mean()) if len(voxels) else 0.0

    def is_skin(self, cluster) -> bool:
        return self.surface_share(cluster) >= SKIN_SHARE



@numba.njit(cache=True, nogil=True)
def _mark_returns(points, hit, origin, inv_res, shape, btab, pool, rows):  # pragma: no cover - compiled
    """Set the bit of every return's voxel, allocating blocks from `pool` row `rows` on. Returns the
    rows in use, or -(rows + 1) when the pool is full (the caller grows it and calls again)."""
    for n in range(points.shape[0]):
        if not hit[n]:
            continue
        i = int(np.floor((points[n, 0] - origin[0]) * inv_res))
        j = int(np.floor((points[n, 1] - origin[1]) * inv_res))
        k = int(np.floor((points[n, 2] - origin[2]) * inv_res))
        if i < 0 or j < 0 or k < 0 or i >= shape[0] or j >= shape[1] or k >= shape[2]:
            continue
        bi, bj, bk = i // BLOCK, j // BLOCK, k // BLOCK
        row = btab[bi, bj, bk]
        if row < 0:
            if rows >= pool.shape[0]:
                return -(rows + 1)
            row = rows
            btab[bi, bj, bk] = row
            rows += 1
        pool[row, ((i % BLOCK) * BLOCK + (j % BLOCK)) * BLOCK + (k % BLOCK)] = True
    return rows


@numba.njit(cache=True, nogil=True)
def _held(voxels, shape, btab, pool):  # pragma: no cover - compiled
    out = np.zeros(voxels.shape[0], dtype=np.bool_)
    for n in range(voxels.shape[0]):
        i, j, k = voxels[n, 0], voxels[n, 1], voxels[n, 2]
        if i < 0 or j < 0 or k < 0 or i >= shape[0] or j >= shape[1] or k >= shape[2]:
            continue
        row = btab[i // BLOCK, j // BLOCK, k // BLOCK]
        if row >= 0:
            out[n] = pool[row, ((i % BLOCK) * BLOCK + (j % BLOCK)) * BLOCK + (k % BLOCK)]
    return out
