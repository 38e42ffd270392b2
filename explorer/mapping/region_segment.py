"""Split known free space into regions at their entrances: pure functions on dense voxel grids.

Pipeline (all on one dense `states` grid, int8 UNKNOWN/FREE/OCCUPIED):
1. clearance = distance from each free voxel to the nearest occupied one (scipy EDT);
2. ridge voxels = local maxima of the clearance (the medial axis, the tunnel centre lines);
3. each ridge voxel is classified by a horizontal ray ring (`region_types.classify_rings`): dead end,
   tunnel, junction or chamber;
4. a junction or chamber *core* is the union of the inscribed balls of its ridge voxels; the free
   space outside the cores splits into connected passages (tunnels between cores, dead ends);
5. entrances are the interfaces between two labels; the width is twice the clearance at the
   narrowest cross-section of the narrower side within a few metres of the interface.

A full segmentation of a 1,500 m3 mine on a 0.4 m grid takes a few tens of milliseconds.
"""

from __future__ import annotations

import heapq
from dataclasses import dataclass, field

import numba
import numpy as np
from scipy import ndimage

from explorer.mapping._kernels import squared_edt_kernel
from explorer.mapping.region_types import (
    FREE,
    OCCUPIED,
    UNKNOWN,
    RingParams,
    Shape,
    cast_ring,
    classify_codes,
    openness,
)

_CONN18 = ndimage.generate_binary_structure(3, 2)
_CONN6 = ndimage.generate_binary_structure(3, 1)
_CONN26 = np.ones((3, 3, 3), bool)


@dataclass(frozen=True)
class SegmentParams:
    """`min_core_m3`: smaller junction/chamber cores are treated as passage (noise); `min_region_m3`:
    smaller passage fragments join their largest neighbour; `half_width_window_m`: the local half-width
    of a ridge voxel is the widest clearance within this distance; `core_grow_m`: cores grow this far
    into free space so that they cut the whole cross-section (not only its inscribed disc);
    `min_ridge_clear_m`: ridge voxels closer to a wall are not classified, nor those with less than
    `ridge_share` of the widest clearance around them; passages split at throats, where the widest
    clearance within `half_width_window_m` is under `throat_half_m` (a squeeze narrower than about
    twice that all round; 0 = off); a throat piece of at least `min_throat_m3` is a region of its own
    (a narrow passage, whose entrances then measure its width), smaller ones join their neighbour;
    `alcove_m3`: smaller passage pieces that touch only a chamber are part of it; smaller passage
    pieces than `isolated_m3` that touch no other region are dropped (free specks seen through an
    obscurant);
    `width_search_m`: how far from an interface the narrowest cross-section is searched."""

    ring: RingParams = field(default_factory=RingParams)
    min_core_m3: float = 1.5
    min_region_m3: float = 0.5
    min_ridge_clear_m: float = 0.3
    width_search_m: float = 1.5
    half_width_window_m: float = 1.0
    core_grow_m: float = 0.4
    ridge_share: float = 0.6
    throat_half_m: float = 0.5
    min_throat_m3: float = 0.3
    isolated_m3: float = 4.0
    alcove_m3: float = 15.0


@dataclass
class Segment:
    """One region of a segmentation: `label` in the label grid, its shape, size in voxels, and whether
    it reaches a face of the grid that is the map's outer bound (an exit to the outside)."""

    label: int
    shape: Shape
    n_voxels: int
    touches_bounds: bool = False


@dataclass
class SegmentEntrance:
    """Interface between labels `a` < `b`; `index` (3,) float64 voxel coordinates of its centre,
    `width_m` twice the clearance at the narrowest cross-section, `narrow_side` the label searched."""

    a: int
    b: int
    index: np.ndarray
    width_m: float
    narrow_side: int


