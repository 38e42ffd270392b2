"""The drone's 3D probabilistic occupancy map (the paper's OctoMap), stored in blocks allocated on demand.

Why blocks: a dense grid over a 1 km mine's bounding box would not fit in memory, while the explored
space (tunnels) is a small part of it. The grid is cut into 8^3-voxel blocks; a coarse int32 table
over the bounds maps a block to a row of a growable pool, or -1 (never observed: all unknown). Memory
is the table (4 bytes per 512 voxels) plus 6 bytes per voxel of the touched blocks (log-odds, state,
clearance; 10 once the stamp fallback has run), plus the per-scan scratch (about 5 bytes per voxel of
one scan's window, a few MB at the default sensor and resolution).

Voxel states: UNKNOWN (never observed), FREE, OCCUPIED (log-odds >= threshold). Log-odds updates and
clamping follow OctoMap (hit 0.7, miss 0.4, clamp 0.12-0.97, threshold 0.5); each voxel gets at most
one update per scan, occupied winning over free, as OctoMap's key sets do.

Insertion walks the rays in a dense per-scan scratch window over the scan's voxel box (see
`fusion_kernels.insert_window_kernel`: no block lookups per ray step) and updates the blocks once per
voxel afterwards; a window too large for the scratch falls back to per-voxel scan stamps, with the same
result. The block layout and its look-ups: blocks.py; the voxel states: states.py; the PLY format:
ply_io.py.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from explorer.common.scan import Scan
from explorer.log import get_logger
from explorer.mapping import fusion_kernels as fusion
from explorer.mapping import ply_io
from explorer.mapping.blocks import (
    BLOCK,
    BLOCK3,
    BLOCK_MASK,
    BLOCK_SHIFT,
    count_state_in_mask_kernel,
    gather_kernel,
    lookup_kernel,
    lookup_points_kernel,
)
from explorer.mapping.clearance import ClearanceField
from explorer.mapping.raywalk import raycast_kernel
from explorer.mapping.records import MapUpdate, OccupancyParams
from explorer.mapping.states import FREE, OCCUPIED, UNKNOWN

log = get_logger(__name__)

# largest scan window (cells, log2) for the windowed insertion: 2**22 cells = 4 MB of window and 16 MB of
# cell list; larger windows (fine resolutions, far endpoints) fall back to per-voxel stamps
WINDOW_MAX_SHIFT = 22


def logodds(p: float) -> float:
    return math.log(p / (1.0 - p))


class VoxelMap:
    """Occupancy grid over [bounds_min, bounds_max) at `params.resolution_m`.

    Index (i, j, k) covers origin + [i, i+1) * resolution on each axis; index 0 is valid, an index is
    inside when 0 <= idx < shape.
    """

    def __init__(self, bounds_min, bounds_max, params: OccupancyParams | None = None) -> None:
        self.params = params or OccupancyParams()
        self.resolution_m = float(self.params.resolution_m)
        self.origin = np.asarray(bounds_min, dtype=np.float64).reshape(3).copy()
        self.bounds_max = np.asarray(bounds_max, dtype=np.float64).reshape(3).copy()
        if np.any(self.bounds_max <= self.origin):
            raise ValueError(f"empty map bounds {self.origin} .. {self.bounds_max}")
        self.shape = np.ceil((self.bounds_max - self.origin) / self.resolution_m - 1e-9).astype(np.int64)
        nblocks = (self.shape + BLOCK - 1) // BLOCK
        self._btab = np.full(tuple(int(n) for n in nblocks), -1, dtype=np.int32)
        self._nalloc = np.zeros(1, dtype=np.int64)
        self._cap = 0
        self._logodds = np.zeros((0, BLOCK3), np.float32)
        self._state = np.zeros((0, BLOCK3), np.int8)
        self._stamp: np.ndarray | None = None  # per-voxel scan stamps, made only if the fallback runs
        self._block_coords = np.zeros((0, 3), np.int32)
        self._scan_stamp = 0
        self._window = np.zeros(0, np.uint8)  # per-scan scratch of the windowed insertion (all W_EMPTY)
        self._cells = np.zeros(1, np.int32)
        self._targets = np.zeros((0, 3), np.int32)  # per-scan scratch: ray targets, hit / queued cells
        self._hits = self._queued = np.zeros(0, np.int32)
        self._n_free = 0
        self._n_occ = 0
        self._known_lo = np.full(3, np.iinfo(np.int64).max, np.int64)
        self._known_hi = np.full(3, -1, np.int64)
        p = self.params
        self._l_hit, self._l_miss = logodds(p.prob_hit), logodds(p.prob_miss)
        self._l_min, self._l_max = logodds(p.clamp_min), logodds(p.clamp_max)
        self.clearance = ClearanceField(self)
        self._grow(64)

    # ----------------------------------------------------------------- storage
    @property
    def block_count(self) -> int:
        """Blocks allocated so far (each BLOCK^3 voxels): memory follows this, not the bounds."""
        return int(self._nalloc[0])

    @property
    def _row_nbytes(self) -> int:
        stamp = 0 if self._stamp is None else 4
        return BLOCK3 * (4 + 1 + stamp) + self.clearance.row_nbytes + 12

    @property
    def memory_bytes(self) -> int:
        """Bytes held by the block table, the pool (spare capacity included) and the insertion scratch."""
        scratch = self._window.nbytes + self._cells.nbytes + self._targets.nbytes + 2 * self._hits.nbytes
        return int(self._btab.nbytes + self._cap * self._row_nbytes + scratch)

    @property
    def used_memory_bytes(self) -> int:
        """Bytes of the block table and the pool rows in use (what the explored space costs)."""
        return int(self._btab.nbytes + self.block_count * self._row_nbytes)

    def _grow(self, need_rows: int) -> None:
        """Make room for `need_rows` more blocks (the pool doubles, existing rows are copied)."""
        want = int(self._nalloc[0]) + need_rows
        if want <= self._cap:
            return
        cap = max(want, 2 * self._cap, 64)

        def grown(a: np.ndarray) -> np.ndarray:
            out = np.zeros((cap,) + a.shape[1:], a.dtype)
            out[: a.shape[0]] = a
            return out

        self._logodds, self._state = grown(self._logodds), grown(self._state)
        self._block_coords = grown(self._block_coords)
        if self._stamp is not None:
            self._stamp = grown(self._stamp)
        self.clearance.grow(cap)
        self._cap = cap

    # ------------------------------------------------------------- transforms
    def world_to_index(self, points) -> tuple[np.ndarray, np.ndarray]:
        """points (n, 3) metres -> (idx (n, 3) int64, in_bounds (n,) bool)."""
        p = np.asarray(points, dtype=np.float64).reshape(-1, 3)
        idx = np.floor((p - self.origin) / self.resolution_m).astype(np.int64)
        inside = np.all((idx >= 0) & (idx < self.shape), axis=1)
        return idx, inside

    def index_to_world(self, idx) -> np.ndarray:
        """idx (n, 3) int -> (n, 3) float64 voxel centres, metres."""
        i = np.asarray(idx, dtype=np.float64).reshape(-1, 3)
        return self.origin + (i + 0.5) * self.resolution_m

    # ---------------------------------------------------------------- insert
    def insert_scan(self, scan: Scan) -> MapUpdate:
        """Fuse one scan (FusePC): free along each ray, occupied at returns, nothing at max-range ends
        (rays are cut where they leave the grid; a sensor outside the grid adds nothing). Then refresh
        clearance near what changed. Pass the returned MapUpdate to FrontierTracker.update."""
        update = self.insert_rays(scan.origin, scan.endpoints, scan.hit)
        if not update.empty:
            self.clearance.update(update.lo, update.hi)
        return update

    def insert_rays(self, origin, endpoints, hit) -> MapUpdate:
        """Occupancy part of `insert_scan` (no clearance refresh). origin (3,) metres; endpoints (n, 3)
        metres; hit (n,) bool."""
        origin = np.asarray(origin, dtype=np.float64).reshape(3)
        ends = np.ascontiguousarray(endpoints, dtype=np.float32).reshape(-1, 3)
        hit = np.ascontiguousarray(hit, dtype=np.bool_).reshape(-1)
        if len(ends) == 0:
            return self._empty_update()
        meta = fusion.scan_window_kernel(origin, ends, self.origin, self.resolution_m, self.shape,
                                         WINDOW_MAX_SHIFT)
        self._grow(int(meta[fusion.META_BLOCKS]))
        stats = np.zeros(fusion.N_STATS, np.int64)
        stats[fusion.ST_LO : fusion.ST_LO + 3] = np.iinfo(np.int64).max
        stats[fusion.ST_HI : fusion.ST_HI + 3] = -1
        if meta[fusion.META_TOO_BIG]:
            # a window too large for the scratch (very fine resolution, far endpoints): per-voxel stamps
            if self._stamp is None:
                self._stamp = np.zeros((self._cap, BLOCK3), np.int32)
            self._scan_stamp += 2
            rays = fusion.insert_scan_kernel(
                origin, ends, hit, self.origin, self.resolution_m, self.shape, self._btab,
                self._block_coords, self._nalloc, self._logodds, self._state, self._stamp, self._scan_stamp,
                self._l_hit, self._l_miss, self._l_min, self._l_max, stats,
            )
        else:
            need = 1 << int(meta[fusion.META_SHIFTS : fusion.META_SHIFTS + 3].sum())
            if self._window.shape[0] < need:
                self._window = np.zeros(need, np.uint8)
                self._cells = np.empty(need, np.int32)
            if self._targets.shape[0] < len(ends):
                self._targets = np.empty((len(ends), 3), np.int32)
                self._hits, self._queued = np.empty(len(ends), np.int32), np.empty(len(ends), np.int32)
            rays = fusion.insert_window_kernel(
                origin, ends, hit, meta, self.origin, self.resolution_m, self.shape, self._btab,
                self._block_coords, self._nalloc, self._logodds, self._state, self._window, self._cells,
                self._hits, self._queued, self._targets, self._l_hit, self._l_miss, self._l_min, self._l_max,
                stats,
            )
        self._n_free += int(stats[fusion.ST_D_FREE])
        self._n_occ += int(stats[fusion.ST_D_OCC])
        lo, hi = stats[fusion.ST_LO : fusion.ST_LO + 3].copy(), stats[fusion.ST_HI : fusion.ST_HI + 3].copy()
        if stats[fusion.ST_CHANGED] == 0:
            return self._empty_update(rays)
        self._known_lo = np.minimum(self._known_lo, lo)
        self._known_hi = np.maximum(self._known_hi, hi)
        return MapUpdate(lo, hi, int(stats[fusion.ST_CHANGED]), int(stats[fusion.ST_NEW_FREE]),
                         int(stats[fusion.ST_NEW_OCC]), int(rays))

    @staticmethod
    def _empty_update(rays: int = 0) -> MapUpdate:
        return MapUpdate(np.zeros(3, np.int64), np.full(3, -1, np.int64), 0, 0, 0, rays)

    # ---------------------------------------------------------------- queries
    def states(self, idx) -> np.ndarray:
        """(n,) int8 states of (n, 3) int indices; out of bounds = OCCUPIED (never fly there)."""
        i = np.ascontiguousarray(idx, dtype=np.int64).reshape(-1, 3)
        return lookup_kernel(i, self.shape, self._btab, self._state, np.int8(UNKNOWN), np.int8(OCCUPIED))

    def states_at(self, points) -> np.ndarray:
        """(n,) int8 states at (n, 3) world points (metres); out of bounds = OCCUPIED."""
        p = np.ascontiguousarray(points, dtype=np.float64).reshape(-1, 3)
        return lookup_points_kernel(p, self.origin, self.resolution_m, self.shape, self._btab, self._state,
                                      np.int8(UNKNOWN), np.int8(OCCUPIED))

    def logodds_at_index(self, idx) -> np.ndarray:
        """(n,) float32 log-odds at (n, 3) indices (0 where never observed or out of bounds)."""
        i = np.ascontiguousarray(idx, dtype=np.int64).reshape(-1, 3)
        return lookup_kernel(i, self.shape, self._btab, self._logodds, np.float32(0), np.float32(0))

    def clearance_at(self, points) -> np.ndarray:
        """(n,) float32 metres: distance from each point's voxel centre to the nearest occupied-or-unknown
        voxel centre, capped at clearance_cap_m; 0 where the voxel is not free."""
        return self.clearance.at(points)

    def clearance_at_least(self, points, threshold_m: float) -> np.ndarray:
        """(n,) bool: clearance_at(points) >= threshold_m, computed without refreshing stale clearance
        blocks (from the states near each point): what CheckCollision asks after every scan."""
        return self.clearance.at_least(points, threshold_m)

    def clearance_at_point(self, x: float, y: float, z: float) -> float:
        """Fast path of `clearance_at` for one point (the planner's validity callback)."""
        return self.clearance.at_point(x, y, z)

    def _clip_box(self, lo, hi) -> tuple[np.ndarray, np.ndarray]:
        lo = np.maximum(np.asarray(lo, dtype=np.int64).reshape(3), 0)
        hi = np.minimum(np.asarray(hi, dtype=np.int64).reshape(3), self.shape - 1)
        return lo, hi

    def dense(self, pool: np.ndarray, lo, hi, fill) -> np.ndarray:
        """Dense copy of a pool array over the inclusive index box, clipped to the grid."""
        lo, hi = self._clip_box(lo, hi)
        out = np.empty(tuple(int(n) for n in np.maximum(hi - lo + 1, 0)), pool.dtype)
        if out.size:
            gather_kernel(lo, hi, self._btab, pool, pool.dtype.type(fill), out)
        return out

    def dense_states(self, lo, hi) -> np.ndarray:
        """(nx, ny, nz) int8 states of the inclusive index box [lo, hi], clipped to the grid."""
        return self.dense(self._state, lo, hi, UNKNOWN)

    def dense_clearance(self, lo, hi) -> np.ndarray:
        """(nx, ny, nz) float32 clearance (metres) of the inclusive index box, clipped to the grid."""
        return self.clearance.dense(lo, hi)

    def raycast(self, origin, directions, max_range_m: float) -> tuple[np.ndarray, np.ndarray]:
        """Cast unit rays in the map: (dist (n,) float32 metres to the first non-free voxel, its state
        (n,) int8); (max_range_m, FREE) when free all the way. Out of bounds counts as OCCUPIED."""
        o = np.asarray(origin, dtype=np.float64).reshape(3)
        d = np.ascontiguousarray(directions, dtype=np.float64).reshape(-1, 3)
        return raycast_kernel(o, d, float(max_range_m), self.origin, self.resolution_m, self.shape,
                                self._btab, self._state)

    @property
    def voxel_volume_m3(self) -> float:
        return self.resolution_m**3

    @property
    def free_volume_m3(self) -> float:
        return self._n_free * self.voxel_volume_m3

    @property
    def occupied_volume_m3(self) -> float:
        return self._n_occ * self.voxel_volume_m3

    @property
    def free_voxel_count(self) -> int:
        return self._n_free

    @property
    def occupied_voxel_count(self) -> int:
        return self._n_occ

    def known_index_box(self) -> tuple[np.ndarray, np.ndarray]:
        """Inclusive (lo, hi) index box of all known voxels; lo > hi when nothing is known."""
        if self._known_hi[0] < 0:
            return np.zeros(3, np.int64), np.full(3, -1, np.int64)
        return self._known_lo.copy(), self._known_hi.copy()

    def _indices_in_state(self, state: int) -> np.ndarray:
        n = int(self._nalloc[0])
        rows, loc = np.nonzero(self._state[:n] == state)
        local = np.stack(
            [loc >> (2 * BLOCK_SHIFT), (loc >> BLOCK_SHIFT) & BLOCK_MASK, loc & BLOCK_MASK], 1
        )
        return (self._block_coords[rows].astype(np.int64) << BLOCK_SHIFT) + local

    def free_voxels_in(self, mask: np.ndarray) -> int:
        """How many free voxels lie where `mask` ((nx, ny, nz) bool over this map's index space, the
        map's shape) is True: one compiled pass over the allocated blocks, without listing the free
        voxels (what scoring asks every couple of simulated seconds)."""
        mask = np.ascontiguousarray(mask, dtype=np.bool_)
        if mask.shape != tuple(int(n) for n in self.shape):
            raise ValueError(f"mask shape {mask.shape} is not the map's {tuple(self.shape)}")
        return int(count_state_in_mask_kernel(self._state, self._block_coords, int(self._nalloc[0]), mask,
                                                np.int8(FREE)))

    def free_voxel_indices(self) -> np.ndarray:
        """(k, 3) int64 indices of the free voxels."""
        return self._indices_in_state(FREE)

    def occupied_voxel_indices(self) -> np.ndarray:
        """(k, 3) int64 indices of the occupied voxels."""
        return self._indices_in_state(OCCUPIED)

    def occupied_points(self) -> np.ndarray:
        """(k, 3) float64 centres (metres) of the occupied voxels: the fused point cloud."""
        return self.index_to_world(self.occupied_voxel_indices())

    # ------------------------------------------------------------------- I/O
    def set_voxels(self, idx, values_logodds) -> MapUpdate:
        """Write log-odds into voxels directly (used by load_ply and tests): set log-odds (and so states)
        of (n, 3) in-bounds indices, then refresh clearance."""
        idx = np.asarray(idx, dtype=np.int64).reshape(-1, 3)
        vals = np.asarray(values_logodds, dtype=np.float32).reshape(-1)
        if len(idx) == 0:
            return self._empty_update()
        blocks = np.unique(idx >> BLOCK_SHIFT, axis=0)
        new = blocks[self._btab[blocks[:, 0], blocks[:, 1], blocks[:, 2]] < 0]
        self._grow(len(new))
        start = int(self._nalloc[0])
        rows = np.arange(start, start + len(new), dtype=np.int32)
        self._btab[new[:, 0], new[:, 1], new[:, 2]] = rows
        self._block_coords[rows] = new
        self._nalloc[0] = start + len(new)
        b = self._btab[idx[:, 0] >> BLOCK_SHIFT, idx[:, 1] >> BLOCK_SHIFT, idx[:, 2] >> BLOCK_SHIFT]
        m = BLOCK_MASK
        loc = ((idx[:, 0] & m) << (2 * BLOCK_SHIFT)) | ((idx[:, 1] & m) << BLOCK_SHIFT) | (idx[:, 2] & m)
        old = self._state[b, loc].copy()
        vals = np.clip(vals, self._l_min, self._l_max)
        state = np.where(vals >= 0, OCCUPIED, FREE).astype(np.int8)
        self._logodds[b, loc] = vals
        self._state[b, loc] = state
        self._n_free += int(np.sum(state == FREE) - np.sum(old == FREE))
        self._n_occ += int(np.sum(state == OCCUPIED) - np.sum(old == OCCUPIED))
        changed = old != state
        if not changed.any():
            return self._empty_update()
        lo, hi = idx[changed].min(axis=0), idx[changed].max(axis=0)
        self._known_lo = np.minimum(self._known_lo, lo)
        self._known_hi = np.maximum(self._known_hi, hi)
        self.clearance.update(lo, hi)
        return MapUpdate(lo, hi, int(changed.sum()), int(np.sum(changed & (state == FREE))),
                         int(np.sum(changed & (state == OCCUPIED))))

    def export_ply(self, path, include_free: bool = True) -> None:
        """Voxel centres as a binary PLY with `state` (1 free, 2 occupied) and `logodds` properties and
        the map's resolution, bounds and sensor model in header comments, so `load_ply` gives an equal
        map. include_free=False writes the occupied voxels only (the fused cloud, smaller)."""
        ply_io.export_ply(self, Path(path), include_free)

    @classmethod
    def load_ply(cls, path) -> VoxelMap:
        """A map equal in states (and log-odds) to the one exported to `path`."""
        return ply_io.load_ply(cls, Path(path))
