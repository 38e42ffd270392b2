"""Amanatides-Woo voxel traversal (numba, cached on disk): the stepping primitives that scan insertion
(fusion_kernels.py) walks its rays with, and the map's own ray cast (`VoxelMap.raycast`).

Coordinates are voxel units relative to the grid origin (see blocks.py); t runs along the ray.
fusion_kernels.py inlines the primitives: as with blocks.py, numba's on-disk cache of those kernels
does not see a change made here (delete the `__pycache__/*.nbi` / `*.nbc` files of explorer/mapping).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from explorer.mapping.blocks import BLOCK_SHIFT, _local
from explorer.mapping.states import FREE, OCCUPIED, UNKNOWN

_BIG = 1e30  # tDelta / tMax of an axis the ray does not move along


@njit(cache=True, inline="always")
def _aw_start(ox, oy, oz, ix, iy, iz, ex, ey, ez):
    """Amanatides-Woo set-up of a walk from o (voxel units, in voxel ix, iy, iz) to the centre of voxel
    e: (steps sx, sy, sz, step counts nx, ny, nz, tDelta x3, tMax x3), t running 0..1 to the centre."""
    sx = 1 if ex > ix else -1
    sy = 1 if ey > iy else -1
    sz = 1 if ez > iz else -1
    nx, ny, nz = abs(ex - ix), abs(ey - iy), abs(ez - iz)
    tdx, tdy, tdz, tmx, tmy, tmz = _aw_times(ox, oy, oz, ix, iy, iz, ex + 0.5 - ox, ey + 0.5 - oy, ez + 0.5 - oz,
                                             sx, sy, sz)
    return sx, sy, sz, nx, ny, nz, tdx, tdy, tdz, tmx, tmy, tmz


@njit(cache=True, inline="always")
def _aw_times(ox, oy, oz, ix, iy, iz, dx, dy, dz, sx, sy, sz):
    """tDelta and the first tMax on each axis of a ray from o (in voxel ix, iy, iz) along d, stepping s."""
    tdx = abs(1.0 / dx) if dx != 0.0 else _BIG
    tdy = abs(1.0 / dy) if dy != 0.0 else _BIG
    tdz = abs(1.0 / dz) if dz != 0.0 else _BIG
    tmx = ((ix + 1 - ox) if sx > 0 else (ox - ix)) * tdx
    tmy = ((iy + 1 - oy) if sy > 0 else (oy - iy)) * tdy
    tmz = ((iz + 1 - oz) if sz > 0 else (oz - iz)) * tdz
    return tdx, tdy, tdz, tmx, tmy, tmz


@njit(cache=True, inline="always")
def _aw_step(ix, iy, iz, nx, ny, nz, tmx, tmy, tmz, sx, sy, sz, tdx, tdy, tdz):
    """One Amanatides-Woo step along the axis whose boundary comes first, among axes with steps left."""
    if nx > 0 and (ny == 0 or tmx <= tmy) and (nz == 0 or tmx <= tmz):
        return ix + sx, iy, iz, nx - 1, ny, nz, tmx + tdx, tmy, tmz
    if ny > 0 and (nz == 0 or tmy <= tmz):
        return ix, iy + sy, iz, nx, ny - 1, nz, tmx, tmy + tdy, tmz
    return ix, iy, iz + sz, nx, ny, nz - 1, tmx, tmy, tmz + tdz


@njit(cache=True)
def raycast_kernel(origin, dirs, max_range, grid_origin, res, shape, btab, state):
    """Distance (metres) along each unit ray to the entry of the first non-free voxel, and its state.

    Out-of-grid counts as OCCUPIED; a ray free up to max_range returns (max_range, FREE).
    """
    n = dirs.shape[0]
    dist = np.full(n, max_range, np.float32)
    st = np.full(n, FREE, np.int8)
    ox = (origin[0] - grid_origin[0]) / res
    oy = (origin[1] - grid_origin[1]) / res
    oz = (origin[2] - grid_origin[2]) / res
    tmax_v = max_range / res
    for r in range(n):
        dx, dy, dz = dirs[r, 0], dirs[r, 1], dirs[r, 2]
        ix, iy, iz = int(np.floor(ox)), int(np.floor(oy)), int(np.floor(oz))
        sx = 1 if dx > 0 else -1
        sy = 1 if dy > 0 else -1
        sz = 1 if dz > 0 else -1
        tdx, tdy, tdz, tmx, tmy, tmz = _aw_times(ox, oy, oz, ix, iy, iz, dx, dy, dz, sx, sy, sz)
        t = 0.0
        while t <= tmax_v:
            s = OCCUPIED
            if 0 <= ix < shape[0] and 0 <= iy < shape[1] and 0 <= iz < shape[2]:
                b = btab[ix >> BLOCK_SHIFT, iy >> BLOCK_SHIFT, iz >> BLOCK_SHIFT]
                s = UNKNOWN if b < 0 else state[b, _local(ix, iy, iz)]
            if s != FREE:
                dist[r] = t * res
                st[r] = s
                break
            if tmx <= tmy and tmx <= tmz:
                t = tmx
                ix += sx
                tmx += tdx
            elif tmy <= tmz:
                t = tmy
                iy += sy
                tmy += tdy
            else:
                t = tmz
                iz += sz
                tmz += tdz
    return dist, st
