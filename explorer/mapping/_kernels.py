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

from explorer.mapping.states import FREE, OCCUPIED, UNKNOWN

BLOCK_SHIFT = 3
BLOCK = 1 << BLOCK_SHIFT
BLOCK_MASK = BLOCK - 1
BLOCK3 = BLOCK * BLOCK * BLOCK

# stats slots filled by insert_scan_kernel
ST_CHANGED, ST_NEW_FREE, ST_NEW_OCC, ST_D_FREE, ST_D_OCC, ST_LO, ST_HI = 0, 1, 2, 3, 4, 5, 8
N_STATS = 11
_BIG = 1e30  # tDelta / tMax of an axis the ray does not move along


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
    targets = np.empty((n, 3), np.int32)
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
    for r in range(nt):
        # Amanatides-Woo walk from the sensor to the centre of the target voxel, excluding the target
        ex, ey, ez = targets[r, 0], targets[r, 1], targets[r, 2]
        ix, iy, iz = int(np.floor(ox)), int(np.floor(oy)), int(np.floor(oz))
        sx, sy, sz, nx, ny, nz, tdx, tdy, tdz, tmx, tmy, tmz = _aw_start(ox, oy, oz, ix, iy, iz, ex, ey, ez)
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
            ix, iy, iz, nx, ny, nz, tmx, tmy, tmz = _aw_step(
                ix, iy, iz, nx, ny, nz, tmx, tmy, tmz, sx, sy, sz, tdx, tdy, tdz
            )
    return nt


# ------------------------------------------------------------------ windowed scan insertion
# The fast path of insertion. A scan touches only the voxel box of its sensor and endpoints (the
# window); a dense uint8 scratch array over that box (sides padded to powers of two, so a cell's
# index is (x << s1) | (y << s2) | z and decodes with shifts) holds what this scan did to each voxel.
# Rays are walked in the window only (no block lookups, no stamps), each voxel they cross is recorded
# once in a cell list, and the map is updated afterwards from the lists, once per voxel. The scratch
# cells are reset from the same lists, so the window costs nothing per scan beyond what was touched.
# cells below W_FREE may still be cleared by a ray crossing them
W_EMPTY, W_QUEUED, W_FREE, W_HIT = 0, 1, 2, 3
# slots of scan_window_kernel's meta
META_LO, META_SIZE, META_SHIFTS, META_BLOCKS, META_SENSOR_INSIDE, META_TOO_BIG = 0, 3, 6, 9, 10, 11


@njit(cache=True)
def _pow2_shift(n):
    s = 0
    while (1 << s) < n:
        s += 1
    return s


@njit(cache=True, inline="always")
def _voxel_of(v, res, inv_res):
    """floor(v / res) as an int (v: metres from the grid origin), by a multiplication; within 1e-7 of a
    voxel boundary the division decides, so the result always equals `VoxelMap.world_to_index`."""
    q = v * inv_res
    k = np.floor(q)
    frac = q - k
    if frac < 1e-7 or frac > 1.0 - 1e-7:
        k = np.floor(v / res)
    return int(k)


