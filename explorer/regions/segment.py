"""Split known free space into regions at their entrances: pure functions on dense voxel grids.

Pipeline (all on one dense `states` grid, int8 UNKNOWN/FREE/OCCUPIED):
1. clearance = distance from each free voxel to the nearest occupied one (compiled exact EDT);
2. ridge voxels = local maxima of the clearance (the medial axis, the tunnel centre lines);
3. each ridge voxel is classified by a horizontal ray ring (`rings.classify_codes`): dead end,
   tunnel, junction or chamber (rings whose surroundings did not change can be reused);
4. throats: free voxels where the widest clearance within a metre, measured on the *strict* grid
   (voxels no wall crosses), is under `throat_half_m`: a squeeze, which no core may take;
5. a junction or chamber *core* is the free space owned (geodesic nearest ridge voxel) by its ridge
   voxels; the free space outside the cores splits into connected passages (tunnels between cores,
   dead ends) and throats (narrow passages, regions of their own);
6. entrances are the interfaces between two labels; the width is twice the clearance at the
   narrowest cross-section of the narrower side within a few metres of the interface.

A whole tracker update over a `mine` flight (150 x 115 x 13 voxels at 0.4 m at the end) takes a median
of about 58-60 ms of CPU on a loaded 2-core machine, 85-88 ms late in the flight, with the rings reused;
the segmentation is about two thirds of it (benchmarks/bench_regions.py).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy import ndimage

from explorer.mapping import FREE, OCCUPIED
from explorer.regions.grids import (
    clearance_grid,
    coarsen_states,
    coarsen_with_counts,
    geodesic_nearest,
    label_cropped,
    narrowest_width,
    ridge_owners,
    window_around,
)
from explorer.regions.rings import RingParams, cast_ring, classify_codes, openness
from explorer.regions.segment_kernels import (
    box_max_filter,
    count_labels,
    dilate_cropped,
    interface_faces,
    ridge_mask,
    wide_near,
)
from explorer.regions.split import split_chambers
from explorer.regions.types import Shape

__all__ = ["Segment", "SegmentEntrance", "SegmentParams", "Segmentation", "clearance_grid", "coarsen_states",
           "coarsen_with_counts", "narrowest_width", "segment_states", "window_around"]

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
    `width_search_m`: how far from an interface the narrowest cross-section is searched;
    `chamber_tile_m`: a chamber longer than this along an axis is cut into tiles of this edge fixed to
    the map (split.py; 0: chambers stay whole; None: the region tracker takes the sensor's range, so
    that one viewpoint sees a piece whole, and `segment_states` alone keeps chambers whole), and a
    piece under `chamber_piece_min_share` of a whole tile's volume joins the piece it touches most."""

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
    chamber_tile_m: float | None = None
    chamber_piece_min_share: float = 0.1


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


def _half_width(clear: np.ndarray, resolution_m: float, params: SegmentParams) -> np.ndarray:
    """The widest clearance within `half_width_window_m` of each voxel (metres)."""
    window = 2 * int(np.ceil(params.half_width_window_m / resolution_m)) + 1
    return box_max_filter(clear, window // 2, 0.0)


def _squeeze(strict: np.ndarray, free: np.ndarray, resolution_m: float, params: SegmentParams) -> np.ndarray:
    """(nx, ny, nz) bool: the free voxels where the widest clearance within `half_width_window_m`,
    measured on the `strict` free voxels (everything else an obstacle), is under `throat_half_m`."""
    if params.throat_half_m <= 0:
        return np.zeros(free.shape, bool)
    window = 2 * int(np.ceil(params.half_width_window_m / resolution_m)) + 1
    if params.throat_half_m <= resolution_m * np.sqrt(2.0):
        # clearance >= throat_half_m exactly where all six face neighbours are strictly free (the grid's
        # outside is no obstacle): an erosion and a dilation instead of a distance transform
        return free & ~wide_near(strict, window // 2)
    states = np.where(strict, FREE, OCCUPIED).astype(np.int8)
    return free & (_half_width(clearance_grid(states, resolution_m), resolution_m, params) < params.throat_half_m)


def _ridge(clear: np.ndarray, free: np.ndarray, half: np.ndarray, resolution_m: float,
           params: SegmentParams) -> np.ndarray:
    """Centre voxels: local clearance maxima that are also near the widest clearance within
    `half_width_window_m` (`half`; which drops the medial branches into the corners of a cross-section)."""
    local_max = box_max_filter(clear, 1, 0.0)
    return ridge_mask(clear, free, local_max, half, 0.5 * resolution_m, params.min_ridge_clear_m, params.ridge_share)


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
    owner_code, near_enough, owner_open = ridge_owners(d, nearest, free, clear, ridge_code, ridge_open,
                                                       resolution_m)
    min_voxels = params.min_core_m3 / resolution_m**3
    reach = int(np.ceil(1.0 / resolution_m))
    grow = int(np.ceil(params.core_grow_m / resolution_m))
    for value, shape in ((4, Shape.CHAMBER), (3, Shape.JUNCTION)):
        core = near_enough & (owner_code == value) & (labels == 0)
        if not core.any():
            continue
        if value == 4:  # hysteresis: grow the open seeds over the fairly open space
            weak, _ = label_cropped(near_enough & (owner_open >= params.ring.void_weak_fraction), _CONN18)
            keep = np.zeros(int(weak.max()) + 1, bool)
            keep[np.unique(weak[core])] = True
            keep[0] = False
            core = keep[weak]
        if grow:
            core = dilate_cropped(core, grow, free & (labels == 0))
        comp, n = label_cropped(core, _CONN18)
        sizes = count_labels(comp, n)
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
    pos, lo, hi = interface_faces(labels)
    if not len(pos):
        return {}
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
                   measure_widths: bool = True, strict: np.ndarray | None = None,
                   grid_offset: np.ndarray | None = None) -> Segmentation:
    """Segment the free space of `states` ((nx, ny, nz) int8) into regions with entrances.

    `boundary_faces`: (3, 2) bool, which faces of the grid are the map's outer bounds (a region that
    reaches one is open to the outside). `ring_reuse`: (valid, codes, openness) grids aligned with
    `states` (see `Segmentation.ridge_code`): ridge voxels where `valid` is True keep their earlier
    ring instead of casting a new one. `measure_widths` False leaves the entrance widths at 0 (the
    caller measures them on a finer map). `strict`: (nx, ny, nz) bool, the voxels no wall crosses
    (`coarsen_with_counts`); throats are measured on them (by default on `states`). `grid_offset`: (3,)
    the index of states[0, 0, 0] in the map's grid at this resolution, where the chamber tiles are
    anchored (by default 0)."""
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
    sizes = count_labels(labels, len(shapes))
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
    kept_shapes = [shapes[k - 1] for k in keep]
    if params.chamber_tile_m:
        tile_vox = max(1, round(params.chamber_tile_m / resolution_m))
        split_chambers(labels, kept_shapes, tile_vox, np.zeros(3, np.int64) if grid_offset is None else grid_offset,
                       int(params.chamber_piece_min_share * tile_vox**3))
    sizes = count_labels(labels, len(kept_shapes))
    touching = _touching(labels, boundary_faces, resolution_m)
    segments = {i: Segment(i, shape, int(sizes[i]), i in touching) for i, shape in enumerate(kept_shapes, start=1)}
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
