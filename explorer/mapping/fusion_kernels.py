"""FusePC's compiled half: the kernels that fuse one scan into the voxel map's blocks (numba, cached on
disk), called by `VoxelMap.insert_rays`.

Two paths with the same result: `insert_window_kernel`, the fast path, walks the rays in a dense
per-scan window (see the section comment below); `insert_scan_kernel`, the fallback for a window too
large for the scratch, keeps per-voxel scan stamps in the blocks. Either way each voxel gets at most
one log-odds update per scan, occupied winning over free, as OctoMap's key sets do. Storage layout:
blocks.py; the ray walk: raywalk.py.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from explorer.mapping.blocks import BLOCK_SHIFT, _allocate, _local
from explorer.mapping.raywalk import _BIG, _aw_start, _aw_step
from explorer.mapping.states import FREE, OCCUPIED

# stats slots filled by both insertion kernels (insert_scan_kernel, insert_window_kernel)
ST_CHANGED, ST_NEW_FREE, ST_NEW_OCC, ST_D_FREE, ST_D_OCC, ST_LO, ST_HI = 0, 1, 2, 3, 4, 5, 8
N_STATS = 11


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
