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

from dataclasses import dataclass, field

import numpy as np
from scipy import ndimage

from explorer.mapping.region_types import (
    FREE,
    OCCUPIED,
    UNKNOWN,
    RingParams,
    Shape,
    cast_ring,
    classify_rings,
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
    clearance within `half_width_window_m` is under `throat_half_m` (a squeeze; 0 = off, the default:
    on chamber corners it splits off alcoves);
    `alcove_m3`: smaller passage pieces that touch only a chamber are part of it;
    `width_search_m`: how far from an interface the narrowest cross-section is searched."""

    ring: RingParams = field(default_factory=RingParams)
    min_core_m3: float = 1.5
    min_region_m3: float = 0.5
    min_ridge_clear_m: float = 0.3
    width_search_m: float = 1.5
    half_width_window_m: float = 1.0
    core_grow_m: float = 0.4
    ridge_share: float = 0.6
    throat_half_m: float = 0.0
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
    """labels: (nx, ny, nz) int32, 0 outside every region; clearance_m: (nx, ny, nz) float32 metres."""

    labels: np.ndarray
    segments: dict[int, Segment]
    entrances: list[SegmentEntrance]
    clearance_m: np.ndarray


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


def clearance_grid(states: np.ndarray, resolution_m: float) -> np.ndarray:
    """(nx, ny, nz) float32 metres from each free voxel centre to the nearest occupied voxel centre; 0
    where not free. Unknown space (and the outside of the grid) does not count as an obstacle: the
    sensor's blind cones above and below the drone, and the unseen rest of a tunnel, are not walls."""
    padded = np.pad(states != OCCUPIED, 1, constant_values=True)
    d = ndimage.distance_transform_edt(padded)[1:-1, 1:-1, 1:-1]
    d[states[...] != FREE] = 0.0
    return (d * resolution_m).astype(np.float32)


def narrowest_width(clearance_m: np.ndarray, side: np.ndarray, other: np.ndarray, resolution_m: float,
                    search_m: float) -> float:
    """Twice the clearance at the narrowest cross-section of the `side` voxels ((nx,ny,nz) bool) within
    `search_m` (geodesic) of where they touch the `other` voxels (the far side of the interface).

    The side is walked outwards from the interface in breadth-first shells (one voxel a step); each
    shell is a cross-section, its widest clearance the section's half-width; the narrowest counts.
    Returns 0 when the two sides do not touch."""
    front = side & ndimage.binary_dilation(other, structure=_CONN6)
    if not front.any():
        return 0.0
    seen = front.copy()
    narrowest = float(clearance_m[front].max())
    for _ in range(int(np.ceil(search_m / resolution_m))):
        grown = ndimage.binary_dilation(front, structure=_CONN6, mask=side) & ~seen
        if not grown.any():
            break
        narrowest = min(narrowest, float(clearance_m[grown].max()))
        seen |= grown
        front = grown
    return 2.0 * narrowest


def window_around(centre: np.ndarray, radius_m: float, resolution_m: float,
                  shape: tuple[int, ...]) -> tuple[slice, slice, slice]:
    """Index slices of the box of half-size `radius_m` around `centre` ((3,) voxel coordinates)."""
    c = np.round(centre).astype(np.int64)
    r = int(np.ceil(radius_m / resolution_m))
    lo = np.maximum(c - r, 0)
    hi = np.minimum(c + r + 1, shape)
    return tuple(slice(int(x), int(y)) for x, y in zip(lo, hi, strict=True))


def _ridge(clear: np.ndarray, free: np.ndarray, resolution_m: float, params: SegmentParams) -> np.ndarray:
    """Centre voxels: local clearance maxima that are also near the widest clearance within
    `half_width_window_m` (which drops the medial branches into the corners of a cross-section)."""
    local_max = ndimage.maximum_filter(clear, size=3, mode="constant", cval=0.0)
    window = 2 * int(np.ceil(params.half_width_window_m / resolution_m)) + 1
    half = ndimage.maximum_filter(clear, size=window, mode="constant", cval=0.0)
    return (free & (clear >= local_max - 0.5 * resolution_m) & (clear >= params.min_ridge_clear_m)
            & (clear >= params.ridge_share * half))


def _cores(states, clear, ridge, resolution_m, params) -> tuple[np.ndarray, list[Shape], np.ndarray]:
    """Label the junction and chamber cores; returns (core labels, shape of each label (1-based),
    ridge shapes as an int grid for the passages: 1 dead end, 2 tunnel)."""
    cells = np.argwhere(ridge)
    dist, stop = cast_ring(states, cells, params.ring.n_rays, params.ring.cast_range_m, resolution_m)
    window = 2 * int(np.ceil(params.half_width_window_m / resolution_m)) + 1
    half = ndimage.maximum_filter(clear, size=window, mode="constant", cval=0.0)[tuple(cells.T)]
    shapes = classify_rings(dist, stop, params.ring, half)
    code = {Shape.DEAD_END: 1, Shape.TUNNEL: 2, Shape.JUNCTION: 3, Shape.CHAMBER: 4}
    ridge_code = np.zeros(clear.shape, np.int8)
    ridge_open = np.zeros(clear.shape, np.float32)
    if len(cells):
        ridge_code[tuple(cells.T)] = [code[s] for s in shapes]
        ridge_open[tuple(cells.T)] = openness(dist, params.ring)
    free = states == FREE
    labels = np.zeros(clear.shape, np.int32)
    label_shapes: list[Shape] = []
    if not len(cells):
        return labels, label_shapes, ridge_code
    # Voronoi cells of the ridge: every free voxel belongs to its nearest ridge voxel (same cross-section)
    d, nearest = ndimage.distance_transform_edt(~ridge, return_indices=True)
    owner_code = ridge_code[tuple(nearest)]
    near_enough = d <= 2.0 * clear[tuple(nearest)] / resolution_m + 1.0
    min_voxels = params.min_core_m3 / resolution_m**3
    owner_open = ridge_open[tuple(nearest)]
    for value, shape in ((4, Shape.CHAMBER), (3, Shape.JUNCTION)):
        core = free & near_enough & (owner_code == value) & (labels == 0)
        if value == 4 and core.any():  # hysteresis: grow the open seeds over the fairly open space
            weak, _ = ndimage.label(free & near_enough & (owner_open >= params.ring.void_weak_fraction),
                                    structure=_CONN18)
            core = np.isin(weak, np.unique(weak[core])) & (weak > 0)
        grow = int(np.ceil(params.core_grow_m / resolution_m))
        if grow and core.any():
            core = ndimage.binary_dilation(core, iterations=grow, mask=free & (labels == 0))
        comp, n = ndimage.label(core, structure=_CONN18)
        sizes = np.bincount(comp.ravel(), minlength=n + 1)
        for k in range(1, n + 1):
            if sizes[k] >= min_voxels:
                label_shapes.append(shape)
                labels[_columns(comp == k, free & (labels == 0), resolution_m)] = len(label_shapes)
    return labels, label_shapes, ridge_code


def _columns(core: np.ndarray, free: np.ndarray, resolution_m: float, reach_m: float = 1.0) -> np.ndarray:
    """The core extended to the free voxels above and below it (within `reach_m` of its height range):
    a junction or chamber owns its whole height, down to the floor layer and up to the ceiling, so that
    no passage sneaks past it along the floor. Tunnels are taken to be horizontal."""
    zs = np.flatnonzero(core.any(axis=(0, 1)))
    reach = int(np.ceil(reach_m / resolution_m))
    z0, z1 = max(zs[0] - reach, 0), min(zs[-1] + reach + 1, core.shape[2])
    out = core.copy()
    column = core.any(axis=2)
    out[:, :, z0:z1] |= column[:, :, None] & free[:, :, z0:z1]
    return out


def _neighbours(labels: np.ndarray, lab: int) -> set[int]:
    """The labels touching label `lab` (26-neighbourhood), within its bounding box plus one."""
    idx = np.argwhere(labels == lab)
    lo, hi = np.maximum(idx.min(axis=0) - 1, 0), idx.max(axis=0) + 2
    win = labels[lo[0]:hi[0], lo[1]:hi[1], lo[2]:hi[2]]
    mask = win == lab
    ring = ndimage.binary_dilation(mask, structure=_CONN26) & ~mask
    return {int(v) for v in np.unique(win[ring]) if v > 0}


def _absorb_fragments(labels: np.ndarray, small: list[int]) -> None:
    """Give each small label's voxels to the neighbouring label it touches most (or 0 if none)."""
    for lab in small:
        mask = labels == lab
        ring = ndimage.binary_dilation(mask, structure=_CONN18) & ~mask & (labels > 0)
        neigh = labels[ring]
        neigh = neigh[~np.isin(neigh, small)]
        labels[mask] = np.bincount(neigh).argmax() if len(neigh) else 0


def _interfaces(labels: np.ndarray) -> dict[tuple[int, int], np.ndarray]:
    """Voxel-coordinate midpoints of every face between two different labels, grouped by label pair."""
    found: dict[tuple[int, int], list[np.ndarray]] = {}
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
        lo, hi = np.minimum(la, lb), np.maximum(la, lb)
        for key in set(zip(lo.tolist(), hi.tolist(), strict=True)):
            sel = (lo == key[0]) & (hi == key[1])
            found.setdefault(key, []).append(pos[sel])
    return {k: np.concatenate(v) for k, v in found.items()}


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
                   boundary_faces: np.ndarray | None = None) -> Segmentation:
    """Segment the free space of `states` ((nx, ny, nz) int8) into regions with entrances.

    `boundary_faces`: (3, 2) bool, which faces of the grid are the map's outer bounds (a region that
    reaches one is open to the outside)."""
    params = params or SegmentParams()
    free = states == FREE
    clear = clearance_grid(states, resolution_m)
    ridge = _ridge(clear, free, resolution_m, params)
    labels, shapes, ridge_code = _cores(states, clear, ridge, resolution_m, params)
    # passages, split at throats (stretches narrower than 2 x throat_half_m all round)
    rest = free & (labels == 0)
    window = 2 * int(np.ceil(params.half_width_window_m / resolution_m)) + 1
    throat = rest & (ndimage.maximum_filter(clear, size=window, mode="constant") < params.throat_half_m)
    base = len(shapes)
    narrow: set[int] = set()
    for mask, is_throat in ((rest & ~throat, False), (throat, True)):
        passage, n_pass = ndimage.label(mask, structure=_CONN26)
        first = len(shapes)
        labels[passage > 0] = passage[passage > 0] + first
        for k in range(1, n_pass + 1):
            codes = ridge_code[(passage == k) & ridge]
            dead = (codes == 1).sum() > (codes == 2).sum()
            shapes.append(Shape.DEAD_END if dead and not is_throat else Shape.TUNNEL)
            if is_throat:
                narrow.add(first + k)
    sizes = np.bincount(labels.ravel(), minlength=len(shapes) + 1)
    min_voxels = params.min_region_m3 / resolution_m**3
    small = [k for k in range(base + 1, len(shapes) + 1)
             if sizes[k] < (min_voxels if k not in narrow else 0.1 * min_voxels)]
    small += [k for k in narrow if k not in small and len(_neighbours(labels, k)) < 2]
    alcove = params.alcove_m3 / resolution_m**3
    for k in range(base + 1, len(shapes) + 1):  # chamber corners the void core missed, not passages
        if k not in small and sizes[k] < alcove:
            nb = _neighbours(labels, k)
            if len(nb) == 1 and shapes[next(iter(nb)) - 1] == Shape.CHAMBER:
                small.append(k)
    _absorb_fragments(labels, small)
    # renumber densely
    keep = [k for k in range(1, len(shapes) + 1) if k not in set(small)]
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
        win = window_around(centre, params.width_search_m + resolution_m, resolution_m, labels.shape)
        la, lb = labels[win] == a, labels[win] == b
        wa = narrowest_width(clear[win], la, lb, resolution_m, params.width_search_m)
        wb = narrowest_width(clear[win], lb, la, resolution_m, params.width_search_m)
        side = a if wa <= wb else b
        entrances.append(SegmentEntrance(a, b, centre, min(wa, wb), side))
    return Segmentation(labels, segments, entrances, clear)
