"""What the region tracker may reuse from one update to the next, and where the map changed.

`RegionTracker.update` re-segments the known box every time, but most of the work depends only on
the map near a voxel: the ray ring of a ridge voxel sees no further than the cast range, an entrance
width no further than its search window, an opening's width no further than its margin. The map
changes near the drone only, so those results are kept on grids aligned with the map's index space
and reused wherever no voxel changed within their reach. `ChangeMap` tells where: the fine states of
the known box are compared with the previous ones and reduced to blocks of `block` voxels, whose
distance to the nearest changed block gives a conservative "changed within r metres" test.
"""

from __future__ import annotations

import numba
import numpy as np
from scipy import ndimage

from explorer.mapping.states import UNKNOWN


def realign(old: np.ndarray, old_lo: np.ndarray, new_lo: np.ndarray, new_shape: tuple[int, ...],
            fill) -> np.ndarray:
    """`old` (a grid whose [0, 0, 0] is index `old_lo`) copied into a grid of `new_shape` whose
    [0, 0, 0] is index `new_lo`; cells `old` does not cover are `fill`."""
    out = np.full(new_shape, fill, old.dtype)
    a = np.maximum(old_lo, new_lo)
    b = np.minimum(old_lo + np.asarray(old.shape), new_lo + np.asarray(new_shape))
    if old.size and np.all(b > a):
        dst = tuple(slice(int(x - n), int(y - n)) for x, y, n in zip(a, b, new_lo, strict=True))
        src = tuple(slice(int(x - o), int(y - o)) for x, y, o in zip(a, b, old_lo, strict=True))
        out[dst] = old[src]
    return out