@njit(cache=True)
def scan_window_kernel(sensor, endpoints, grid_origin, res, shape, max_shift):
    """The window of a scan: meta (12,) int64. [0:3] window lo, [3:6] window size (the voxel box of
    sensor and endpoints clipped to the grid; size 0 when empty), [6:9] the per-axis power-of-two
    shifts, [9] blocks the window spans (an upper bound on the blocks the scan allocates), [10] 1 when
    the sensor voxel is inside the grid, [11] 1 when the padded window would exceed 2**max_shift cells.
    The box comes from the float extremes (discretisation is monotonic), so no index is stored here."""
    meta = np.zeros(12, np.int64)
    pmin = np.empty(3, np.float64)
    pmax = np.empty(3, np.float64)
    for j in range(3):
        pmin[j] = sensor[j]
        pmax[j] = sensor[j]
    for i in range(endpoints.shape[0]):
        for j in range(3):
            v = np.float64(endpoints[i, j])
            pmin[j] = min(pmin[j], v)
            pmax[j] = max(pmax[j], v)
    lo = np.empty(3, np.int64)
    hi = np.empty(3, np.int64)
    inside = 1
    for j in range(3):
        c = int(np.floor((sensor[j] - grid_origin[j]) / res))
        inside &= 1 if 0 <= c < shape[j] else 0
        lo[j] = max(int(np.floor((pmin[j] - grid_origin[j]) / res)), 0)
        hi[j] = min(int(np.floor((pmax[j] - grid_origin[j]) / res)), shape[j] - 1)
    meta[META_SENSOR_INSIDE] = inside
    if hi[0] < lo[0] or hi[1] < lo[1] or hi[2] < lo[2]:
        return meta
    nblk = 1
    total_shift = 0
    for j in range(3):
        meta[META_LO + j] = lo[j]
        meta[META_SIZE + j] = hi[j] - lo[j] + 1
        meta[META_SHIFTS + j] = _pow2_shift(meta[META_SIZE + j])
        total_shift += meta[META_SHIFTS + j]
        nblk *= (hi[j] >> BLOCK_SHIFT) - (lo[j] >> BLOCK_SHIFT) + 1
    meta[META_BLOCKS] = nblk
    meta[META_TOO_BIG] = 1 if total_shift > max_shift else 0
    return meta


@njit(cache=True)
def _mark_endpoints(endpoints, hit, grid_origin, res, shape, wlo, s1, s2, win, hits, queued, targets):
    """Pass 1 in the window: each occupied end voxel marked W_HIT once (cell into `hits`); each other
    end voxel not yet marked becomes W_QUEUED (cell into `queued`: a max-range end clears nothing of
    its own voxel unless another ray crosses it). Every endpoint that marked something, and every
    endpoint outside the grid, becomes a ray target (its voxel index into `targets` (n, 3)).
    Returns (nh, nq, nt)."""
    nh = nq = nt = 0
    g0, g1, g2 = grid_origin[0], grid_origin[1], grid_origin[2]
    inv = 1.0 / res
    for i in range(endpoints.shape[0]):
        ix = _voxel_of(endpoints[i, 0] - g0, res, inv)
        iy = _voxel_of(endpoints[i, 1] - g1, res, inv)
        iz = _voxel_of(endpoints[i, 2] - g2, res, inv)
        if 0 <= ix < shape[0] and 0 <= iy < shape[1] and 0 <= iz < shape[2]:
            f = ((ix - wlo[0]) << s1) | ((iy - wlo[1]) << s2) | (iz - wlo[2])
            w = win[f]
            if hit[i]:
                if w == W_HIT:
                    continue
                win[f] = W_HIT
                hits[nh] = f
                nh += 1
            else:
                if w != W_EMPTY:
                    continue
                win[f] = W_QUEUED
                queued[nq] = f
                nq += 1
        targets[nt, 0] = ix
        targets[nt, 1] = iy
        targets[nt, 2] = iz
        nt += 1
    return nh, nq, nt


