"""Clearance: how far a free voxel is from anything the drone must not fly into, kept up to date locally.

Clearance of a free voxel = Euclidean distance (metres) from its centre to the centre of the nearest
voxel that is occupied, unknown, or outside the grid (unknown space is not flown through), capped at
`clearance_cap_m`; 0 for voxels that are not free. Because of the cap, an insertion that changed the
index box [lo, hi] can only change clearance within that box grown by c = ceil(cap / resolution)
voxels, and those values depend only on states within a further c voxels: the update recomputes an
exact Euclidean distance transform (Felzenszwalb-Huttenlocher, compiled) on that window and writes
back the inner part. Values are stored as uint8 steps of cap / 250 (8 mm at the 2 m default) in pool
rows aligned with the occupancy blocks, so a look-up is an array read.

Lazy: an insertion only marks the blocks of that window dirty; a read recomputes the dirty blocks it
needs first (grouped into a few boxes), so consecutive scans that change almost the same space cost
one transform when the planner reads it, and CheckCollision's look-ups along the remaining path
recompute only the blocks the path crosses. Every value read is exact for the map as it is.
"""

from __future__ import annotations

import math
import weakref
from typing import Protocol

import numpy as np

from explorer.mapping.blocks import BLOCK3, BLOCK_SHIFT, lookup_kernel, lookup_points_kernel
from explorer.mapping.clearance_kernels import clear_of_within_kernel, free_window_kernel, store_clearance_kernel
from explorer.mapping.edt import squared_edt_kernel
from explorer.mapping.records import OccupancyParams

assert BLOCK_SHIFT == 3, "ClearanceField.at_point hard-codes 8^3-voxel blocks"



class BlockMap(Protocol):
    """What the clearance reads of the map that owns it (`VoxelMap`): the grid, and the block storage
    its pool shares rows with (blocks.py). Read through the map at every use: the map replaces its
    arrays when it grows."""

    params: OccupancyParams
    resolution_m: float
    origin: np.ndarray
    shape: np.ndarray
    _btab: np.ndarray
    _state: np.ndarray
    _nalloc: np.ndarray
    _block_coords: np.ndarray

    def world_to_index(self, points) -> tuple[np.ndarray, np.ndarray]: ...
    def dense(self, pool: np.ndarray, lo, hi, fill) -> np.ndarray: ...
    def _clip_box(self, lo, hi) -> tuple[np.ndarray, np.ndarray]: ...


