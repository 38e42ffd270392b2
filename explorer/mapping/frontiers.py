"""FindFrontier (Algorithm 2): frontier voxels and their clusters, kept up to date incrementally.

A frontier voxel is a free voxel with at least one unknown 6-neighbour inside the grid (outside the grid
is not unknown: there is nothing to explore there). After an insertion whose state changes lie in the
index box [lo, hi], only voxels in [lo - 1, hi + 1] can change frontier status; the tracker re-checks
that box and re-clusters only the clusters that touch it (found through a coarse spatial hash), as FUEL
does, so an update costs what the scan changed, not what the map holds. The tracker is lazy: `note`
records the change box (merging it with pending boxes it overlaps), and the clusters are brought up to
date when next read (`clusters`, `all_clusters`, `excluded_ids`, `exclude`, `frontier_voxel_indices`),
so ten scans 0.2 m apart between two reads cost about one update.

Clusters are 26-connected components of frontier voxels, split in two along their main PCA axis while
their extent exceeds `max_cluster_extent_m`; clusters under `min_cluster_voxels` are kept (they may
grow) but not reported. Ids persist where a new cluster overlaps an old one.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from itertools import product

import numpy as np
from scipy import ndimage

from explorer.log import get_logger
from explorer.mapping.frontier_kernels import (
    _frontier_indices_kernel,
    describe_cluster_kernel,
    nearest_state_distance,
    split_side_kernel,
)
from explorer.mapping.records import MapUpdate, add_merged_box
from explorer.mapping.states import FREE, OCCUPIED, UNKNOWN
from explorer.mapping.voxel_map import VoxelMap

log = get_logger(__name__)

_OUTSIDE = 3  # padding state for voxels outside the grid: not unknown, not free
_HASH_CELL = 16  # voxels per spatial-hash cell edge
_SIX = np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]], np.int64)


@dataclass(frozen=True)
class FrontierCluster:
    """A frontier region. voxels (k, 3) int64 indices; centroid (3,) float64 metres; size = k;
    opening_width_m: extent of the cluster across its main spread in the plane perpendicular to
    `direction`, sqrt(12 * largest eigenvalue of the in-plane covariance) + one voxel (the length of a
    uniform strip with that variance), the entrance size fSize compares with the robot's diameter;
    minor_width_m: the same along the other in-plane axis (the narrow side of the opening);
    direction (3,) unit: mean of the offsets from the voxels to their unknown 6-neighbours (towards the
    unknown); obstacle_distance_m: centroid voxel to nearest occupied voxel centre, capped at the map's
    clearance cap; lo, hi (3,) int64 inclusive index bounding box."""

    id: int
    voxels: np.ndarray
    centroid: np.ndarray
    size: int
    opening_width_m: float
    direction: np.ndarray
    obstacle_distance_m: float
    minor_width_m: float = 0.0
    lo: np.ndarray = field(default_factory=lambda: np.zeros(3, np.int64))
    hi: np.ndarray = field(default_factory=lambda: np.zeros(3, np.int64))


def frontier_voxels_in_box(vmap: VoxelMap, lo, hi) -> np.ndarray:
    """(k, 3) int64 indices of the frontier voxels in the inclusive index box [lo, hi] (clipped)."""
    lo, hi = vmap._clip_box(lo, hi)
    if np.any(hi < lo):
        return np.zeros((0, 3), np.int64)
    st = np.full(tuple(int(n) for n in hi - lo + 3), _OUTSIDE, np.int8)
    clo, chi = vmap._clip_box(lo - 1, hi + 1)
    sub = vmap.dense_states(clo, chi)
    o = clo - (lo - 1)
    st[o[0] : o[0] + sub.shape[0], o[1] : o[1] + sub.shape[1], o[2] : o[2] + sub.shape[2]] = sub
    return _frontier_indices_kernel(st, lo.astype(np.int64), np.int8(FREE), np.int8(UNKNOWN))


def _components(voxels: np.ndarray) -> tuple[list[np.ndarray], np.ndarray, np.ndarray]:
    """26-connected components of a set of (k, 3) voxel indices, and their inclusive bounding boxes
    (lo, hi: (m, 3) int64), all in one pass (per-component min / max calls cost more than the
    labelling when a re-clustering touches a hundred small clusters)."""
    if len(voxels) == 0:
        return [], np.zeros((0, 3), np.int64), np.zeros((0, 3), np.int64)
    lo = voxels.min(axis=0)
    rel = voxels - lo
    grid = np.zeros(tuple(int(n) for n in rel.max(axis=0) + 1), bool)
    grid[rel[:, 0], rel[:, 1], rel[:, 2]] = True
    labels, _ = ndimage.label(grid, structure=np.ones((3, 3, 3), bool))
    lab = labels[rel[:, 0], rel[:, 1], rel[:, 2]]
    order = np.argsort(lab, kind="stable")
    ordered = voxels[order]
    cuts = np.flatnonzero(np.diff(lab[order])) + 1
    starts = np.concatenate([[0], cuts])
    return (np.split(ordered, cuts), np.minimum.reduceat(ordered, starts, axis=0),
            np.maximum.reduceat(ordered, starts, axis=0))


def _split(voxels: np.ndarray, max_extent_vox: float) -> list[np.ndarray]:
    """Halve along the main PCA axis until every piece's bounding-box extent is within the limit."""
    pieces, out = [voxels], []
    while pieces:
        v = pieces.pop()
        if len(v) < 2 or float(np.max(v.max(axis=0) - v.min(axis=0))) + 1 <= max_extent_vox:
            out.append(v)
            continue
        side = split_side_kernel(v)
        if side.all() or not side.any():
            out.append(v)
            continue
        pieces += [v[side], v[~side]]
    return out


