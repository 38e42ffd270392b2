"""Compiled hot loops of the voxel map (numba, cached on disk).

Storage layout shared by every kernel (see `VoxelMap`): the grid is cut into blocks of BLOCK^3 voxels;
`btab` (nbx, nby, nbz) int32 maps a block coordinate to a row of the pool or -1 (never touched, all
unknown). Pool rows hold BLOCK^3 voxels in C order of the local (x, y, z) index:
`logodds` (cap, BLOCK3) float32, `state` (cap, BLOCK3) int8 (UNKNOWN/FREE/OCCUPIED), `stamp`
(cap, BLOCK3) int32 (the last scan that updated the voxel: one update per voxel per scan).
Index coordinates are voxel units relative to the grid origin: voxel i covers [i, i + 1).
"""

from __future__ import annotations

import numpy as np
from numba import njit

BLOCK_SHIFT = 3
BLOCK = 1 << BLOCK_SHIFT
BLOCK_MASK = BLOCK - 1
BLOCK3 = BLOCK * BLOCK * BLOCK
UNKNOWN, FREE, OCCUPIED = 0, 1, 2

# stats slots filled by insert_scan_kernel
ST_CHANGED, ST_NEW_FREE, ST_NEW_OCC, ST_D_FREE, ST_D_OCC, ST_LO, ST_HI = 0, 1, 2, 3, 4, 5, 8
N_STATS = 11


@njit(cache=True, inline="always")
def _local(ix, iy, iz):
    return ((ix & BLOCK_MASK) << (2 * BLOCK_SHIFT)) | ((iy & BLOCK_MASK) << BLOCK_SHIFT) | (iz & BLOCK_MASK)


@njit(cache=True)
def _allocate(ix, iy, iz, btab, block_coords, nalloc):
    """Give the voxel's block a pool row (capacity was ensured by the caller); the slow path."""
    bx, by, bz = ix >> BLOCK_SHIFT, iy >> BLOCK_SHIFT, iz >> BLOCK_SHIFT
    b = np.int32(nalloc[0])
    nalloc[0] += 1
    btab[bx, by, bz] = b
    block_coords[b, 0] = bx
    block_coords[b, 1] = by
    block_coords[b, 2] = bz
    return b


@njit(cache=True, inline="always")
def _update_voxel(b, loc, ix, iy, iz, delta, lmin, lmax, logodds, state, stats):
    """One log-odds update with clamping; records state changes in `stats`."""
    v = logodds[b, loc] + delta
    if v < lmin:
        v = lmin
    elif v > lmax:
        v = lmax
    logodds[b, loc] = v
    new = OCCUPIED if v >= 0.0 else FREE
    old = state[b, loc]
    if new != old:
        state[b, loc] = new
        stats[ST_CHANGED] += 1
        if new == FREE:
            stats[ST_NEW_FREE] += 1
            stats[ST_D_FREE] += 1
            if old == OCCUPIED:
                stats[ST_D_OCC] -= 1
        else:
            stats[ST_NEW_OCC] += 1
            stats[ST_D_OCC] += 1
            if old == FREE:
                stats[ST_D_FREE] -= 1
        if ix < stats[ST_LO]:
            stats[ST_LO] = ix
        if iy < stats[ST_LO + 1]:
            stats[ST_LO + 1] = iy
        if iz < stats[ST_LO + 2]:
            stats[ST_LO + 2] = iz
        if ix > stats[ST_HI]:
            stats[ST_HI] = ix
        if iy > stats[ST_HI + 1]:
            stats[ST_HI + 1] = iy
        if iz > stats[ST_HI + 2]:
            stats[ST_HI + 2] = iz