class ClearanceField:
    """Capped clearance of a `VoxelMap`, stored per block; updated by `VoxelMap.insert_scan`."""

    def __init__(self, vmap: BlockMap) -> None:
        # A weak proxy, not a reference: the map owns this field (`VoxelMap.clearance`), and a strong
        # reference back would make the pair a cycle that only the cyclic garbage collector frees. A
        # mission's map (some MB of numpy blocks) then outlived the mission until the next full
        # collection, which comes only now and then, and a long-running server's memory grew by about
        # the size of a map a mission. The field is read only through its map, which outlives it.
        self._map: BlockMap = weakref.proxy(vmap)
        self.cap_m = float(vmap.params.clearance_cap_m)
        self.cap_voxels = int(math.ceil(self.cap_m / vmap.resolution_m - 1e-9))
        self.step_m = self.cap_m / 250.0
        self._pool = np.zeros((0, BLOCK3), np.uint8)
        self._o = [float(v) for v in vmap.origin]
        self._res = float(vmap.resolution_m)
        self._shape = [int(v) for v in vmap.shape]
        self._dirty = np.zeros(vmap._btab.shape, bool)  # blocks whose stored values may be stale
        self._n_dirty = 0
        self.recomputed_blocks = 0  # blocks brought up to date so far (cost counter)

    @property
    def row_nbytes(self) -> int:
        return BLOCK3 * self._pool.itemsize

    def grow(self, cap: int) -> None:
        """Pool rows for `cap` blocks (the map grew its pools to that capacity)."""
        out = np.zeros((cap, BLOCK3), np.uint8)
        out[: self._pool.shape[0]] = self._pool
        self._pool = out

    def window_for(self, lo, hi) -> tuple[np.ndarray, np.ndarray]:
        """Inclusive index box whose clearance an insertion changing [lo, hi] can affect."""
        c = self.cap_voxels
        return self._map._clip_box(np.asarray(lo) - c, np.asarray(hi) + c)

    def _squared_window(self, lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray | None, np.ndarray]:
        """Squared EDT (voxel units) for the free voxels of [lo, hi], exact below the cap, and the grid
        index of its voxel [0, 0, 0]; None when nothing in [lo, hi] is free.

        The states come from the window [lo - c, hi + c], c = cap + 1 voxels, and the transform runs on
        the bounding box of its free voxels grown by one voxel: that shell holds no free voxel, and for
        a free voxel q any obstacle p outside the shell is no nearer than p clamped onto the shell, so
        the crop changes no value (in a tunnel it is a tenth of the window)."""
        vmap = self._map
        c = self.cap_voxels + 1
        wlo, whi = lo - c, hi + c
        free = np.zeros(tuple(int(n) for n in whi - wlo + 1), dtype=bool)
        box = free_window_kernel(wlo, whi, vmap.shape, vmap._btab, vmap._state, free)
        # any free voxel of the inner part [lo, hi]?
        if np.any(box[3:] < c) or np.any(box[:3] > np.asarray(free.shape) - 1 - c) or not \
                free[c:-c, c:-c, c:-c].any():
            return None, wlo
        a = np.maximum(box[:3] - 1, 0)
        b = np.minimum(box[3:] + 2, np.asarray(free.shape))
        sub = np.ascontiguousarray(free[a[0]:b[0], a[1]:b[1], a[2]:b[2]])
        big = float((self.cap_voxels + 2) ** 2)
        return squared_edt_kernel(sub, big), wlo + a

    def compute(self, lo, hi) -> np.ndarray:
        """(nx, ny, nz) float32 exact capped clearance of the inclusive box [lo, hi] from the states
        (not the stored values): the reference the incremental store must equal."""
        vmap = self._map
        lo, hi = vmap._clip_box(lo, hi)
        out = np.zeros(tuple(int(n) for n in hi - lo + 1), np.float32)
        sq, org = self._squared_window(lo, hi)
        if sq is None:
            return out
        a = np.maximum(lo, org)
        b = np.minimum(hi + 1, org + np.asarray(sq.shape))
        if np.all(b > a):
            part = sq[a[0] - org[0]:b[0] - org[0], a[1] - org[1]:b[1] - org[1], a[2] - org[2]:b[2] - org[2]]
            out[a[0] - lo[0]:b[0] - lo[0], a[1] - lo[1]:b[1] - lo[1], a[2] - lo[2]:b[2] - lo[2]] = np.minimum(
                np.sqrt(part) * vmap.resolution_m, self.cap_m).astype(np.float32)
        return out

    def update(self, lo, hi) -> None:
        """States changed in the inclusive index box [lo, hi]: the blocks whose clearance that can change
        are marked dirty (recomputed when read)."""
        ilo, ihi = self.window_for(lo, hi)
        if np.any(ihi < ilo):
            return
        blo, bhi = ilo >> BLOCK_SHIFT, ihi >> BLOCK_SHIFT
        self._dirty[blo[0]:bhi[0] + 1, blo[1]:bhi[1] + 1, blo[2]:bhi[2] + 1] = True
        self._n_dirty = -1  # unknown: recounted when needed

    def _store(self, ilo: np.ndarray, ihi: np.ndarray) -> None:
        """Recompute and store the exact clearance of the inclusive index box [ilo, ihi] (in the grid)."""
        sq, org = self._squared_window(ilo, ihi)
        if sq is None:
            sq = np.zeros((0, 0, 0), np.float64)
        store_clearance_kernel(sq, org, ilo, ihi, self._map._btab, self._pool, self._res, self.cap_m,
                                 self.step_m)

    @property
    def dirty_blocks(self) -> int:
        """Blocks whose stored clearance waits for a recomputation."""
        if self._n_dirty < 0:
            self._n_dirty = int(np.count_nonzero(self._dirty))
        return self._n_dirty

    def refresh(self, lo=None, hi=None) -> None:
        """Bring the stored values of the inclusive index box [lo, hi] (default: everything) up to date."""
        if self.dirty_blocks == 0:
            return
        if lo is None or hi is None:
            self._refresh_blocks(np.argwhere(self._dirty))
            return
        lo, hi = self._map._clip_box(lo, hi)
        if np.any(hi < lo):
            return
        blo, bhi = lo >> BLOCK_SHIFT, hi >> BLOCK_SHIFT
        sub = self._dirty[blo[0]:bhi[0] + 1, blo[1]:bhi[1] + 1, blo[2]:bhi[2] + 1]
        if sub.any():
            self._refresh_blocks(np.argwhere(sub) + blo)

    def _refresh_points(self, idx: np.ndarray) -> None:
        """Refresh the dirty blocks holding the (n, 3) in-grid voxel indices `idx`."""
        if self.dirty_blocks == 0 or not len(idx):
            return
        b = idx >> BLOCK_SHIFT
        d = self._dirty[b[:, 0], b[:, 1], b[:, 2]]
        if d.any():
            self._refresh_blocks(np.unique(b[d], axis=0))

    def _refresh_blocks(self, blocks: np.ndarray) -> None:
        """Recompute the (k, 3) dirty block coordinates in boxes at least half full of them (a box is
        halved across its longest side until it is), then mark them clean."""
        boxes = [np.asarray(blocks, np.int64)]
        while boxes:
            bl = boxes.pop()
            lo, hi = bl.min(axis=0), bl.max(axis=0)
            span = hi - lo + 1
            if len(bl) > 1 and 2 * len(bl) < int(np.prod(span)):
                ax = int(np.argmax(span))
                left = bl[:, ax] < lo[ax] + span[ax] // 2
                boxes += [bl[left], bl[~left]]
                continue
            vlo, vhi = self._map._clip_box(lo << BLOCK_SHIFT, ((hi + 1) << BLOCK_SHIFT) - 1)
            self._store(vlo, vhi)
            self._dirty[lo[0]:hi[0] + 1, lo[1]:hi[1] + 1, lo[2]:hi[2] + 1] = False
            self.recomputed_blocks += int(np.prod(span))
        self._n_dirty = -1

    def recompute_all(self) -> None:
        """Recompute every allocated block now (reference; cost grows with the map)."""
        rows = int(self._map._nalloc[0])
        if rows:
            self._dirty[:] = False
            coords = self._map._block_coords[:rows].astype(np.int64)
            self._dirty[coords[:, 0], coords[:, 1], coords[:, 2]] = True
            self._n_dirty = -1
            self.refresh()

    def at(self, points) -> np.ndarray:
        """(n,) float32 metres at (n, 3) world points; 0 outside the grid or where not free."""
        vmap = self._map
        p = np.ascontiguousarray(points, dtype=np.float64).reshape(-1, 3)
        if self.dirty_blocks:
            idx, inside = vmap.world_to_index(p)
            self._refresh_points(idx[inside])
        vals = lookup_points_kernel(p, vmap.origin, self._res, vmap.shape, vmap._btab, self._pool,
                                      np.uint8(0), np.uint8(0))
        return vals.astype(np.float32) * np.float32(self.step_m)

    def at_least(self, points, threshold_m: float) -> np.ndarray:
        """(n,) bool: `at(points) >= threshold_m`, without recomputing dirty blocks: while any block is
        dirty the answer comes from the states (no voxel that is not free within the distance that
        the stored, quantised clearance would need to fall below the threshold), which is exact and
        costs ~100 look-ups per point, far less than a transform for CheckCollision's few hundred."""
        p = np.ascontiguousarray(points, dtype=np.float64).reshape(-1, 3)
        if self.dirty_blocks == 0:
            return np.asarray(self.at(p), dtype=np.float64) >= threshold_m
        max_sq = self._max_sq_below(float(threshold_m))
        if max_sq is None:  # the threshold is above the cap: nothing qualifies
            return np.zeros(len(p), bool)
        vmap = self._map
        return clear_of_within_kernel(p, vmap.origin, self._res, vmap.shape, vmap._btab, vmap._state,
                                        max_sq)

    def _max_sq_below(self, threshold_m: float) -> int | None:
        """The largest squared voxel distance n whose stored clearance (as `at` returns it) is below
        `threshold_m` (the stored value grows with n); None when even the cap is below it."""
        cache = self.__dict__.setdefault("_max_sq_cache", {})
        if threshold_m not in cache:
            step32, cap32 = np.float32(self.step_m), np.float32(self.cap_m)
            found = None
            for n in range(0, (self.cap_voxels + 2) ** 2 + 1):
                v = np.float32(min(math.sqrt(n) * self._res, self.cap_m))
                stored = np.float32(np.uint8(np.rint(v / step32))) * step32
                if float(stored) >= threshold_m:
                    found = n - 1
                    break
            if found is None and float(np.float32(np.uint8(np.rint(cap32 / step32))) * step32) >= threshold_m:
                found = (self.cap_voxels + 2) ** 2
            cache[threshold_m] = found
        return cache[threshold_m]

    def at_index(self, idx) -> np.ndarray:
        i = np.ascontiguousarray(idx, dtype=np.int64).reshape(-1, 3)
        if self.dirty_blocks:
            inside = np.all((i >= 0) & (i < self._map.shape), axis=1)
            self._refresh_points(i[inside])
        vals = lookup_kernel(i, self._map.shape, self._map._btab, self._pool, np.uint8(0), np.uint8(0))
        return vals.astype(np.float32) * np.float32(self.step_m)

    def at_point(self, x: float, y: float, z: float) -> float:
        """One point, in plain Python (no array set-up): about a microsecond."""
        res, o, s = self._res, self._o, self._shape
        ix = math.floor((x - o[0]) / res)
        iy = math.floor((y - o[1]) / res)
        iz = math.floor((z - o[2]) / res)
        if not (0 <= ix < s[0] and 0 <= iy < s[1] and 0 <= iz < s[2]):
            return 0.0
        if self._n_dirty and self._dirty.item(ix >> 3, iy >> 3, iz >> 3):  # BLOCK_SHIFT = 3
            self._refresh_blocks(np.array([[ix >> 3, iy >> 3, iz >> 3]], np.int64))
        b = self._map._btab.item(ix >> 3, iy >> 3, iz >> 3)
        if b < 0:
            return 0.0
        return self._pool.item(b, ((ix & 7) << 6) | ((iy & 7) << 3) | (iz & 7)) * self.step_m

    def dense(self, lo, hi) -> np.ndarray:
        """(nx, ny, nz) float32 stored clearance over the inclusive index box, clipped to the grid."""
        self.refresh(lo, hi)
        return self._map.dense(self._pool, lo, hi, 0).astype(np.float32) * np.float32(self.step_m)