@njit(cache=True, inline="always")
def _walk_inside(o, ex, ey, ez, c0, f0, s1, s2, win, cells, nl):
    """Amanatides-Woo walk from the sensor `o` (voxel units) to the centre of target voxel (ex, ey, ez),
    which lies inside the grid, excluding the target: every crossed voxel not yet W_FREE/W_HIT becomes
    W_FREE and its cell is appended to `cells`. c0: the sensor voxel, f0: its cell. The same voxel
    sequence as the checked walk without its step counts: t runs 0..1 from the sensor to the target
    centre, an axis with no steps left has its next boundary at t >= 1 + 0.5 / |d| while one with
    steps left has it at t <= 1 - 0.5 / |d| (margins far above the rounding of the tMax sums; axes
    without steps start at _BIG), so the count tests never decide and are left out. Returns nl."""
    sx, sy, sz, nx, ny, nz, tdx, tdy, tdz, tmx, tmy, tmz = _aw_start(o[0], o[1], o[2], c0[0], c0[1], c0[2],
                                                                      ex, ey, ez)
    tmx = tmx if nx > 0 else _BIG
    tmy = tmy if ny > 0 else _BIG
    tmz = tmz if nz > 0 else _BIG
    dfx, dfy = sx << s1, sy << s2
    f = f0
    for _ in range(nx + ny + nz):
        w = win[f]
        if w < W_FREE:
            win[f] = W_FREE
            cells[nl] = f
            nl += 1
        if tmx <= tmy and tmx <= tmz:
            f += dfx
            tmx += tdx
        elif tmy <= tmz:
            f += dfy
            tmy += tdy
        else:
            f += sz
            tmz += tdz
    return nl


@njit(cache=True)
def _walk_checked(o, ex, ey, ez, wlo, wsize, s1, s2, win, cells, nl):
    """As `_walk_inside` for a target outside the grid: stops where the ray leaves the window (which
    is clipped to the grid, and holds every voxel of the ray's box inside the grid)."""
    ix, iy, iz = int(np.floor(o[0])), int(np.floor(o[1])), int(np.floor(o[2]))
    sx, sy, sz, nx, ny, nz, tdx, tdy, tdz, tmx, tmy, tmz = _aw_start(o[0], o[1], o[2], ix, iy, iz, ex, ey, ez)
    for _ in range(nx + ny + nz):
        lx, ly, lz = ix - wlo[0], iy - wlo[1], iz - wlo[2]
        if lx < 0 or ly < 0 or lz < 0 or lx >= wsize[0] or ly >= wsize[1] or lz >= wsize[2]:
            break
        f = (lx << s1) | (ly << s2) | lz
        w = win[f]
        if w < W_FREE:
            win[f] = W_FREE
            cells[nl] = f
            nl += 1
        ix, iy, iz, nx, ny, nz, tmx, tmy, tmz = _aw_step(ix, iy, iz, nx, ny, nz, tmx, tmy, tmz, sx, sy, sz, tdx,
                                                         tdy, tdz)
    return nl


@njit(cache=True)
def _apply_cells(cells, n, wlo, shifts, delta, lmin, lmax, btab, block_coords, nalloc, logodds, state,
                 win, acc):
    """One clamped log-odds update of `delta` for each of the first n window cells, allocating blocks
    as needed (capacity ensured by the caller), and the cell reset to W_EMPTY. State changes are
    counted in locals and added to acc (N_STATS,) at the end (stores into acc per voxel, as
    `_update_voxel` does, cost several times the update; so would a non-inlined `_allocate` call)."""
    s2 = shifts[2]
    s1 = shifts[1] + s2
    m1 = (1 << shifts[1]) - 1
    m2 = (1 << s2) - 1
    lo0, lo1, lo2 = acc[ST_LO], acc[ST_LO + 1], acc[ST_LO + 2]
    hi0, hi1, hi2 = acc[ST_HI], acc[ST_HI + 1], acc[ST_HI + 2]
    changed = new_free = new_occ = d_free = d_occ = 0
    pbx = pby = pbz = -1
    b = np.int32(-1)
    for k in range(n):
        f = cells[k]
        win[f] = W_EMPTY
        ix = wlo[0] + (f >> s1)
        iy = wlo[1] + ((f >> s2) & m1)
        iz = wlo[2] + (f & m2)
        bx, by, bz = ix >> BLOCK_SHIFT, iy >> BLOCK_SHIFT, iz >> BLOCK_SHIFT
        if bx != pbx or by != pby or bz != pbz:  # consecutive cells mostly share a block
            b = btab[bx, by, bz]
            if b < 0:
                b = _allocate(ix, iy, iz, btab, block_coords, nalloc)
            pbx, pby, pbz = bx, by, bz
        loc = _local(ix, iy, iz)
        v = min(max(np.float64(logodds[b, loc]) + delta, lmin), lmax)  # float64, as _update_voxel
        logodds[b, loc] = v
        new = OCCUPIED if v >= 0.0 else FREE
        old = state[b, loc]
        if new != old:
            state[b, loc] = new
            changed += 1
            if new == FREE:
                new_free += 1
                d_free += 1
                d_occ -= 1 if old == OCCUPIED else 0
            else:
                new_occ += 1
                d_occ += 1
                d_free -= 1 if old == FREE else 0
            lo0, lo1, lo2 = min(lo0, ix), min(lo1, iy), min(lo2, iz)
            hi0, hi1, hi2 = max(hi0, ix), max(hi1, iy), max(hi2, iz)
    acc[ST_CHANGED] += changed
    acc[ST_NEW_FREE] += new_free
    acc[ST_NEW_OCC] += new_occ
    acc[ST_D_FREE] += d_free
    acc[ST_D_OCC] += d_occ
    acc[ST_LO], acc[ST_LO + 1], acc[ST_LO + 2] = lo0, lo1, lo2
    acc[ST_HI], acc[ST_HI + 1], acc[ST_HI + 2] = hi0, hi1, hi2


