"""The compiled half of the clearance (clearance.py; numba, cached on disk): reading the free voxels of
a window out of the blocks for the distance transform (edt.py), writing the capped result back into
the clearance pool, and answering "clearance above a threshold" from the states alone while
clearance blocks are stale. Storage layout: blocks.py.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from explorer.mapping.blocks import BLOCK_MASK, BLOCK_SHIFT, _local
from explorer.mapping.states import FREE


@njit(cache=True)
def free_window_kernel(wlo, whi, shape, btab, state, out):
    """out (whi - wlo + 1) bool, pre-filled False: True where the voxel of the window is FREE. The
    window may stick out of the grid (outside stays False); the loop runs over allocated blocks only.
    Returns (6,) int64: the inclusive window-index box of the free voxels (lo > hi when there is none)."""
    box = np.empty(6, np.int64)
    box[:3] = out.shape
    box[3:] = -1
    lo0, lo1, lo2 = max(wlo[0], 0), max(wlo[1], 0), max(wlo[2], 0)
    hi0, hi1, hi2 = min(whi[0], shape[0] - 1), min(whi[1], shape[1] - 1), min(whi[2], shape[2] - 1)
    if hi0 < lo0 or hi1 < lo1 or hi2 < lo2:
        return box
    for bx in range(lo0 >> BLOCK_SHIFT, (hi0 >> BLOCK_SHIFT) + 1):
        x0, x1 = max(lo0, bx << BLOCK_SHIFT), min(hi0, (bx << BLOCK_SHIFT) + BLOCK_MASK)
        for by in range(lo1 >> BLOCK_SHIFT, (hi1 >> BLOCK_SHIFT) + 1):
            y0, y1 = max(lo1, by << BLOCK_SHIFT), min(hi1, (by << BLOCK_SHIFT) + BLOCK_MASK)
            for bz in range(lo2 >> BLOCK_SHIFT, (hi2 >> BLOCK_SHIFT) + 1):
                b = btab[bx, by, bz]
                if b < 0:
                    continue
                z0, z1 = max(lo2, bz << BLOCK_SHIFT), min(hi2, (bz << BLOCK_SHIFT) + BLOCK_MASK)
                for ix in range(x0, x1 + 1):
                    for iy in range(y0, y1 + 1):
                        for iz in range(z0, z1 + 1):
                            if state[b, _local(ix, iy, iz)] == FREE:
                                jx, jy, jz = ix - wlo[0], iy - wlo[1], iz - wlo[2]
                                out[jx, jy, jz] = True
                                box[0] = min(box[0], jx)
                                box[1] = min(box[1], jy)
                                box[2] = min(box[2], jz)
                                box[3] = max(box[3], jx)
                                box[4] = max(box[4], jy)
                                box[5] = max(box[5], jz)
    return box


@njit(cache=True)
def store_clearance_kernel(sq, org, lo, hi, btab, pool, res, cap, step):
    """Write capped clearance into the box [lo, hi] of the uint8 clearance pool from a squared EDT `sq`
    whose voxel [0, 0, 0] is grid voxel `org` (outside `sq`: not free, 0):
    rint(min(sqrt(sq) * res, cap) / step), in float32 like `ClearanceField.compute` followed by the
    quantisation."""
    step32 = np.float32(step)
    n0, n1, n2 = sq.shape
    for ix in range(lo[0], hi[0] + 1):
        bx = ix >> BLOCK_SHIFT
        jx = ix - org[0]
        for iy in range(lo[1], hi[1] + 1):
            by = iy >> BLOCK_SHIFT
            jy = iy - org[1]
            for iz in range(lo[2], hi[2] + 1):
                b = btab[bx, by, iz >> BLOCK_SHIFT]
                if b < 0:
                    continue
                jz = iz - org[2]
                q = np.uint8(0)
                if 0 <= jx < n0 and 0 <= jy < n1 and 0 <= jz < n2:
                    d = sq[jx, jy, jz]
                    if d > 0.0:
                        v = np.float32(min(np.sqrt(d) * res, cap))
                        q = np.uint8(np.rint(v / step32))
                pool[b, _local(ix, iy, iz)] = q


@njit(cache=True)
def clear_of_within_kernel(points, grid_origin, res, shape, btab, state, max_sq):
    """(n,) bool for (n, 3) world points (metres): the point's voxel is inside the grid and no voxel
    that is not FREE (occupied, unknown, outside the grid) lies within squared voxel distance `max_sq`
    of it (its own voxel included, at distance 0). Read from the states directly: the answer to
    "clearance above a threshold" without the clearance store."""
    n = points.shape[0]
    out = np.zeros(n, np.bool_)
    r = int(np.sqrt(max_sq))
    while (r + 1) * (r + 1) <= max_sq:
        r += 1
    for i in range(n):
        cx = int(np.floor((points[i, 0] - grid_origin[0]) / res))
        cy = int(np.floor((points[i, 1] - grid_origin[1]) / res))
        cz = int(np.floor((points[i, 2] - grid_origin[2]) / res))
        if not (0 <= cx < shape[0] and 0 <= cy < shape[1] and 0 <= cz < shape[2]):
            continue
        ok = True
        for dx in range(-r, r + 1):
            if not ok:
                break
            ix = cx + dx
            for dy in range(-r, r + 1):
                if not ok:
                    break
                iy = cy + dy
                for dz in range(-r, r + 1):
                    if dx * dx + dy * dy + dz * dz > max_sq:
                        continue
                    iz = cz + dz
                    if ix < 0 or iy < 0 or iz < 0 or ix >= shape[0] or iy >= shape[1] or iz >= shape[2]:
                        ok = False
                        break
                    b = btab[ix >> BLOCK_SHIFT, iy >> BLOCK_SHIFT, iz >> BLOCK_SHIFT]
                    if b < 0 or state[b, _local(ix, iy, iz)] != FREE:
                        ok = False
                        break
        out[i] = ok
    return out
