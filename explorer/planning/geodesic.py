"""Path costs through known free space: how far the drone must fly between two points, as far as the
map knows (CheckPower's way home; the reasoner's fMinDist/fMinCost between regions).

One Dijkstra from a source over the valid voxels (known free, clearance >= the planner's requirement)
gives the cost to every target at once (`GeodesicField`). The grid may be coarsened by an integer
factor for large maps: a coarse cell is passable when any of its fine voxels is valid, which slightly
underestimates costs in narrow places (CheckPower's reserve covers that). Points that are not on a
passable voxel (a frontier, a region centroid near a wall) are joined to the passable voxels within
`snap_radius_m` by their straight-line offset.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from explorer.common.clock import compute_time
from explorer.log import get_logger
from explorer.planning.grid_dijkstra import ball_offsets, grid_dijkstra
from explorer.planning.validity import ValidityChecker

log = get_logger(__name__)


class GeodesicField:
    """Distances (metres) from `source` (3,) through the valid voxels of the map as it is now.

    validity: the planner's ValidityChecker (gives the map and the clearance requirement).
    coarsen:  integer factor >= 1 applied to the voxel grid.
    max_distance_m: stop the search beyond this cost (inf: the whole known space).
    """

    def __init__(self, validity: ValidityChecker, source: np.ndarray, coarsen: int = 1,
                 snap_radius_m: float = 1.0, max_distance_m: float = np.inf) -> None:
        t0 = compute_time()
        self.validity = validity
        vmap = validity.vmap
        self.source = np.asarray(source, dtype=np.float64).reshape(3).copy()
        self.coarsen = max(int(coarsen), 1)
        self.snap_radius_m = float(snap_radius_m)
        self.cell_m = float(vmap.resolution_m) * self.coarsen
        lo, hi = vmap.known_index_box()
        self.empty = bool(np.any(np.asarray(hi) < np.asarray(lo)))
        if self.empty:
            self.corner = np.asarray(vmap.origin, dtype=np.float64).copy()
            self.passable = np.zeros((1, 1, 1), bool)
            self.distance = np.full((1, 1, 1), np.inf)
        else:
            snap = validity.snapshot()  # shared with the planner: no second gather of the map
            self.passable = _coarsen_any(snap.mask, self.coarsen)
            self.corner = snap.corner.copy()
            seeds, seed_dist = self._snap(self.source[None])[0]
            self.distance = grid_dijkstra(self.passable, seeds, seed_dist, self.cell_m, max_distance_m)
        self.compute_time_s = compute_time() - t0
        log.debug("geodesic field from %s: %s cells, %.1f ms", np.round(self.source, 2).tolist(),
                  self.passable.shape, 1e3 * self.compute_time_s)

    def _cell_centres(self, cells: np.ndarray) -> np.ndarray:
        return self.corner + (cells + 0.5) * self.cell_m

    def _snap(self, points: np.ndarray) -> list[tuple[np.ndarray, np.ndarray]]:
        """Per point: the passable cells within the snap radius (or its own cell) and their offsets."""
        shape = np.array(self.passable.shape)
        ball = ball_offsets(int(np.ceil(self.snap_radius_m / self.cell_m)))
        out = []
        for p in np.atleast_2d(points):
            cell = np.floor((p - self.corner) / self.cell_m).astype(np.int64)
            cand = cell + ball
            inside = np.all((cand >= 0) & (cand < shape), axis=1)
            cand = cand[inside]
            cand = cand[self.passable[cand[:, 0], cand[:, 1], cand[:, 2]]]
            offset = np.linalg.norm(self._cell_centres(cand) - p, axis=1)
            out.append((cand, offset))
        return out

    def distance_at(self, points: np.ndarray) -> np.ndarray:
        """(n,) float64 metres from the source to each of the (n, 3) points; inf where unreachable."""
        pts = np.atleast_2d(np.asarray(points, dtype=np.float64))
        if self.empty:
            return np.full(len(pts), np.inf)
        result = np.full(len(pts), np.inf)
        for n, (cells, offset) in enumerate(self._snap(pts)):
            if len(cells):
                result[n] = float(np.min(self.distance[cells[:, 0], cells[:, 1], cells[:, 2]] + offset))
        return result

    def way_to_source(self, point: np.ndarray) -> np.ndarray:
        """(k, 3) metres: the cell centres of the field's shortest way from `point` (3,) to the source,
        starting at the point's best snapped cell (steepest descent of the distances, which strictly
        fall along it); empty (0, 3) when the point is not connected. The way CheckPower priced, so a
        drone that follows it home spends what CheckPower set aside."""
        if self.empty:
            return np.zeros((0, 3))
        cells, offset = self._snap(np.asarray(point, dtype=np.float64)[None])[0]
        if not len(cells):
            return np.zeros((0, 3))
        at = self.distance[cells[:, 0], cells[:, 1], cells[:, 2]] + offset
        if not np.isfinite(at.min()):
            return np.zeros((0, 3))
        cell = cells[int(np.argmin(at))]
        shape = np.array(self.distance.shape)
        steps = np.array([(i, j, k) for i in (-1, 0, 1) for j in (-1, 0, 1) for k in (-1, 0, 1)
                          if (i, j, k) != (0, 0, 0)], dtype=np.int64)
        way = [cell]
        while True:
            near = cell + steps
            near = near[np.all((near >= 0) & (near < shape), axis=1)]
            dist = self.distance[near[:, 0], near[:, 1], near[:, 2]]
            best = int(np.argmin(dist))
            if not dist[best] < self.distance[tuple(cell)]:
                break  # a seed cell: the source is at most the snap radius away
            cell = near[best]
            way.append(cell)
        return self._cell_centres(np.array(way, dtype=np.int64))


def _coarsen_any(mask: np.ndarray, factor: int) -> np.ndarray:
    """(ceil(nx/f), ceil(ny/f), ceil(nz/f)) bool: a cell is True when any of its voxels is. Always a new
    array (the planner's snapshot mask it is given changes in place).

    Compiled, axis by axis: numpy's pad + six-axis reshape + `any` took about 12 ms on a
    mine-sized snapshot, most of a CheckPower's way-home field."""
    if factor == 1:
        return np.array(mask, dtype=np.bool_, order="C")
    out = np.zeros(tuple(-(-n // factor) for n in mask.shape), dtype=np.bool_)
    _coarsen_any_kernel(np.ascontiguousarray(mask, dtype=np.bool_), factor, out)
    return out


@njit(cache=True, nogil=True)
def _coarsen_any_kernel(mask, factor, out):  # pragma: no cover - compiled
    """OR `mask` into `out` one axis at a time (x, then y, then z), as bytes: the first two passes run
    over whole contiguous rows (vectorised), the last over a quarter of the data at factor 2."""
    nx, ny, nz = mask.shape
    mx, my, _ = out.shape
    src = mask.view(np.uint8).reshape(nx, ny * nz)
    rows = np.zeros((mx, ny * nz), np.uint8)
    for i in range(nx):
        r = rows[i // factor]
        s = src[i]
        for q in range(ny * nz):
            r[q] |= s[q]
    rows3 = rows.reshape(mx, ny, nz)
    cols = np.zeros((mx, my, nz), np.uint8)
    for a in range(mx):
        for j in range(ny):
            c = cols[a, j // factor]
            s = rows3[a, j]
            for k in range(nz):
                c[k] |= s[k]
    dst = out.view(np.uint8)
    for a in range(mx):
        for b in range(my):
            for k in range(nz):
                dst[a, b, k // factor] |= cols[a, b, k]


def path_costs(validity: ValidityChecker, source: np.ndarray, targets: np.ndarray, coarsen: int = 1,
               snap_radius_m: float = 1.0) -> np.ndarray:
    """(n,) metres from `source` (3,) to each of `targets` (n, 3) through known free space (inf: none)."""
    return GeodesicField(validity, source, coarsen, snap_radius_m).distance_at(targets)


def cost_matrix(validity: ValidityChecker, points: np.ndarray, coarsen: int = 1,
                snap_radius_m: float = 1.0) -> np.ndarray:
    """(n, n) symmetric metres between the (n, 3) points (one Dijkstra per point; inf: not connected).

    For region-to-region costs (fMinDist/fMinCost): pass the region seeds or entrance positions.
    """
    pts = np.atleast_2d(np.asarray(points, dtype=np.float64))
    n = len(pts)
    costs = np.zeros((n, n))
    for i in range(n):
        if i + 1 < n:
            field = GeodesicField(validity, pts[i], coarsen, snap_radius_m)
            costs[i, i + 1:] = field.distance_at(pts[i + 1:])
    iu = np.triu_indices(n, 1)
    costs[(iu[1], iu[0])] = costs[iu]
    return costs