@njit(cache=True)
def insert_window_kernel(sensor, endpoints, hit, meta, grid_origin, res, shape, btab, block_coords, nalloc,
                         logodds, state, win, cells, hits, queued, targets, l_hit, l_miss, lmin, lmax, stats):
    """Fuse one scan through its window (see the section comment), with the semantics of
    `insert_scan_kernel`: each voxel updated at most once, occupied winning over free, rays from the
    sensor voxel to the centre of each distinct end voxel, the end voxel excluded, cut at the grid.
    sensor (3,) f64 and endpoints (n, 3) f32 world metres; meta from `scan_window_kernel`; win (>= window
    cells) uint8 all W_EMPTY, left so; cells int32 of the same length, hits and queued (>= n,) int32,
    targets (>= n, 3) int32: scratch kept by the map between scans (no page faults of fresh buffers per
    scan). l_*: float64 log-odds.
    Returns the number of rays traversed."""
    wlo = meta[META_LO : META_LO + 3]
    wsize = meta[META_SIZE : META_SIZE + 3]
    shifts = meta[META_SHIFTS : META_SHIFTS + 3]
    if wsize[0] == 0:
        return 0
    s2 = shifts[2]
    s1 = shifts[1] + s2
    nh, nq, nt = _mark_endpoints(endpoints, hit, grid_origin, res, shape, wlo, s1, s2, win, hits, queued,
                                 targets)
    nl = 0
    if meta[META_SENSOR_INSIDE] == 1:
        o = np.empty(3, np.float64)
        c0 = np.empty(3, np.int64)
        for j in range(3):
            o[j] = (sensor[j] - grid_origin[j]) / res
            c0[j] = int(np.floor(o[j]))
        f0 = ((c0[0] - wlo[0]) << s1) | ((c0[1] - wlo[1]) << s2) | (c0[2] - wlo[2])
        for r in range(nt):
            ex, ey, ez = targets[r, 0], targets[r, 1], targets[r, 2]
            if 0 <= ex < shape[0] and 0 <= ey < shape[1] and 0 <= ez < shape[2]:
                nl = _walk_inside(o, ex, ey, ez, c0, f0, s1, s2, win, cells, nl)
            else:
                nl = _walk_checked(o, ex, ey, ez, wlo, wsize, s1, s2, win, cells, nl)
    _apply_cells(hits, nh, wlo, shifts, l_hit, lmin, lmax, btab, block_coords, nalloc, logodds, state,
                 win, stats)
    _apply_cells(cells, nl, wlo, shifts, l_miss, lmin, lmax, btab, block_coords, nalloc, logodds, state,
                 win, stats)
    for k in range(nq):
        win[queued[k]] = W_EMPTY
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
    """Squared 1D distance along z to the nearest obstacle (two sweeps), saturating at `big`; lines
    without a free voxel are zero-filled without the sweeps."""
    nx, ny, nz = free.shape
    for i in range(nx):
        for j in range(ny):
            any_free = False
            for k in range(nz):
                if free[i, j, k]:
                    any_free = True
                    break
            if not any_free:
                for k in range(nz):
                    out[i, j, k] = 0.0
                continue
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
def _edt_line(line, n, f, g, v, z):
    """Lower envelope of parabolas along one line (a 1D view of `out`), in place, run by run: a zero is
    an obstacle voxel, and no parabola beyond an obstacle can beat the obstacle's own ((q-p)^2 + f[p] >=
    (q-r)^2 for an obstacle r between q and p), so each run of non-zero values is solved with only its
    bounding zeros. The result equals the whole-line transform exactly; the cost follows the free
    voxels, not the window."""
    q = 0
    while q < n:
        if line[q] == 0.0:
            q += 1
            continue
        s = q
        while q < n and line[q] != 0.0:
            q += 1
        a0 = s - 1 if s > 0 else s
        b0 = q + 1 if q < n else q
        m = b0 - a0
        for t in range(m):
            f[t] = line[a0 + t]
        _envelope_1d(f, m, g, v, z)
        for t in range(s - a0, q - a0):
            line[a0 + t] = g[t]


