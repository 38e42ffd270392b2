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

    def note_returns(self, points: np.ndarray) -> None:
        """Remember the voxels of `points` (n, 3) metres, world frame: the returns of one scan."""
        p = np.asarray(points, dtype=np.float64).reshape(-1, 3)
        if not len(p):
            return
        idx = np.floor((p - self.origin) / self.resolution_m).astype(np.int64)
        idx = idx[np.all((idx >= 0) & (idx < self.shape), axis=1)]
        if not len(idx):
            return
        blocks = idx // BLOCK
        rows = self._btab[blocks[:, 0], blocks[:, 1], blocks[:, 2]]
        missing = rows < 0
        if missing.any():
            new = np.unique(blocks[missing], axis=0)
            self._allocate(new)
            rows = self._btab[blocks[:, 0], blocks[:, 1], blocks[:, 2]]
        self._pool[rows, self._local(idx)] = True

    def held_return(self, voxels: np.ndarray) -> np.ndarray:
        """(k,) bool for voxel indices (k, 3) int64: did a return ever fall inside?"""
        v = np.asarray(voxels, dtype=np.int64).reshape(-1, 3)
        out = np.zeros(len(v), dtype=bool)
        inside = np.all((v >= 0) & (v < self.shape), axis=1)
        if not inside.any():
            return out
        vi = v[inside]
        b = vi // BLOCK
        rows = self._btab[b[:, 0], b[:, 1], b[:, 2]]
        known = rows >= 0
        got = np.zeros(len(vi), dtype=bool)
        got[known] = self._pool[rows[known], self._local(vi[known])]
        out[inside] = got
        return out

    def surface_share(self, cluster) -> float:
        """Share (0-1) of a frontier cluster's voxels that held a return (wall skin)."""
        voxels = np.asarray(cluster.voxels, dtype=np.int64).reshape(-1, 3)
        return float(self.held_return(voxels).mean()) if len(voxels) else 0.0

    def is_skin(self, cluster) -> bool:
        return self.surface_share(cluster) >= SKIN_SHARE

    def _allocate(self, blocks: np.ndarray) -> None:
        need = self._rows + len(blocks)
        if need > len(self._pool):
            grown = np.zeros((max(need, 2 * len(self._pool)), BLOCK3), dtype=bool)
            grown[: self._rows] = self._pool[: self._rows]
            self._pool = grown
        self._btab[blocks[:, 0], blocks[:, 1], blocks[:, 2]] = np.arange(self._rows, need, dtype=np.int32)
        self._rows = need

    @staticmethod
    def _local(idx: np.ndarray) -> np.ndarray:
        r = idx % BLOCK
        return (r[:, 0] * BLOCK + r[:, 1]) * BLOCK + r[:, 2]
