"""Clearance: how far a free voxel is from anything the drone must not fly into, kept up to date locally.

Clearance of a free voxel = Euclidean distance (metres) from its centre to the centre of the nearest
voxel that is occupied, unknown, or outside the grid (unknown space is not flown through), capped at
`clearance_cap_m`; 0 for voxels that are not free. Because of the cap, an insertion that changed the
index box [lo, hi] can only change clearance within that box grown by c = ceil(cap / resolution)
voxels, and those values depend only on states within a further c voxels: the update recomputes an
exact Euclidean distance transform (Felzenszwalb-Huttenlocher, compiled) on that window and writes
back the inner part. Values are stored
as uint8 steps of cap / 250 (8 mm at the 2 m default) in pool rows aligned with the occupancy blocks,
so a look-up is an array read.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from explorer.mapping import _kernels as K

assert K.BLOCK_SHIFT == 3, "ClearanceField.at_point hard-codes 8^3-voxel blocks"

if TYPE_CHECKING:
    from explorer.mapping.voxel_map import VoxelMap


class ClearanceField:
    """Capped clearance of a `VoxelMap`, stored per block; updated by `VoxelMap.insert_scan`."""

    def __init__(self, vmap: VoxelMap) -> None:
        self._map = vmap
        self.cap_m = float(vmap.params.clearance_cap_m)
        self.cap_voxels = int(math.ceil(self.cap_m / vmap.resolution_m - 1e-9))
        self.step_m = self.cap_m / 250.0
        self._pool = np.zeros((0, K.BLOCK3), np.uint8)
        self._o = [float(v) for v in vmap.origin]
        self._res = float(vmap.resolution_m)
        self._shape = [int(v) for v in vmap.shape]

    @property
    def row_nbytes(self) -> int:
        return K.BLOCK3 * self._pool.itemsize

    def _grow(self, cap: int) -> None:
        out = np.zeros((cap, K.BLOCK3), np.uint8)
        out[: self._pool.shape[0]] = self._pool
        self._pool = out

    def window_for(self, lo, hi) -> tuple[np.ndarray, np.ndarray]:
        """Inclusive index box whose clearance an insertion changing [lo, hi] can affect."""
        c = self.cap_voxels
        return self._map._clip_box(np.asarray(lo) - c, np.asarray(hi) + c)

    def compute(self, lo, hi) -> np.ndarray:
        """(nx, ny, nz) float32 exact capped clearance of the inclusive box [lo, hi] from the states
        (not the stored values): the reference the incremental store must equal."""
        vmap = self._map
        lo, hi = vmap._clip_box(lo, hi)
        c = self.cap_voxels + 1
        wlo, whi = lo - c, hi + c
        free = np.zeros(tuple(int(n) for n in whi - wlo + 1), dtype=bool)
        clo, chi = vmap._clip_box(wlo, whi)
        if np.all(chi >= clo):
            sub = vmap.dense_states(clo, chi) == K.FREE
            o = clo - wlo
            free[o[0] : o[0] + sub.shape[0], o[1] : o[1] + sub.shape[1], o[2] : o[2] + sub.shape[2]] = sub
        inner = free[c:-c, c:-c, c:-c]
        if not inner.any():
            return np.zeros(inner.shape, np.float32)
        big = float((self.cap_voxels + 2) ** 2)
        sq = K.squared_edt_kernel(free, big)[c:-c, c:-c, c:-c]
        return np.minimum(np.sqrt(sq) * vmap.resolution_m, self.cap_m).astype(np.float32)

    def update(self, lo, hi) -> None:
        """Refresh the stored clearance after states changed in the inclusive index box [lo, hi]."""
        ilo, ihi = self.window_for(lo, hi)
        if np.any(ihi < ilo):
            return
        values = np.rint(self.compute(ilo, ihi) / self.step_m).astype(np.uint8)
        K.scatter_kernel(ilo, ihi, self._map._btab, self._pool, values)

    def recompute_all(self) -> None:
        """Recompute the whole known box (reference; cost grows with the map)."""
        lo, hi = self._map.known_index_box()
        if np.all(hi >= lo):
            self.update(lo, hi)

    def at(self, points) -> np.ndarray:
        """(n,) float32 metres at (n, 3) world points; 0 outside the grid or where not free."""
        vmap = self._map
        p = np.ascontiguousarray(points, dtype=np.float64).reshape(-1, 3)
        vals = K.lookup_points_kernel(p, vmap.origin, self._res, vmap.shape, vmap._btab, self._pool,
                                      np.uint8(0), np.uint8(0))
        return vals.astype(np.float32) * np.float32(self.step_m)

    def at_index(self, idx) -> np.ndarray:
        i = np.ascontiguousarray(idx, dtype=np.int64).reshape(-1, 3)
        vals = K.lookup_kernel(i, self._map.shape, self._map._btab, self._pool, np.uint8(0), np.uint8(0))
        return vals.astype(np.float32) * np.float32(self.step_m)

    def at_point(self, x: float, y: float, z: float) -> float:
        """One point, in plain Python (no array set-up): about a microsecond."""
        res, o, s = self._res, self._o, self._shape
        ix = math.floor((x - o[0]) / res)
        iy = math.floor((y - o[1]) / res)
        iz = math.floor((z - o[2]) / res)
        if not (0 <= ix < s[0] and 0 <= iy < s[1] and 0 <= iz < s[2]):
            return 0.0
        b = self._map._btab.item(ix >> 3, iy >> 3, iz >> 3)  # BLOCK_SHIFT = 3
        if b < 0:
            return 0.0
        return self._pool.item(b, ((ix & 7) << 6) | ((iy & 7) << 3) | (iz & 7)) * self.step_m

    def dense(self, lo, hi) -> np.ndarray:
        """(nx, ny, nz) float32 stored clearance over the inclusive index box, clipped to the grid."""
        return self._map.dense(self._pool, lo, hi, 0).astype(np.float32) * np.float32(self.step_m)