@njit(cache=True)
def _free_extents(free):
    """Per line along y ((nx, nz)) and along x ((ny, nz)): the first and last free index (lo > hi when
    the line has none), in one contiguous pass, so the strided passes touch only lines and spans that
    hold free voxels."""
    nx, ny, nz = free.shape
    ylo = np.full((nx, nz), ny, np.int64)
    yhi = np.full((nx, nz), -1, np.int64)
    xlo = np.full((ny, nz), nx, np.int64)
    xhi = np.full((ny, nz), -1, np.int64)
    for i in range(nx):
        for j in range(ny):
            for k in range(nz):
                if free[i, j, k]:
                    if j < ylo[i, k]:
                        ylo[i, k] = j
                    if j > yhi[i, k]:
                        yhi[i, k] = j
                    if i < xlo[j, k]:
                        xlo[j, k] = i
                    if i > xhi[j, k]:
                        xhi[j, k] = i
    return ylo, yhi, xlo, xhi


@njit(cache=True)
def _edt_pass(out, axis, lo, hi, f, g, v, z):
    """Lower envelope of parabolas along axis 0 or 1 of `out`, in place, over the runs of free voxels;
    lo/hi: the free span of each line (outside it everything is an obstacle and stays 0)."""
    nx, ny, nz = out.shape
    n_line = nx if axis == 0 else ny
    n_a = ny if axis == 0 else nx
    for a in range(n_a):
        for k in range(nz):
            if hi[a, k] < lo[a, k]:
                continue
            s = max(lo[a, k] - 1, 0)
            e = min(hi[a, k] + 2, n_line)
            if axis == 1:
                _edt_line(out[a, s:e, k], e - s, f, g, v, z)
            else:
                _edt_line(out[s:e, a, k], e - s, f, g, v, z)


@njit(cache=True)
def squared_edt_kernel(free, big):
    """Exact squared Euclidean distance (voxel units) from each True voxel of the 3D bool array `free`
    to the nearest False voxel (Felzenszwalb-Huttenlocher, separable). Values at or above `big` (pass
    more than the squared cap) mean "no obstacle that close"; below it they are exact."""
    nx, ny, nz = free.shape
    out = np.empty((nx, ny, nz), np.float64)
    m = max(nx, ny, nz) + 2
    f = np.empty(m, np.float64)
    g = np.empty(m, np.float64)
    v = np.empty(m, np.int64)
    z = np.empty(m + 1, np.float64)
    ylo, yhi, xlo, xhi = _free_extents(free)
    _edt_pass_z(free, big, out)
    _edt_pass(out, 1, ylo, yhi, f, g, v, z)
    _edt_pass(out, 0, xlo, xhi, f, g, v, z)
    return out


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