@njit(cache=True)
def insert_scan_kernel(sensor, endpoints, hit, grid_origin, res, shape, btab, block_coords, nalloc,
                       logodds, state, stamp, scan_stamp, l_hit, l_miss, lmin, lmax, stats):
    """Fuse one scan: each endpoint voxel is traversed once (down-sampling), each voxel updated once.

    Pass 1 marks the occupied endpoint voxels (hit update, stamped) and collects one ray target per
    distinct endpoint voxel (max-range endpoints are stamped scan_stamp + 1: queued, not updated).
    Pass 2 walks each target ray with a 3D DDA from the sensor voxel up to, excluding, the end voxel,
    applying a miss to every voxel not yet stamped this scan (occupied wins over free, as OctoMap's key
    sets do). Rays stop where they leave the grid. sensor (3,) f64 and endpoints (n, 3) f32 are world
    metres; returns the number of rays traversed.
    """
    n = endpoints.shape[0]
    targets = np.empty((n, 3), np.int64)
    nt = 0
    queued = scan_stamp + 1
    for i in range(n):
        ix = int(np.floor((endpoints[i, 0] - grid_origin[0]) / res))
        iy = int(np.floor((endpoints[i, 1] - grid_origin[1]) / res))
        iz = int(np.floor((endpoints[i, 2] - grid_origin[2]) / res))
        inside = 0 <= ix < shape[0] and 0 <= iy < shape[1] and 0 <= iz < shape[2]
        if inside:
            b = btab[ix >> BLOCK_SHIFT, iy >> BLOCK_SHIFT, iz >> BLOCK_SHIFT]
            if b < 0:
                b = _allocate(ix, iy, iz, btab, block_coords, nalloc)
            loc = _local(ix, iy, iz)
            s = stamp[b, loc]
            if hit[i]:
                if s == scan_stamp:
                    continue
                stamp[b, loc] = scan_stamp
                _update_voxel(b, loc, ix, iy, iz, l_hit, lmin, lmax, logodds, state, stats)
            else:
                if s in (scan_stamp, queued):
                    continue
                stamp[b, loc] = queued
        targets[nt, 0] = ix
        targets[nt, 1] = iy
        targets[nt, 2] = iz
        nt += 1
    ox = (sensor[0] - grid_origin[0]) / res
    oy = (sensor[1] - grid_origin[1]) / res
    oz = (sensor[2] - grid_origin[2]) / res
    gx, gy, gz = shape[0], shape[1], shape[2]
    inf = 1e30
    for r in range(nt):
        # Amanatides-Woo walk from the sensor to the centre of the target voxel, excluding the target
        ex, ey, ez = targets[r, 0], targets[r, 1], targets[r, 2]
        ix, iy, iz = int(np.floor(ox)), int(np.floor(oy)), int(np.floor(oz))
        dx, dy, dz = ex + 0.5 - ox, ey + 0.5 - oy, ez + 0.5 - oz
        sx = 1 if ex > ix else -1
        sy = 1 if ey > iy else -1
        sz = 1 if ez > iz else -1
        nx, ny, nz = abs(ex - ix), abs(ey - iy), abs(ez - iz)
        tdx = abs(1.0 / dx) if dx != 0.0 else inf
        tdy = abs(1.0 / dy) if dy != 0.0 else inf
        tdz = abs(1.0 / dz) if dz != 0.0 else inf
        tmx = ((ix + 1 - ox) if sx > 0 else (ox - ix)) * tdx
        tmy = ((iy + 1 - oy) if sy > 0 else (oy - iy)) * tdy
        tmz = ((iz + 1 - oz) if sz > 0 else (oz - iz)) * tdz
        for _ in range(nx + ny + nz):
            if ix < 0 or iy < 0 or iz < 0 or ix >= gx or iy >= gy or iz >= gz:
                break  # left the grid (convex): the rest of the ray is outside too
            b = btab[ix >> BLOCK_SHIFT, iy >> BLOCK_SHIFT, iz >> BLOCK_SHIFT]
            if b < 0:
                b = _allocate(ix, iy, iz, btab, block_coords, nalloc)
            loc = _local(ix, iy, iz)
            if stamp[b, loc] != scan_stamp:
                stamp[b, loc] = scan_stamp
                _update_voxel(b, loc, ix, iy, iz, l_miss, lmin, lmax, logodds, state, stats)
            # step along the axis whose boundary comes first, among axes with steps left
            if nx > 0 and (ny == 0 or tmx <= tmy) and (nz == 0 or tmx <= tmz):
                ix += sx
                tmx += tdx
                nx -= 1
            elif ny > 0 and (nz == 0 or tmy <= tmz):
                iy += sy
                tmy += tdy
                ny -= 1
            else:
                iz += sz
                tmz += tdz
                nz -= 1
    return nt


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
    inf = 1e30
    for r in range(n):
        dx, dy, dz = dirs[r, 0], dirs[r, 1], dirs[r, 2]
        ix, iy, iz = int(np.floor(ox)), int(np.floor(oy)), int(np.floor(oz))
        sx = 1 if dx > 0 else -1
        sy = 1 if dy > 0 else -1
        sz = 1 if dz > 0 else -1
        tdx = abs(1.0 / dx) if dx != 0.0 else inf
        tdy = abs(1.0 / dy) if dy != 0.0 else inf
        tdz = abs(1.0 / dz) if dz != 0.0 else inf
        tmx = ((ix + 1 - ox) if sx > 0 else (ox - ix)) * tdx
        tmy = ((iy + 1 - oy) if sy > 0 else (oy - iy)) * tdy
        tmz = ((iz + 1 - oz) if sz > 0 else (oz - iz)) * tdz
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