class ChangeMap:
    """Where the fine states changed between two updates, at the resolution of `block`-voxel blocks.

    After `update(fine, lo)` (the dense states of the known box, [0, 0, 0] at map index `lo`),
    `changed_near(idx, r)` says for fine voxel coordinates of the box whether a changed voxel may lie
    within `r` metres (conservative: True can be a false alarm, False is certain)."""

    def __init__(self, resolution_m: float, block: int = 8):
        self.resolution_m = resolution_m
        self.block = block
        self._prev = np.zeros((0, 0, 0), np.int8)
        self._prev_lo = np.zeros(3, np.int64)
        self.lo = np.zeros(3, np.int64)
        self.block_dist_m = np.zeros((0, 0, 0), np.float32)
        self.n_changed = 0
        self.previous = np.zeros((0, 0, 0), np.int8)
        self.current = np.zeros((0, 0, 0), np.int8)

    def update(self, fine: np.ndarray, lo: np.ndarray) -> int:
        """Compare `fine` with the previous states; returns the number of changed voxels."""
        prev = realign(self._prev, self._prev_lo, lo, fine.shape, UNKNOWN)
        b = self.block
        nb = tuple(-(-n // b) for n in fine.shape)
        blocks = np.zeros(nb, bool)
        n = _changed_blocks(fine, prev, b, blocks)
        self.previous = prev  # the previous update's states, aligned with `fine`
        self.current = fine
        self._prev, self._prev_lo, self.lo = fine, np.asarray(lo, np.int64).copy(), np.asarray(lo, np.int64)
        self.n_changed = n
        if not blocks.any():
            self.block_dist_m = np.full(nb, np.inf, np.float32)
        elif blocks.all():
            self.block_dist_m = np.zeros(nb, np.float32)
        else:
            d = ndimage.distance_transform_edt(~blocks)
            # a changed voxel in a block d blocks away is at least (d - sqrt 3) blocks from any voxel here
            self.block_dist_m = (np.maximum(d - np.sqrt(3.0), 0.0) * b * self.resolution_m).astype(np.float32)
        return n

    def unchanged(self, win: tuple[slice, ...]) -> bool:
        """True when no fine voxel in the window `win` (slices of the current box) changed."""
        return bool(np.array_equal(self.current[win], self.previous[win]))

    def changed_near(self, idx: np.ndarray, radius_m: float) -> np.ndarray:
        """(n,) bool for (n, 3) fine voxel coordinates of the current box (floats are floored)."""
        idx = np.atleast_2d(np.asarray(idx))
        if self.block_dist_m.size == 0:
            return np.ones(len(idx), bool)
        blk = np.floor(idx / self.block).astype(np.int64)
        blk = np.clip(blk, 0, np.asarray(self.block_dist_m.shape) - 1)
        return self.block_dist_m[tuple(blk.T)] <= radius_m

    def far_grid(self, radius_m: float, factor: int, shape: tuple[int, ...]) -> np.ndarray:
        """(shape) bool on the grid `factor` times coarser than the fine box: True where no voxel
        changed within `radius_m`."""
        far = self.block_dist_m > radius_m
        per = self.block // factor
        up = np.repeat(np.repeat(np.repeat(far, per, 0), per, 1), per, 2)
        out = np.zeros(shape, bool)
        s = tuple(min(a, b) for a, b in zip(shape, up.shape, strict=True))
        out[: s[0], : s[1], : s[2]] = up[: s[0], : s[1], : s[2]]
        return out


@numba.njit(cache=True)
def _changed_blocks(a, b, block, out):  # pragma: no cover - compiled
    nx, ny, nz = a.shape
    n = 0
    for i in range(nx):
        for j in range(ny):
            for k in range(nz):
                if a[i, j, k] != b[i, j, k]:
                    n += 1
                    out[i // block, j // block, k // block] = True
    return n


@numba.njit(cache=True)
def labels_near(labels, cells, search, out):  # pragma: no cover - compiled
    """For each (m, 3) cell of `labels`, its label; where that is 0 and `search` > 0, the most common
    non-zero label within `search` cells (Chebyshev), else 0. Writes (m,) into `out`."""
    nx, ny, nz = labels.shape
    vals = np.empty((2 * search + 1) ** 3, np.int32)
    for i in range(cells.shape[0]):
        x, y, z = cells[i, 0], cells[i, 1], cells[i, 2]
        out[i] = 0
        if 0 <= x < nx and 0 <= y < ny and 0 <= z < nz and labels[x, y, z] > 0:
            out[i] = labels[x, y, z]
            continue
        m = 0
        for a in range(max(x - search, 0), min(x + search + 1, nx)):
            for b in range(max(y - search, 0), min(y + search + 1, ny)):
                for c in range(max(z - search, 0), min(z + search + 1, nz)):
                    if labels[a, b, c] > 0:
                        vals[m] = labels[a, b, c]
                        m += 1
        best, best_n = 0, 0
        for p in range(m):
            cnt = 0
            for q in range(m):
                if vals[q] == vals[p]:
                    cnt += 1
            if cnt > best_n or (cnt == best_n and vals[p] < best):
                best, best_n = vals[p], cnt
        out[i] = best


@numba.njit(cache=True)
def label_stats(labels, weights, clear, n):  # pragma: no cover - compiled
    """Per label 1..n of the (nx, ny, nz) `labels`: weighted count (n+1,), weighted index sums
    (n+1, 3), bounding box lo/hi (n+1, 3) int64 (hi exclusive) and the index of its largest `clear`
    value (n+1, 3) int64. One pass; labels above n are ignored."""
    cnt = np.zeros(n + 1)
    sums = np.zeros((n + 1, 3))
    lo = np.full((n + 1, 3), 1 << 40, np.int64)
    hi = np.zeros((n + 1, 3), np.int64)
    best = np.full(n + 1, -1.0)
    arg = np.zeros((n + 1, 3), np.int64)
    nx, ny, nz = labels.shape
    for i in range(nx):
        for j in range(ny):
            for k in range(nz):
                v = labels[i, j, k]
                if v <= 0 or v > n:
                    continue
                w = weights[i, j, k]
                cnt[v] += w
                sums[v, 0] += w * i
                sums[v, 1] += w * j
                sums[v, 2] += w * k
                lo[v, 0] = min(lo[v, 0], i)
                lo[v, 1] = min(lo[v, 1], j)
                lo[v, 2] = min(lo[v, 2], k)
                hi[v, 0] = max(hi[v, 0], i + 1)
                hi[v, 1] = max(hi[v, 1], j + 1)
                hi[v, 2] = max(hi[v, 2], k + 1)
                if clear[i, j, k] > best[v]:
                    best[v] = clear[i, j, k]
                    arg[v, 0], arg[v, 1], arg[v, 2] = i, j, k
    return cnt, sums, lo, hi, arg