@njit(cache=True)
def describe_cluster_kernel(voxels, shape, btab, state):
    """The shape of a frontier cluster in one pass. voxels (k, 3) int64 indices. Returns (13,) float64:
    [0:3] mean of the offsets to unknown 6-neighbours inside the grid (towards the unknown), [3:6] mean
    voxel index, [6:9] eigenvalues (ascending) of the covariance projected on the plane perpendicular
    to the direction, [9:12] the direction (unit; the covariance's least axis when the offsets cancel),
    [12] 1 when the direction came from the offsets."""
    k = voxels.shape[0]
    out = np.zeros(13, np.float64)
    push = np.zeros(3, np.int64)
    mean = np.zeros(3, np.float64)
    for i in range(k):
        x, y, z = voxels[i, 0], voxels[i, 1], voxels[i, 2]
        mean[0] += x
        mean[1] += y
        mean[2] += z
        for d in range(6):
            ax = d >> 1
            sgn = 1 if (d & 1) == 0 else -1
            n0 = x + sgn if ax == 0 else x
            n1 = y + sgn if ax == 1 else y
            n2 = z + sgn if ax == 2 else z
            if n0 < 0 or n1 < 0 or n2 < 0 or n0 >= shape[0] or n1 >= shape[1] or n2 >= shape[2]:
                continue
            b = btab[n0 >> BLOCK_SHIFT, n1 >> BLOCK_SHIFT, n2 >> BLOCK_SHIFT]
            s = UNKNOWN if b < 0 else state[b, _local(n0, n1, n2)]
            if s == UNKNOWN:
                push[ax] += sgn
    for j in range(3):
        mean[j] /= k
    cov = np.zeros((3, 3), np.float64)
    for i in range(k):
        c0, c1, c2 = voxels[i, 0] - mean[0], voxels[i, 1] - mean[1], voxels[i, 2] - mean[2]
        cov[0, 0] += c0 * c0
        cov[0, 1] += c0 * c1
        cov[0, 2] += c0 * c2
        cov[1, 1] += c1 * c1
        cov[1, 2] += c1 * c2
        cov[2, 2] += c2 * c2
    cov[1, 0], cov[2, 0], cov[2, 1] = cov[0, 1], cov[0, 2], cov[1, 2]
    cov /= k
    p = push.astype(np.float64) / k
    norm = np.sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2])
    if norm > 1e-9:
        direction = p / norm
        out[12] = 1.0
    else:
        _, vecs = np.linalg.eigh(cov)
        direction = vecs[:, 0].copy()
    proj = np.eye(3) - np.outer(direction, direction)
    evals = np.linalg.eigvalsh(proj @ cov @ proj)
    out[0:3] = p
    out[3:6] = mean
    out[6:9] = evals
    out[9:12] = direction
    return out


@njit(cache=True)
def split_side_kernel(voxels):
    """For halving a cluster along its main PCA axis: (k,) bool, the voxels on the positive side of the
    plane through the mean perpendicular to the covariance's largest axis."""
    k = voxels.shape[0]
    mean = np.zeros(3, np.float64)
    for i in range(k):
        for j in range(3):
            mean[j] += voxels[i, j]
    mean /= k
    cov = np.zeros((3, 3), np.float64)
    for i in range(k):
        for a in range(3):
            ca = voxels[i, a] - mean[a]
            for b in range(3):
                cov[a, b] += ca * (voxels[i, b] - mean[b])
    _, vecs = np.linalg.eigh(cov)
    side = np.empty(k, np.bool_)
    for i in range(k):
        t = 0.0
        for j in range(3):
            t += (voxels[i, j] - mean[j]) * vecs[j, 2]
        side[i] = t >= 0.0
    return side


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