@dataclass
class Segmentation:
    """labels: (nx, ny, nz) int32, 0 outside every region; clearance_m: (nx, ny, nz) float32 metres;
    ridge_code / ridge_open: (nx, ny, nz) int8 shape codes (`SHAPE_CODES`, 0 off the ridge) and float32
    openness of the ridge voxels (what a later segmentation may reuse where nothing changed nearby);
    n_cast: how many ray rings were cast (the rest were reused)."""

    labels: np.ndarray
    segments: dict[int, Segment]
    entrances: list[SegmentEntrance]
    clearance_m: np.ndarray
    ridge_code: np.ndarray | None = None
    ridge_open: np.ndarray | None = None
    n_cast: int = 0


def coarsen_states(states: np.ndarray, factor: int) -> np.ndarray:
    """Down-sample an int8 state grid by an integer `factor`: a coarse voxel is FREE when at least half
    of its sub-voxels are free, else OCCUPIED when any is occupied, else UNKNOWN. The result has
    shape ceil(shape / factor); the padding counts as unknown."""
    if factor == 1:
        return states.astype(np.int8, copy=False)
    pad = [(0, (-n) % factor) for n in states.shape]
    s = np.pad(states, pad, constant_values=UNKNOWN)
    shp = (s.shape[0] // factor, factor, s.shape[1] // factor, factor, s.shape[2] // factor, factor)
    blocks = s.reshape(shp)
    n_free = (blocks == FREE).sum(axis=(1, 3, 5))
    n_occ = (blocks == OCCUPIED).sum(axis=(1, 3, 5))
    out = np.full(n_free.shape, UNKNOWN, np.int8)
    out[n_occ > 0] = OCCUPIED
    out[2 * n_free >= factor**3] = FREE
    return out


def coarsen_with_counts(states: np.ndarray, factor: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """`coarsen_states`, the number of free sub-voxels of each coarse voxel ((same shape) uint8), and
    `strict` ((same shape) bool): FREE with at most one occupied sub-voxel. A wall that crosses a
    coarse voxel (two or more occupied sub-voxels) makes it not strictly free, so that on the strict
    grid a squeeze between two walls stays as narrow as it is even where unknown space lies behind
    the walls (which the clearance does not count as an obstacle). Compiled: one fine-grid pass."""
    shp = tuple(-(-n // factor) for n in states.shape)
    out = np.empty(shp, np.int8)
    n_free = np.zeros(shp, np.uint8)
    strict = np.zeros(shp, np.bool_)
    _coarsen_nb(np.ascontiguousarray(states, np.int8), factor, out, n_free, strict)
    return out, n_free, strict


@numba.njit(cache=True)
def _coarsen_nb(states, f, out, n_free, strict):  # pragma: no cover - compiled
    nx, ny, nz = states.shape
    n_occ = np.zeros(out.shape, np.int32)
    for i in range(nx):
        for j in range(ny):
            for k in range(nz):
                v = states[i, j, k]
                if v == FREE:
                    n_free[i // f, j // f, k // f] += 1
                elif v == OCCUPIED:
                    n_occ[i // f, j // f, k // f] += 1
    half = f**3
    cx, cy, cz = out.shape
    for i in range(cx):
        for j in range(cy):
            for k in range(cz):
                if 2 * n_free[i, j, k] >= half:
                    out[i, j, k] = FREE
                    strict[i, j, k] = n_occ[i, j, k] < 2
                elif n_occ[i, j, k] > 0:
                    out[i, j, k] = OCCUPIED
                else:
                    out[i, j, k] = UNKNOWN


def clearance_grid(states: np.ndarray, resolution_m: float) -> np.ndarray:
    """(nx, ny, nz) float32 metres from each free voxel centre to the nearest occupied voxel centre; 0
    where not free. Unknown space (and the outside of the grid) does not count as an obstacle: the
    sensor's blind cones above and below the drone, and the unseen rest of a tunnel, are not walls.
    (Compiled exact EDT, `_kernels.squared_edt_kernel`.)"""
    if states.size == 0:
        return np.zeros(states.shape, np.float32)
    big = float(sum(states.shape)) ** 2
    sq = squared_edt_kernel(np.ascontiguousarray(states != OCCUPIED), big)
    d = np.sqrt(np.minimum(sq, big)).astype(np.float32) * np.float32(resolution_m)
    d[states != FREE] = 0.0
    return d


def narrowest_width(clearance_m: np.ndarray, side: np.ndarray, other: np.ndarray, resolution_m: float,
                    search_m: float, min_share: float = 0.3) -> float:
    """Twice the clearance at the narrowest cross-section of the `side` voxels ((nx,ny,nz) bool) within
    `search_m` (geodesic) of where they touch the `other` voxels (the far side of the interface).

    The side is walked outwards from the interface in breadth-first shells (one voxel a step, face
    neighbours); each shell is a cross-section, its widest clearance the section's half-width; the
    narrowest counts, among the shells of at least `min_share` of the largest one's voxels (a shell
    that is only a ragged patch of the interface, where two labels touch along part of a
    cross-section, is no cross-section). Returns 0 when the two sides do not touch. Compiled."""
    steps = int(np.ceil(search_m / resolution_m))
    counts = np.zeros(steps + 1, np.int64)
    widest = np.zeros(steps + 1, np.float64)
    n = _shells_nb(np.ascontiguousarray(clearance_m, np.float32), np.ascontiguousarray(side),
                   np.ascontiguousarray(other), steps, counts, widest)
    if n == 0:
        return 0.0
    counts, widest = counts[:n], widest[:n]
    return 2.0 * float(widest[counts >= min_share * counts.max()].min())


_FACE_OFFSETS = np.array([[-1, 0, 0], [1, 0, 0], [0, -1, 0], [0, 1, 0], [0, 0, -1], [0, 0, 1]], np.int64)


@numba.njit(cache=True)
def _front_nb(side, other, offs, level, cur):  # pragma: no cover - compiled
    """The `side` voxels face-adjacent to `other` into `cur` (level 0); returns how many."""
    nx, ny, nz = side.shape
    m = 0
    for i in range(nx):
        for j in range(ny):
            for k in range(nz):
                if not side[i, j, k]:
                    continue
                for d in range(6):
                    a, b, c = i + offs[d, 0], j + offs[d, 1], k + offs[d, 2]
                    if 0 <= a < nx and 0 <= b < ny and 0 <= c < nz and other[a, b, c]:
                        level[i, j, k] = 0
                        cur[m, 0], cur[m, 1], cur[m, 2] = i, j, k
                        m += 1
                        break
    return m


@numba.njit(cache=True)
def _shells_nb(clear, side, other, steps, counts, widest):  # pragma: no cover - compiled
    """Breadth-first shells of `side` from its voxels face-adjacent to `other`: per shell its voxel
    count and largest clearance; returns the number of shells."""
    nx, ny, nz = side.shape
    offs = _FACE_OFFSETS
    level = np.full(side.shape, -1, np.int32)
    cur = np.empty((side.size, 3), np.int64)
    nxt = np.empty((side.size, 3), np.int64)
    m = _front_nb(side, other, offs, level, cur)
    shells = 0
    while m > 0 and shells <= steps:
        best = 0.0
        for q in range(m):
            best = max(best, clear[cur[q, 0], cur[q, 1], cur[q, 2]])
        counts[shells] = m
        widest[shells] = best
        shells += 1
        mn = 0
        for q in range(m if shells <= steps else 0):
            for d in range(6):
                a, b, c = cur[q, 0] + offs[d, 0], cur[q, 1] + offs[d, 1], cur[q, 2] + offs[d, 2]
                if 0 <= a < nx and 0 <= b < ny and 0 <= c < nz and side[a, b, c] and level[a, b, c] < 0:
                    level[a, b, c] = shells
                    nxt[mn, 0], nxt[mn, 1], nxt[mn, 2] = a, b, c
                    mn += 1
        cur, nxt = nxt, cur
        m = mn
    return shells


def window_around(centre: np.ndarray, radius_m: float, resolution_m: float,
                  shape: tuple[int, ...]) -> tuple[slice, slice, slice]:
    """Index slices of the box of half-size `radius_m` around `centre` ((3,) voxel coordinates)."""
    c = np.round(centre).astype(np.int64)
    r = int(np.ceil(radius_m / resolution_m))
    lo = np.maximum(c - r, 0)
    hi = np.minimum(c + r + 1, shape)
    return tuple(slice(int(x), int(y)) for x, y in zip(lo, hi, strict=True))


def _half_width(clear: np.ndarray, resolution_m: float, params: SegmentParams) -> np.ndarray:
    """The widest clearance within `half_width_window_m` of each voxel (metres)."""
    window = 2 * int(np.ceil(params.half_width_window_m / resolution_m)) + 1
    return ndimage.maximum_filter(clear, size=window, mode="constant", cval=0.0)


def _squeeze(strict: np.ndarray, free: np.ndarray, resolution_m: float, params: SegmentParams) -> np.ndarray:
    """(nx, ny, nz) bool: the free voxels where the widest clearance within `half_width_window_m`,
    measured on the `strict` free voxels (everything else an obstacle), is under `throat_half_m`."""
    if params.throat_half_m <= 0:
        return np.zeros(free.shape, bool)
    window = 2 * int(np.ceil(params.half_width_window_m / resolution_m)) + 1
    if params.throat_half_m <= resolution_m * np.sqrt(2.0):
        # clearance >= throat_half_m exactly where all six face neighbours are strictly free (the grid's
        # outside is no obstacle): an erosion and a dilation instead of a distance transform
        wide = ndimage.binary_erosion(strict, structure=_CONN6, border_value=1)
        return free & ~ndimage.maximum_filter(wide, size=window, mode="constant", cval=False)
    states = np.where(strict, FREE, OCCUPIED).astype(np.int8)
    return free & (_half_width(clearance_grid(states, resolution_m), resolution_m, params) < params.throat_half_m)


def _ridge(clear: np.ndarray, free: np.ndarray, half: np.ndarray, resolution_m: float,
           params: SegmentParams) -> np.ndarray:
    """Centre voxels: local clearance maxima that are also near the widest clearance within
    `half_width_window_m` (`half`; which drops the medial branches into the corners of a cross-section)."""
    local_max = ndimage.maximum_filter(clear, size=3, mode="constant", cval=0.0)
    return (free & (clear >= local_max - 0.5 * resolution_m) & (clear >= params.min_ridge_clear_m)
            & (clear >= params.ridge_share * half))


def _ridge_shapes(states, cells, half, resolution_m, params, reuse) -> tuple[np.ndarray, np.ndarray, int]:
    """Shape codes (m,) int8 and openness (m,) float32 of the ridge `cells` ((m, 3)); `reuse` = (valid
    (nx,ny,nz) bool, codes, openness grids) gives the cells whose earlier ring still holds."""
    codes = np.zeros(len(cells), np.int8)
    opn = np.zeros(len(cells), np.float32)
    todo = np.ones(len(cells), bool)
    if reuse is not None and len(cells):
        valid, old_codes, old_open = reuse
        idx = tuple(cells.T)
        todo = ~(valid[idx] & (old_codes[idx] > 0))
        codes[~todo], opn[~todo] = old_codes[idx][~todo], old_open[idx][~todo]
    if todo.any():
        dist, _ = cast_ring(states, cells[todo], params.ring.n_rays, params.ring.cast_range_m, resolution_m)
        codes[todo] = classify_codes(dist, params.ring, half[todo])
        opn[todo] = openness(dist, params.ring)
    return codes, opn, int(todo.sum())


def label_cropped(mask: np.ndarray, structure: np.ndarray) -> tuple[np.ndarray, int]:
    """`ndimage.label` of `mask` computed on its bounding box only (a junction core, a throat, a
    chamber are small next to the grid): (labels (same shape) int32, count)."""
    out = np.zeros(mask.shape, np.int32)
    axes = [np.flatnonzero(mask.any(axis=tuple(a for a in range(3) if a != k))) for k in range(3)]
    if any(len(a) == 0 for a in axes):
        return out, 0
    box = tuple(slice(int(a[0]), int(a[-1]) + 1) for a in axes)
    sub, n = ndimage.label(mask[box], structure=structure)
    out[box] = sub
    return out, int(n)


def geodesic_nearest(mask: np.ndarray, seeds: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Nearest seed of every `mask` voxel through the mask (26-neighbour steps of length 1, sqrt 2,
    sqrt 3): distance (nx, ny, nz) float32 in voxels (inf where unreached) and the flat index of the
    seed (int64, -1 where unreached). Compiled Dijkstra over the mask voxels only."""
    dist = np.full(mask.shape, np.inf, np.float32)
    owner = np.full(mask.shape, -1, np.int64)
    src = np.flatnonzero(seeds.ravel() & mask.ravel())
    if len(src):
        _geodesic_nb(np.ascontiguousarray(mask), src, dist, owner)
    return dist, owner


@numba.njit(cache=True)
def _geodesic_nb(mask, src, dist, owner):  # pragma: no cover - compiled
    nx, ny, nz = mask.shape
    heap = [(np.float32(0.0), np.int64(0))]
    heap.pop()
    for s in src:
        x, r = divmod(s, ny * nz)
        y, z = divmod(r, nz)
        dist[x, y, z] = 0.0
        owner[x, y, z] = s
        heap.append((np.float32(0.0), s))
    heapq.heapify(heap)
    while heap:
        d, s = heapq.heappop(heap)
        x, r = divmod(s, ny * nz)
        y, z = divmod(r, nz)
        if d > dist[x, y, z]:
            continue
        o = owner[x, y, z]
        for dx in range(-1, 2):
            a = x + dx
            if a < 0 or a >= nx:
                continue
            for dy in range(-1, 2):
                b = y + dy
                if b < 0 or b >= ny:
                    continue
                for dz in range(-1, 2):
                    c = z + dz
                    if c < 0 or c >= nz or not mask[a, b, c]:
                        continue
                    k = abs(dx) + abs(dy) + abs(dz)
                    if k == 0:
                        continue
                    step = 1.0 if k == 1 else (1.4142135 if k == 2 else 1.7320508)
                    nd = np.float32(d + step)
                    if nd < dist[a, b, c]:
                        dist[a, b, c] = nd
                        owner[a, b, c] = o
                        heapq.heappush(heap, (nd, (a * ny + b) * nz + c))


def _cores(states, clear, ridge, half, resolution_m, params, reuse=None, squeeze=None):
    """Label the junction and chamber cores (outside the `squeeze` voxels); returns (core labels, shape
    of each label (1-based), ridge shape codes and openness grids, number of rings cast)."""
    cells = np.argwhere(ridge)
    codes, opn, n_cast = _ridge_shapes(states, cells, half[tuple(cells.T)], resolution_m, params, reuse)
    ridge_code = np.zeros(clear.shape, np.int8)
    ridge_open = np.zeros(clear.shape, np.float32)
    labels = np.zeros(clear.shape, np.int32)
    label_shapes: list[Shape] = []
    if not len(cells):
        return labels, label_shapes, ridge_code, ridge_open, n_cast
    ridge_code[tuple(cells.T)] = codes
    ridge_open[tuple(cells.T)] = opn
    free = states == FREE
    if squeeze is not None:
        free = free & ~squeeze
    # Voronoi cells of the ridge: every free voxel belongs to its nearest ridge voxel through free space
    # (the same cross-section; geodesic, so never across a wall)
    d, nearest = geodesic_nearest(free | ridge, ridge)
    reached = nearest >= 0
    nearest = np.where(reached, nearest, 0).ravel()
    owner_code = np.where(reached, ridge_code.ravel()[nearest].reshape(clear.shape), 0)
    near_enough = free & reached & (d <= 2.0 * clear.ravel()[nearest].reshape(clear.shape) / resolution_m + 1.0)
    min_voxels = params.min_core_m3 / resolution_m**3
    reach = int(np.ceil(1.0 / resolution_m))
    grow = int(np.ceil(params.core_grow_m / resolution_m))
    for value, shape in ((4, Shape.CHAMBER), (3, Shape.JUNCTION)):
        core = near_enough & (owner_code == value) & (labels == 0)
        if not core.any():
            continue
        if value == 4:  # hysteresis: grow the open seeds over the fairly open space
            owner_open = ridge_open.ravel()[nearest].reshape(clear.shape)
            weak, _ = ndimage.label(near_enough & (owner_open >= params.ring.void_weak_fraction),
                                    structure=_CONN18)
            keep = np.zeros(int(weak.max()) + 1, bool)
            keep[np.unique(weak[core])] = True
            keep[0] = False
            core = keep[weak]
        if grow:
            core = ndimage.binary_dilation(core, iterations=grow, mask=free & (labels == 0))
        comp, n = label_cropped(core, _CONN18)
        sizes = np.bincount(comp.ravel(), minlength=n + 1)
        for k, sl in enumerate(ndimage.find_objects(comp), start=1):
            if sl is None or sizes[k] < min_voxels:
                continue
            label_shapes.append(shape)
            _paint_columns(labels, comp, k, sl, free, len(label_shapes), reach)
    return labels, label_shapes, ridge_code, ridge_open, n_cast


def _paint_columns(labels, comp, k, sl, free, value, reach) -> None:
    """Label the core `comp == k` (bounding slices `sl`) and the free unlabelled voxels above and below
    it (within `reach` voxels of its height range) with `value`: a junction or chamber owns its whole
    height, down to the floor layer and up to the ceiling, so that no passage sneaks past it along the
    floor. Tunnels are taken to be horizontal."""
    sx, sy, sz = sl
    core = comp[sx, sy, sz] == k
    z0, z1 = max(sz.start - reach, 0), min(sz.stop + reach, labels.shape[2])
    column = core.any(axis=2)
    lab = labels[sx, sy, z0:z1]
    lab[column[:, :, None] & free[sx, sy, z0:z1] & (lab == 0)] = value
    labels[sx, sy, sz][core] = value


def _grown(sl: tuple[slice, ...], shape: tuple[int, ...], by: int = 1) -> tuple[slice, ...]:
    return tuple(slice(max(s.start - by, 0), min(s.stop + by, n)) for s, n in zip(sl, shape, strict=True))


def _neighbours(labels: np.ndarray, lab: int, sl: tuple[slice, ...] | None = None) -> set[int]:
    """The labels touching label `lab` (26-neighbourhood), within its bounding box `sl` plus one."""
    if sl is None:
        idx = np.argwhere(labels == lab)
        sl = tuple(slice(int(a), int(b) + 1) for a, b in zip(idx.min(axis=0), idx.max(axis=0), strict=True))
    win = labels[_grown(sl, labels.shape)]
    mask = win == lab
    ring = ndimage.binary_dilation(mask, structure=_CONN26) & ~mask
    return {int(v) for v in np.unique(win[ring]) if v > 0}


def _absorb_fragments(labels: np.ndarray, small: list[int]) -> None:
    """Give each small label's voxels to the neighbouring label it touches most (or 0 if none)."""
    objs = ndimage.find_objects(labels)
    small_set = np.zeros(len(objs) + 1, bool)
    small_set[[k for k in small if k <= len(objs)]] = True
    for lab in small:
        if lab > len(objs) or objs[lab - 1] is None:
            continue
        sl = _grown(objs[lab - 1], labels.shape)
        win = labels[sl]
        mask = win == lab
        if not mask.any():
            continue
        ring = ndimage.binary_dilation(mask, structure=_CONN18) & ~mask & (win > 0)
        neigh = win[ring]
        neigh = neigh[~small_set[np.minimum(neigh, len(objs))] | (neigh > len(objs))]
        win[mask] = np.bincount(neigh).argmax() if len(neigh) else 0


def _interfaces(labels: np.ndarray) -> dict[tuple[int, int], np.ndarray]:
    """Voxel-coordinate midpoints of every face between two different labels, grouped by label pair."""
    pos_all, lo_all, hi_all = [], [], []
    for axis in range(3):
        a = np.moveaxis(labels, axis, 0)[:-1]
        b = np.moveaxis(labels, axis, 0)[1:]
        m = (a != b) & (a > 0) & (b > 0)
        if not m.any():
            continue
        pos = np.argwhere(m).astype(np.float64)
        pos = pos[:, np.argsort([axis] + [i for i in range(3) if i != axis])]  # back to x, y, z order
        pos[:, axis] += 0.5
        la, lb = a[m], b[m]
        pos_all.append(pos)
        lo_all.append(np.minimum(la, lb))
        hi_all.append(np.maximum(la, lb))
    if not pos_all:
        return {}
    pos, lo, hi = np.concatenate(pos_all), np.concatenate(lo_all), np.concatenate(hi_all)
    key = lo.astype(np.int64) * (int(hi.max()) + 1) + hi
    order = np.argsort(key, kind="stable")
    key, pos, lo, hi = key[order], pos[order], lo[order], hi[order]
    starts = np.flatnonzero(np.r_[True, key[1:] != key[:-1]])
    ends = np.r_[starts[1:], len(key)]
    return {(int(lo[s0]), int(hi[s0])): pos[s0:s1] for s0, s1 in zip(starts, ends, strict=True)}


def _touching(labels: np.ndarray, boundary_faces: np.ndarray | None, resolution_m: float,
              min_area_m2: float = 1.0, max_aspect: float = 2.5) -> set[int]:
    """Labels that open to the outside: their voxels on a face of the grid that is the map's bound
    form a patch like a tunnel's cross-section (area at least `min_area_m2`, no more than
    `max_aspect` times longer than wide). A long strip is a wall that lies on the bound, not a
    portal."""
    out: set[int] = set()
    if boundary_faces is None:
        return out
    for axis in range(2):  # portals are in the side bounds; floor and ceiling are not exits
        for end in (0, 1):
            if not boundary_faces[axis, end]:
                continue
            face = np.take(labels, 0 if end == 0 else -1, axis=axis)
            for v in np.unique(face[face > 0]):
                cells = np.argwhere(face == v)
                ext = (cells.max(axis=0) - cells.min(axis=0) + 1) * resolution_m
                if len(cells) * resolution_m**2 >= min_area_m2 and ext.max() <= max_aspect * ext.min():
                    out.add(int(v))
    return out


def segment_states(states: np.ndarray, resolution_m: float, params: SegmentParams | None = None,
                   boundary_faces: np.ndarray | None = None, ring_reuse: tuple | None = None,
                   measure_widths: bool = True, strict: np.ndarray | None = None) -> Segmentation:
    """Segment the free space of `states` ((nx, ny, nz) int8) into regions with entrances.

    `boundary_faces`: (3, 2) bool, which faces of the grid are the map's outer bounds (a region that
    reaches one is open to the outside). `ring_reuse`: (valid, codes, openness) grids aligned with
    `states` (see `Segmentation.ridge_code`): ridge voxels where `valid` is True keep their earlier
    ring instead of casting a new one. `measure_widths` False leaves the entrance widths at 0 (the
    caller measures them on a finer map). `strict`: (nx, ny, nz) bool, the voxels no wall crosses
    (`coarsen_with_counts`); throats are measured on them (by default on `states`)."""
    params = params or SegmentParams()
    free = states == FREE
    clear = clearance_grid(states, resolution_m)
    half = _half_width(clear, resolution_m, params)
    ridge = _ridge(clear, free, half, resolution_m, params)
    # throats (stretches narrower than 2 x throat_half_m all round) belong to no core: a squeeze off a
    # chamber is an entrance, not part of the chamber
    squeeze = _squeeze(free if strict is None else strict, free, resolution_m, params)
    labels, shapes, ridge_code, ridge_open, n_cast = _cores(states, clear, ridge, half, resolution_m, params,
                                                            ring_reuse, squeeze)
    rest = free & (labels == 0)
    throat = rest & squeeze
    base = len(shapes)
    narrow: set[int] = set()
    for mask, is_throat in ((rest & ~throat, False), (throat, True)):
        if not mask.any():
            continue
        passage, n_pass = label_cropped(mask, _CONN26)
        if not n_pass:
            continue
        first = len(shapes)
        labels[passage > 0] = passage[passage > 0] + first
        on_ridge = passage[ridge]
        codes = ridge_code[ridge]
        n_dead = np.bincount(on_ridge, weights=codes == 1, minlength=n_pass + 1)
        n_tun = np.bincount(on_ridge, weights=codes == 2, minlength=n_pass + 1)
        for k in range(1, n_pass + 1):
            dead = n_dead[k] > n_tun[k]
            shapes.append(Shape.DEAD_END if dead and not is_throat else Shape.TUNNEL)
            if is_throat:
                narrow.add(first + k)
    sizes = np.bincount(labels.ravel(), minlength=len(shapes) + 1)
    objs = ndimage.find_objects(labels, max_label=len(shapes))
    min_voxels = params.min_region_m3 / resolution_m**3
    small = [k for k in range(base + 1, len(shapes) + 1)
             if sizes[k] < (min_voxels if k not in narrow else params.min_throat_m3 / resolution_m**3)]
    small_set = set(small)
    alcove = params.alcove_m3 / resolution_m**3
    for k in range(base + 1, len(shapes) + 1):  # chamber corners the void core missed, not passages
        if k not in small_set and k not in narrow and sizes[k] < alcove:
            nb = _neighbours(labels, k, objs[k - 1])
            if len(nb) == 1 and shapes[next(iter(nb)) - 1] == Shape.CHAMBER:
                small.append(k)
    small_set = set(small)
    isolated = params.isolated_m3 / resolution_m**3
    for k in range(base + 1, len(shapes) + 1):  # specks seen through smoke or fog, joined to nothing
        if k not in small_set and sizes[k] < isolated and not _neighbours(labels, k, objs[k - 1]):
            small.append(k)
    _absorb_fragments(labels, small)
    # renumber densely
    small_set = set(small)
    keep = [k for k in range(1, len(shapes) + 1) if k not in small_set]
    remap = np.zeros(len(shapes) + 1, np.int32)
    remap[keep] = np.arange(1, len(keep) + 1)
    labels = remap[labels]
    sizes = np.bincount(labels.ravel(), minlength=len(keep) + 1)
    touching = _touching(labels, boundary_faces, resolution_m)
    segments = {i + 1: Segment(i + 1, shapes[k - 1], int(sizes[i + 1]), (i + 1) in touching)
                for i, k in enumerate(keep)}
    entrances = []
    for (a, b), pts in _interfaces(labels).items():
        centre = pts[np.argmax(clear[tuple(np.floor(pts).astype(np.int64).T)])]
        wa = wb = 0.0
        if measure_widths:
            win = window_around(centre, params.width_search_m + resolution_m, resolution_m, labels.shape)
            la, lb = labels[win] == a, labels[win] == b
            wa = narrowest_width(clear[win], la, lb, resolution_m, params.width_search_m)
            wb = narrowest_width(clear[win], lb, la, resolution_m, params.width_search_m)
        side = a if wa <= wb else b
        entrances.append(SegmentEntrance(a, b, centre, min(wa, wb), side))
    return Segmentation(labels, segments, entrances, clear, ridge_code, ridge_open, n_cast)
