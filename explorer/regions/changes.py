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

from explorer.mapping import UNKNOWN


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
