"""Dense-grid building blocks of the region segmentation (compiled where a pass over every voxel
is needed): coarsening, clearance, cross-section widths, geodesic nearest seeds, cropped labelling.
All grids are (nx, ny, nz) indexed like the map; states are int8 UNKNOWN/FREE/OCCUPIED."""

from __future__ import annotations

import heapq
from typing import cast

import numba
import numpy as np
from scipy import ndimage

from explorer.mapping import FREE, OCCUPIED, UNKNOWN, squared_edt_kernel

_CONN6 = ndimage.generate_binary_structure(3, 1)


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
    (Compiled exact EDT, `explorer/mapping/edt.py`.)"""
    if states.size == 0:
        return np.zeros(states.shape, np.float32)
    big = float(sum(states.shape)) ** 2
    states = np.ascontiguousarray(states, np.int8)
    sq = squared_edt_kernel(states != OCCUPIED, big)
    d = np.empty(states.shape, np.float32)
    _clearance_nb(sq.ravel(), states.ravel(), big, np.float32(resolution_m), d.ravel())
    return d


@numba.njit(cache=True)
def _clearance_nb(sq, states, big, res, out):  # pragma: no cover - compiled
    """out = float32(sqrt(min(sq, big))) * res where FREE, else 0 (the numpy expression, fused)."""
    for i in range(sq.shape[0]):
        if states[i] != FREE:
            out[i] = 0.0
        else:
            out[i] = np.float32(np.sqrt(min(sq[i], big))) * res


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
    return cast("tuple[slice, slice, slice]", tuple(slice(int(x), int(y)) for x, y in zip(lo, hi, strict=True)))


def label_cropped(mask: np.ndarray, structure: np.ndarray) -> tuple[np.ndarray, int]:
    """`ndimage.label` of `mask` computed on its bounding box only (a junction core, a throat, a
    chamber are small next to the grid): (labels (same shape) int32, count)."""
    out = np.zeros(mask.shape, np.int32)
    axes = [np.flatnonzero(mask.any(axis=tuple(a for a in range(3) if a != k))) for k in range(3)]
    if any(len(a) == 0 for a in axes):
        return out, 0
    box = tuple(slice(int(a[0]), int(a[-1]) + 1) for a in axes)
    sub = np.zeros(out[box].shape, np.int32)
    n = _label_nb(np.ascontiguousarray(mask[box], np.bool_), _backward_offsets(structure), sub)
    out[box] = sub
    return out, int(n)


def _backward_offsets(structure: np.ndarray) -> np.ndarray:
    """(k, 3) int64: the neighbour offsets of a 3x3x3 `structure` that come earlier in C order."""
    offs = np.argwhere(np.asarray(structure, bool)) - 1
    return np.ascontiguousarray(offs[[tuple(o) < (0, 0, 0) for o in offs.tolist()]], np.int64)


@numba.njit(cache=True)
def _label_nb(mask, offs, out):  # pragma: no cover - compiled
    """Connected components of `mask` into `out` (int32, 0 off the mask), numbered 1.. in the C order
    of each component's first voxel, as `ndimage.label` numbers them: union-find whose root is the
    smallest flat index. Returns the number of components."""
    nx, ny, nz = mask.shape
    parent = np.empty(nx * ny * nz, np.int64)
    for i in range(nx):
        for j in range(ny):
            for k in range(nz):
                if not mask[i, j, k]:
                    continue
                v = (i * ny + j) * nz + k
                parent[v] = v
                root = v  # the root of v's set, kept as the unions go
                for d in range(offs.shape[0]):
                    a, b, c = i + offs[d, 0], j + offs[d, 1], k + offs[d, 2]
                    if a < 0 or b < 0 or c < 0 or a >= nx or b >= ny or c >= nz or not mask[a, b, c]:
                        continue
                    u = (a * ny + b) * nz + c
                    while parent[u] != u:  # find, halving the path
                        parent[u] = parent[parent[u]]
                        u = parent[u]
                    if u < root:
                        parent[root] = u
                        root = u
                    elif root < u:
                        parent[u] = root
    return _number_nb(mask, parent, out.ravel())


@numba.njit(cache=True)
def _number_nb(mask, parent, flat):  # pragma: no cover - compiled
    """Number the union-find sets of `_label_nb` in the C order of their roots (first voxels)."""
    on = mask.ravel()
    n = 0
    for v in range(on.shape[0]):
        if not on[v]:
            continue
        r = v
        while parent[r] != r:
            r = parent[r]
        parent[v] = r
        if r == v:
            n += 1
            flat[v] = n
        else:
            flat[v] = flat[r]
    return n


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

def ridge_owners(dist: np.ndarray, owner: np.ndarray, free: np.ndarray, clear: np.ndarray, ridge_code: np.ndarray,
                 ridge_open: np.ndarray, resolution_m: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """What each voxel takes from its nearest ridge voxel (`geodesic_nearest`'s `dist`, `owner`): the
    ridge shape code ((nx,ny,nz) int8, 0 where unreached), whether it is a free voxel within twice the
    owner's clearance (+1 voxel; bool) and the owner's openness (float32, the openness of ridge voxel
    0 where unreached). One compiled pass, in float32 as the numpy expressions it replaces."""
    code = np.empty(dist.shape, np.int8)
    near = np.empty(dist.shape, np.bool_)
    opn = np.empty(dist.shape, np.float32)
    _owners_nb(dist.ravel(), owner.ravel(), free.ravel(), clear.ravel(), ridge_code.ravel(), ridge_open.ravel(),
               np.float32(resolution_m), code.ravel(), near.ravel(), opn.ravel())
    return code, near, opn


@numba.njit(cache=True)
def _owners_nb(dist, owner, free, clear, ridge_code, ridge_open, res, code, near, opn):  # pragma: no cover
    two, one = np.float32(2.0), np.float32(1.0)
    for i in range(dist.shape[0]):
        o = owner[i]
        if o < 0:
            code[i] = 0
            near[i] = False
            opn[i] = ridge_open[0]
            continue
        code[i] = ridge_code[o]
        opn[i] = ridge_open[o]
        lim = np.float32(np.float32(np.float32(two * clear[o]) / res) + one)
        near[i] = free[i] and dist[i] <= lim