@njit(cache=True)
def nearest_state_distance(center, radius, shape, btab, state, target):
    """Distance in voxels from voxel `center` (3,) to the nearest voxel in state `target` within the cube
    of half-size `radius`; radius + 1 when there is none. Unallocated blocks hold no such voxel unless
    target is UNKNOWN."""
    best = (radius + 1.0) ** 2
    for ix in range(max(0, center[0] - radius), min(shape[0], center[0] + radius + 1)):
        for iy in range(max(0, center[1] - radius), min(shape[1], center[1] + radius + 1)):
            for iz in range(max(0, center[2] - radius), min(shape[2], center[2] + radius + 1)):
                b = btab[ix >> BLOCK_SHIFT, iy >> BLOCK_SHIFT, iz >> BLOCK_SHIFT]
                s = UNKNOWN if b < 0 else state[b, _local(ix, iy, iz)]
                if s == target:
                    d = (ix - center[0]) ** 2 + (iy - center[1]) ** 2 + (iz - center[2]) ** 2
                    if d < best:
                        best = d
    return np.sqrt(best)


@njit(cache=True)
def bounds_kernel(points, origin):
    """(2, 3) float64: min and max over the (n, 3) points and the (3,) origin (one pass, no temporaries)."""
    out = np.empty((2, 3), np.float64)
    for j in range(3):
        out[0, j] = origin[j]
        out[1, j] = origin[j]
    for i in range(points.shape[0]):
        for j in range(3):
            v = points[i, j]
            if v < out[0, j]:
                out[0, j] = v
            elif v > out[1, j]:
                out[1, j] = v
    return out


@njit(cache=True)
def _envelope_1d(f, n, out, v, z):
    """Felzenszwalb-Huttenlocher 1D squared distance transform of f[:n] into out[:n] (unit spacing)."""
    k = 0
    v[0] = 0
    z[0] = -1e20
    z[1] = 1e20
    for q in range(1, n):
        s = ((f[q] + q * q) - (f[v[k]] + v[k] * v[k])) / (2.0 * q - 2.0 * v[k])
        while s <= z[k]:
            k -= 1
            s = ((f[q] + q * q) - (f[v[k]] + v[k] * v[k])) / (2.0 * q - 2.0 * v[k])
        k += 1
        v[k] = q
        z[k] = s
        z[k + 1] = 1e20
    k = 0
    for q in range(n):
        while z[k + 1] < q:
            k += 1
        d = q - v[k]
        out[q] = d * d + f[v[k]]


@njit(cache=True)
def _edt_pass_z(free, big, out):
    """Squared 1D distance along z to the nearest obstacle (two sweeps), saturating at `big`."""
    nx, ny, nz = free.shape
    for i in range(nx):
        for j in range(ny):
            d = big
            for k in range(nz):
                d = min(d + 1.0, big) if free[i, j, k] else 0.0
                out[i, j, k] = d
            d = big
            for k in range(nz - 1, -1, -1):
                d = min(d + 1.0, big) if free[i, j, k] else 0.0
                e = min(d, out[i, j, k])
                out[i, j, k] = e * e if e < big else big


@njit(cache=True)
def _edt_pass(out, axis, f, g, v, z):
    """Lower envelope of parabolas along axis 0 or 1 of `out`, in place; lines without free voxels
    (all zero) are skipped."""
    nx, ny, nz = out.shape
    n_line = nx if axis == 0 else ny
    n_a = ny if axis == 0 else nx
    for a in range(n_a):
        for k in range(nz):
            any_free = False
            for q in range(n_line):
                f[q] = out[q, a, k] if axis == 0 else out[a, q, k]
                any_free = any_free or f[q] > 0.0
            if not any_free:
                continue
            _envelope_1d(f, n_line, g, v, z)
            for q in range(n_line):
                if axis == 0:
                    out[q, a, k] = g[q]
                else:
                    out[a, q, k] = g[q]


@njit(cache=True)
def squared_edt_kernel(free, big):
    """Exact squared Euclidean distance (voxel units) from each True voxel of the 3D bool array `free`
    to the nearest False voxel (Felzenszwalb-Huttenlocher, separable). Values at or above `big` (pass
    more than the squared cap) mean "no obstacle that close"; below it they are exact."""
    nx, ny, nz = free.shape
    out = np.empty((nx, ny, nz), np.float64)
    m = max(nx, ny, nz)
    f = np.empty(m, np.float64)
    g = np.empty(m, np.float64)
    v = np.empty(m, np.int64)
    z = np.empty(m + 1, np.float64)
    _edt_pass_z(free, big, out)
    _edt_pass(out, 1, f, g, v, z)
    _edt_pass(out, 0, f, g, v, z)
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
