"""Block storage of the voxel map: the layout every pool array shares, and the compiled copies and
look-ups between the pools and dense arrays or points (numba, cached on disk).

The grid is cut into blocks of BLOCK^3 voxels; `btab` (nbx, nby, nbz) int32 maps a block coordinate to
a row of the pools or -1 (never touched, all unknown). Pool rows hold BLOCK^3 voxels in C order of the
local (x, y, z) index (`_local`): the map's `logodds` (cap, BLOCK3) float32 and `state` (cap, BLOCK3)
int8 (explorer/mapping/states.py), the stamp fallback's `stamp` (cap, BLOCK3) int32 (the last scan that
updated the voxel), the clearance's uint8 pool. Index coordinates are voxel units relative to the grid
origin: voxel i covers [i, i + 1).

The kernels of fusion_kernels.py, raywalk.py, clearance_kernels.py and frontier_kernels.py inline
`_local` / `_allocate` and freeze the constants below. Numba's on-disk cache checks only the file of
the kernel it caches: after changing this module, delete the `__pycache__/*.nbi` / `*.nbc` files of
explorer/mapping.
"""

from __future__ import annotations

import numpy as np
from numba import njit

BLOCK_SHIFT = 3
BLOCK = 1 << BLOCK_SHIFT
BLOCK_MASK = BLOCK - 1
BLOCK3 = BLOCK * BLOCK * BLOCK


@njit(cache=True, inline="always")
def _local(ix, iy, iz):
    return ((ix & BLOCK_MASK) << (2 * BLOCK_SHIFT)) | ((iy & BLOCK_MASK) << BLOCK_SHIFT) | (iz & BLOCK_MASK)


@njit(cache=True, inline="always")
def _allocate(ix, iy, iz, btab, block_coords, nalloc):
    """Give the voxel's block a pool row (capacity was ensured by the caller); the slow path. Inlined:
    as a call inside a hot loop it cost about 40 ns per iteration even when not taken."""
    bx, by, bz = ix >> BLOCK_SHIFT, iy >> BLOCK_SHIFT, iz >> BLOCK_SHIFT
    b = np.int32(nalloc[0])
    nalloc[0] += 1
    btab[bx, by, bz] = b
    block_coords[b, 0] = bx
    block_coords[b, 1] = by
    block_coords[b, 2] = bz
    return b


@njit(cache=True)
def gather_kernel(lo, hi, btab, pool, fill, out):
    """Copy the inclusive index box [lo, hi] of a pool array into the dense `out` (`fill` if unallocated)."""
    for ix in range(lo[0], hi[0] + 1):
        bx = ix >> BLOCK_SHIFT
        for iy in range(lo[1], hi[1] + 1):
            by = iy >> BLOCK_SHIFT
            for iz in range(lo[2], hi[2] + 1):
                b = btab[bx, by, iz >> BLOCK_SHIFT]
                if b < 0:
                    out[ix - lo[0], iy - lo[1], iz - lo[2]] = fill
                else:
                    out[ix - lo[0], iy - lo[1], iz - lo[2]] = pool[b, _local(ix, iy, iz)]


@njit(cache=True)
def scatter_kernel(lo, hi, btab, pool, values):
    """Write the dense `values` into the box [lo, hi] of a pool array, skipping unallocated blocks."""
    for ix in range(lo[0], hi[0] + 1):
        bx = ix >> BLOCK_SHIFT
        for iy in range(lo[1], hi[1] + 1):
            by = iy >> BLOCK_SHIFT
            for iz in range(lo[2], hi[2] + 1):
                b = btab[bx, by, iz >> BLOCK_SHIFT]
                if b >= 0:
                    pool[b, _local(ix, iy, iz)] = values[ix - lo[0], iy - lo[1], iz - lo[2]]


@njit(cache=True)
def lookup_kernel(idx, shape, btab, pool, fill, oob):
    """Pool values at (n, 3) int64 indices: `fill` in unallocated blocks, `oob` outside the grid."""
    n = idx.shape[0]
    out = np.empty(n, pool.dtype)
    for i in range(n):
        ix, iy, iz = idx[i, 0], idx[i, 1], idx[i, 2]
        if not (0 <= ix < shape[0] and 0 <= iy < shape[1] and 0 <= iz < shape[2]):
            out[i] = oob
            continue
        b = btab[ix >> BLOCK_SHIFT, iy >> BLOCK_SHIFT, iz >> BLOCK_SHIFT]
        out[i] = fill if b < 0 else pool[b, _local(ix, iy, iz)]
    return out


@njit(cache=True)
def lookup_points_kernel(points, grid_origin, res, shape, btab, pool, fill, oob):
    """Pool values at (n, 3) float64 world points (metres): `fill` in unallocated blocks, `oob` outside."""
    n = points.shape[0]
    out = np.empty(n, pool.dtype)
    for i in range(n):
        ix = int(np.floor((points[i, 0] - grid_origin[0]) / res))
        iy = int(np.floor((points[i, 1] - grid_origin[1]) / res))
        iz = int(np.floor((points[i, 2] - grid_origin[2]) / res))
        if not (0 <= ix < shape[0] and 0 <= iy < shape[1] and 0 <= iz < shape[2]):
            out[i] = oob
            continue
        b = btab[ix >> BLOCK_SHIFT, iy >> BLOCK_SHIFT, iz >> BLOCK_SHIFT]
        out[i] = fill if b < 0 else pool[b, _local(ix, iy, iz)]
    return out


@njit(cache=True, nogil=True)
def count_state_in_mask_kernel(state, block_coords, n_blocks, mask, value):
    """How many voxels of the first `n_blocks` allocated blocks are in `value` and True in `mask`
    (a dense (nx, ny, nz) bool grid over the map's own index space; voxels beyond it do not count)."""
    nx, ny, nz = mask.shape
    total = 0
    for r in range(n_blocks):
        bx = np.int64(block_coords[r, 0]) << BLOCK_SHIFT
        by = np.int64(block_coords[r, 1]) << BLOCK_SHIFT
        bz = np.int64(block_coords[r, 2]) << BLOCK_SHIFT
        for loc in range(BLOCK3):
            if state[r, loc] != value:
                continue
            i = bx + (loc >> (2 * BLOCK_SHIFT))
            j = by + ((loc >> BLOCK_SHIFT) & BLOCK_MASK)
            k = bz + (loc & BLOCK_MASK)
            if i < nx and j < ny and k < nz and mask[i, j, k]:
                total += 1
    return total