def _pieces(pool: np.ndarray, max_extent_vox: float) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """The clusters of `pool` ((k, 3) frontier voxel indices): its components, those wider than
    `max_extent_vox` split (`_split`), each with its inclusive bounding box (voxels, lo, hi)."""
    comps, los, his = _components(pool)
    fits = (his - los).max(axis=1) + 1 <= max_extent_vox if len(comps) else np.zeros(0, bool)
    out = []
    for n, comp in enumerate(comps):
        if fits[n] or len(comp) < 2:
            out.append((comp, los[n], his[n]))
        else:
            out.extend((p, p.min(axis=0), p.max(axis=0)) for p in _split(comp, max_extent_vox))
    return out


class FrontierTracker:
    """Frontier voxels and clusters of a `VoxelMap`, updated from each `MapUpdate`."""

    def __init__(self, vmap: VoxelMap, min_cluster_voxels: int = 8, max_cluster_extent_m: float = 3.0,
                 exclude_margin_m: float = 0.6) -> None:
        self.vmap = vmap
        self.min_cluster_voxels = int(min_cluster_voxels)
        self.max_cluster_extent_m = float(max_cluster_extent_m)
        self.exclude_margin_vox = int(np.ceil(exclude_margin_m / vmap.resolution_m))
        self._voxels: dict[int, np.ndarray] = {}  # every cluster, small ones too
        self._boxes: dict[int, tuple[np.ndarray, np.ndarray]] = {}
        self._box_ints: dict[int, tuple[int, int, int, int, int, int]] = {}  # _boxes as ints, for tests in Python
        self._cells_of: dict[int, list[tuple[int, int, int]]] = {}  # hash cells each cluster is filed under
        self._info: dict[int, FrontierCluster] = {}  # reported ones (>= min_cluster_voxels)
        self._hash: dict[tuple[int, int, int], set[int]] = {}
        self._excluded: set[int] = set()
        self._pending: list[tuple[np.ndarray, np.ndarray]] = []  # noted change boxes, not yet applied
        self._next_id = 1
        self.last_rechecked_voxels = 0  # voxels whose frontier status the last update re-checked
        self.last_touched_clusters = 0  # clusters the last update re-clustered

    # ------------------------------------------------------------ public
    @property
    def all_clusters(self) -> list[FrontierCluster]:
        """Every reported cluster, excluded ones included, by id."""
        self.flush()
        return [self._info[i] for i in sorted(self._info)]

    @property
    def clusters(self) -> list[FrontierCluster]:
        """The reported clusters that are not excluded, by id."""
        self.flush()
        return [self._info[i] for i in sorted(self._info) if i not in self._excluded]

    @property
    def excluded_ids(self) -> set[int]:
        self.flush()
        return set(self._excluded)

    def exclude(self, cluster_id: int) -> None:
        """Leave this cluster out (PathNotFound) until the map changes within its box + margin."""
        self.flush()
        if cluster_id in self._voxels:
            self._excluded.add(cluster_id)

    def frontier_voxel_indices(self) -> np.ndarray:
        """(k, 3) int64: every frontier voxel the tracker holds (sorted lexicographically)."""
        self.flush()
        if not self._voxels:
            return np.zeros((0, 3), np.int64)
        v = np.concatenate(list(self._voxels.values()))
        return v[np.lexsort((v[:, 2], v[:, 1], v[:, 0]))]

    def note(self, update: MapUpdate) -> None:
        """Record what an insertion changed; the clusters catch up when next read (lazy). Boxes of
        consecutive scans overlap almost entirely, so they are merged while the union costs no more
        than the parts: ten scans 0.2 m apart then cost about one update. Exclusions are re-admitted
        here, against the boxes the clusters had when the map changed."""
        if update.empty:
            return
        self._readmit(update.lo, update.hi)
        lo, hi = self.vmap._clip_box(update.lo - 1, update.hi + 1)
        if np.any(hi < lo):
            return
        self._pending_box(lo, hi)

    def update(self, update: MapUpdate) -> list[FrontierCluster]:
        """Re-check frontier voxels in the update box + 1 voxel; re-cluster the clusters touching it
        (eager: `note` then read the clusters)."""
        self.note(update)
        return self.clusters

    @property
    def pending(self) -> int:
        """Changed boxes noted but not yet applied."""
        return len(self._pending)

    def flush(self) -> None:
        """Apply every pending change box (each read does this first)."""
        while self._pending:
            lo, hi = self._pending.pop(0)
            self._apply_box(lo, hi)

    def _pending_box(self, lo: np.ndarray, hi: np.ndarray) -> None:
        add_merged_box(self._pending, lo, hi)

    def _apply_box(self, lo: np.ndarray, hi: np.ndarray) -> None:
        """Re-check the frontier voxels of the inclusive box [lo, hi] (already grown by one voxel around
        the state changes) and re-cluster the clusters that touch it."""
        fresh = frontier_voxels_in_box(self.vmap, lo, hi)
        touched = self._clusters_touching(lo - 1, hi + 1)
        self.last_rechecked_voxels = int(np.prod(hi - lo + 1))
        self.last_touched_clusters = len(touched)
        kept = []
        l0, l1, l2 = (int(c) for c in lo)
        h0, h1, h2 = (int(c) for c in hi)
        for cid in touched:
            x0, y0, z0, x1, y1, z1 = self._box_ints[cid]
            if l0 <= x0 and l1 <= y0 and l2 <= z0 and x1 <= h0 and y1 <= h1 and z1 <= h2:
                continue  # wholly inside the re-checked box: `fresh` has what is left of it
            v = self._voxels[cid]
            if x1 < l0 or y1 < l1 or z1 < l2 or h0 < x0 or h1 < y0 or h2 < z0:
                kept.append(v)  # only in the one-voxel margin: all of it stays, in the same order
                continue
            outside = np.any((v < lo) | (v > hi), axis=1)
            kept.append(v[outside])
        pool = np.concatenate([fresh, *kept]) if kept else fresh
        self._rebuild(touched, pool)

    def recompute_all(self) -> list[FrontierCluster]:
        """Recompute every frontier voxel and cluster over the known box (reference; grows with the map).
        Ids of overlapping clusters persist; exclusions of vanished clusters are dropped."""
        self._pending.clear()
        lo, hi = self.vmap.known_index_box()
        fresh = frontier_voxels_in_box(self.vmap, lo - 1, hi + 1)
        self._rebuild(list(self._voxels), fresh)
        return self.clusters

    # ----------------------------------------------------------- internals
    def _readmit(self, lo: np.ndarray, hi: np.ndarray) -> None:
        m = self.exclude_margin_vox
        for cid in list(self._excluded):
            box = self._boxes.get(cid)
            if box is None or (np.all(box[0] - m <= hi) and np.all(lo <= box[1] + m)):
                self._excluded.discard(cid)

    @staticmethod
    def _cells(lo: np.ndarray, hi: np.ndarray) -> list[tuple[int, int, int]]:
        """The spatial-hash cells (x, y, z) the inclusive index box [lo, hi] overlaps, x outer, z inner."""
        a0, a1, a2 = (int(c) // _HASH_CELL for c in lo)
        b0, b1, b2 = (int(c) // _HASH_CELL for c in hi)
        return list(product(range(a0, b0 + 1), range(a1, b1 + 1), range(a2, b2 + 1)))

    def _clusters_touching(self, lo: np.ndarray, hi: np.ndarray) -> list[int]:
        found: set[int] = set()
        for cell in self._cells(lo, hi):
            ids = self._hash.get(cell)
            if ids:
                found |= ids
        l0, l1, l2 = (int(c) for c in lo)
        h0, h1, h2 = (int(c) for c in hi)
        out = []
        for c in found:  # box overlap test in plain ints: same answer as np.all on the arrays, no ufuncs
            x0, y0, z0, x1, y1, z1 = self._box_ints[c]
            if x0 <= h0 and y0 <= h1 and z0 <= h2 and l0 <= x1 and l1 <= y1 and l2 <= z1:
                out.append(c)
        return sorted(out)

    def _remove(self, cid: int) -> np.ndarray:
        v = self._voxels.pop(cid)
        self._boxes.pop(cid)
        self._box_ints.pop(cid)
        self._info.pop(cid, None)
        for cell in self._cells_of.pop(cid):
            ids = self._hash.get(cell)
            if ids is not None:
                ids.discard(cid)
                if not ids:
                    del self._hash[cell]
        return v

    def _rebuild(self, old_ids: list[int], pool: np.ndarray) -> None:
        """Replace clusters `old_ids` with the clusters of the voxels in `pool`, keeping ids by overlap."""
        shape = self.vmap.shape
        old_vox = [self._voxels[cid] for cid in old_ids]
        keys, labs = np.zeros(0, np.int64), np.zeros(0, np.int64)
        if old_vox:  # keys and labels of every old voxel in one go (cluster by cluster, as before)
            v = np.concatenate(old_vox)
            keys = (v[:, 0] * shape[1] + v[:, 1]) * shape[2] + v[:, 2]
            labs = np.repeat(np.asarray(old_ids, np.int64), [len(o) for o in old_vox])
        order = np.argsort(keys)
        keys, labs = keys[order], labs[order]
        max_vox = self.max_cluster_extent_m / self.vmap.resolution_m
        boxed = _pieces(pool, max_vox)
        pieces = [p for p, _, _ in boxed]
        assigned: dict[int, int] = {}
        used: set[int] = set()
        if len(keys) and pieces:
            # overlap counts of every (piece, old id) pair at once; greedy by count, then piece, then id
            allv = np.concatenate(pieces)
            piece_of = np.repeat(np.arange(len(pieces), dtype=np.int64), [len(p) for p in pieces])
            k = (allv[:, 0] * shape[1] + allv[:, 1]) * shape[2] + allv[:, 2]
            pos = np.clip(np.searchsorted(keys, k), 0, len(keys) - 1)
            hit = keys[pos] == k
            if hit.any():
                m = int(labs.max()) + 1
                pairs, counts = np.unique(piece_of[hit] * m + labs[pos[hit]], return_counts=True)
                piece_n, old_id = pairs // m, pairs % m
                for j in np.lexsort((old_id, piece_n, -counts)):
                    n, cid = int(piece_n[j]), int(old_id[j])
                    if n not in assigned and cid not in used:
                        assigned[n] = cid
                        used.add(cid)
        for cid in set(old_ids) - used:
            self._excluded.discard(cid)
        unchanged = self._unchanged_small(old_ids, old_vox, boxed, assigned)
        for cid in old_ids:
            if cid not in unchanged:
                self._remove(cid)
        for n, (p, lo, hi) in enumerate(boxed):
            kept_id = assigned.get(n)
            if kept_id is None:
                kept_id = self._next_id
                self._next_id += 1
            elif kept_id in unchanged:
                continue
            self._add(kept_id, p, lo, hi)

    def _unchanged_small(self, old_ids: list[int], old_vox: list[np.ndarray], boxed: list, assigned: dict[int, int]
                         ) -> set[int]:
        """The old ids of the unreported clusters (under `min_cluster_voxels`) that a re-clustering gave
        back voxel for voxel, in the same order: their filing (box, hash cells) would come out the same,
        and with nothing to describe, re-filing them is all a rebuild would do (most of the clusters a
        scan's box touches are such specks)."""
        before = dict(zip(old_ids, old_vox, strict=True))
        out = set()
        for n, cid in assigned.items():
            p, old = boxed[n][0], before[cid]
            if len(p) < self.min_cluster_voxels and p.shape == old.shape and np.array_equal(p, old):
                out.add(cid)
        return out

    def _add(self, cid: int, voxels: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> None:
        """File cluster `cid`: its voxels (k, 3) and inclusive bounding box lo, hi (3,) int64."""
        self._voxels[cid] = voxels
        self._boxes[cid] = (lo, hi)
        self._box_ints[cid] = (int(lo[0]), int(lo[1]), int(lo[2]), int(hi[0]), int(hi[1]), int(hi[2]))
        cells = self._cells(lo, hi)
        self._cells_of[cid] = cells
        for cell in cells:
            self._hash.setdefault(cell, set()).add(cid)
        if len(voxels) >= self.min_cluster_voxels:
            self._info[cid] = self._describe(cid, voxels, lo, hi)

    def _describe(self, cid: int, voxels: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> FrontierCluster:
        vmap = self.vmap
        res = vmap.resolution_m
        d = describe_cluster_kernel(voxels, vmap.shape, vmap._btab, vmap._state)
        evals = np.clip(d[6:9], 0.0, None)
        width = (np.sqrt(12.0 * evals[-1]) + 1.0) * res
        minor = (np.sqrt(12.0 * evals[-2]) + 1.0) * res
        centroid = vmap.origin + (d[3:6] + 0.5) * res
        cvox = np.floor((centroid - vmap.origin) / res).astype(np.int64)
        cap_v = vmap.clearance.cap_voxels
        dist = nearest_state_distance(cvox, cap_v, vmap.shape, vmap._btab, vmap._state, np.int8(OCCUPIED))
        obstacle = min(float(dist) * res, vmap.params.clearance_cap_m)
        return FrontierCluster(cid, voxels, centroid, len(voxels), float(width), d[9:12].copy(), obstacle,
                               float(minor), lo.copy(), hi.copy())


__all__ = ["FrontierCluster", "FrontierTracker", "frontier_voxels_in_box"]
