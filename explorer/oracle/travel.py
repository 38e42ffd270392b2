"""Travel costs of the oracle: shortest paths through the feasible robot centres of the ground truth.

Why a coarse grid: the feasible centres of a 1 km mine are 725,000 voxels at 0.2 m, and the tour needs a
shortest-path search from each of its hundred-odd viewpoints. Cells of `coarsen` x `coarsen` x `coarsen`
voxels (0.4 m at the defaults) are passable when any of their voxels is a feasible centre (as the
planner's geodesic costs coarsen the map), joined to their 26 neighbours by the straight distance
between cell centres, and searched with scipy's Dijkstra: 8 times fewer nodes.

A 26-connected grid overstates a straight run that is not along an axis or a diagonal (by up to about
8 %), so the legs of the final tour are pulled straight (`shortcut_length`): each leg's cell path is
shortened wherever the straight segment between two of its points stays inside the feasible centres.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import sparse
from scipy.sparse.csgraph import dijkstra

from explorer.sim.ground_truth import GroundTruth

_HALF_OFFSETS = np.array([(di, dj, dk) for di in (-1, 0, 1) for dj in (-1, 0, 1) for dk in (-1, 0, 1)
                          if (di, dj, dk) > (0, 0, 0)], dtype=np.int64)  # 13: each neighbour pair once


@dataclass
class TravelGraph:
    """The passable coarse cells as a graph. node_of: (cx, cy, cz) int32 node per cell (-1: blocked);
    cells: (n, 3) int64 cell of each node; graph: (n, n) CSR, metres; cell_m: cell side, metres."""

    truth: GroundTruth
    coarsen: int
    cell_m: float
    node_of: np.ndarray
    cells: np.ndarray
    graph: sparse.csr_matrix

    @property
    def n_nodes(self) -> int:
        return int(len(self.cells))

    def node_at_voxels(self, voxels: np.ndarray) -> np.ndarray:
        """(k,) int64 nodes of the cells holding the (k, 3) voxel indices (-1 where blocked)."""
        cells = np.asarray(voxels, dtype=np.int64).reshape(-1, 3) // self.coarsen
        return self.node_of[cells[:, 0], cells[:, 1], cells[:, 2]].astype(np.int64)

    def cell_centres(self, nodes: np.ndarray) -> np.ndarray:
        """(k, 3) float64 world metres of the centres of the nodes' cells."""
        return self.truth.origin + (self.cells[np.asarray(nodes)] + 0.5) * self.cell_m

    def voxel_in_cell(self, node: int) -> np.ndarray:
        """(3,) int64: the feasible-centre voxel of the node's cell nearest the cell's centre."""
        lo = self.cells[int(node)] * self.coarsen
        hi = np.minimum(lo + self.coarsen, np.array(self.truth.shape))
        block = self.truth.feasible_centres[lo[0]:hi[0], lo[1]:hi[1], lo[2]:hi[2]]
        found = np.argwhere(block)
        middle = (hi - lo) / 2.0 - 0.5
        return lo + found[int(np.argmin(np.linalg.norm(found - middle, axis=1)))]

    def distances(self, sources: np.ndarray) -> np.ndarray:
        """(len(sources), n_nodes) float32 metres from each source node to every node (inf: unreachable)."""
        src = np.asarray(sources, dtype=np.int64).reshape(-1)
        if len(src) == 0:
            return np.zeros((0, self.n_nodes), dtype=np.float32)
        return dijkstra(self.graph, directed=False, indices=src).astype(np.float32)

    def paths(self, source: int, targets: np.ndarray) -> list[np.ndarray]:
        """The node sequences of shortest paths from `source` to each target node (source first)."""
        _, pred = dijkstra(self.graph, directed=False, indices=int(source), return_predecessors=True)
        out = []
        for t in np.asarray(targets, dtype=np.int64).reshape(-1):
            seq = [int(t)]
            while seq[-1] != source and pred[seq[-1]] >= 0:
                seq.append(int(pred[seq[-1]]))
            out.append(np.asarray(seq[::-1], dtype=np.int64))
        return out


def build_travel_graph(truth: GroundTruth, coarsen: int) -> TravelGraph:
    """The coarse travel graph over `truth.feasible_centres` (see the module docstring)."""
    if coarsen < 1:
        raise ValueError(f"coarsen must be >= 1, got {coarsen}")
    fine = truth.feasible_centres
    padded = np.pad(fine, [(0, (-n) % coarsen) for n in fine.shape])
    nx, ny, nz = (n // coarsen for n in padded.shape)
    passable = padded.reshape(nx, coarsen, ny, coarsen, nz, coarsen).any(axis=(1, 3, 5))
    cells = np.argwhere(passable)
    node_of = np.full(passable.shape, -1, dtype=np.int32)
    node_of[tuple(cells.T)] = np.arange(len(cells), dtype=np.int32)
    cell_m = float(truth.resolution_m) * coarsen
    src_all, dst_all, w_all = [], [], []
    shape = np.array(passable.shape)
    for off in _HALF_OFFSETS:
        nb = cells + off
        ok = np.all((nb >= 0) & (nb < shape), axis=1)
        dst = np.full(len(cells), -1, dtype=np.int64)
        dst[ok] = node_of[nb[ok, 0], nb[ok, 1], nb[ok, 2]]
        keep = dst >= 0
        src_all.append(np.flatnonzero(keep))
        dst_all.append(dst[keep])
        w_all.append(np.full(int(keep.sum()), cell_m * float(np.linalg.norm(off))))
    src = np.concatenate(src_all) if src_all else np.zeros(0, np.int64)
    dst = np.concatenate(dst_all) if dst_all else np.zeros(0, np.int64)
    weights = np.concatenate(w_all) if w_all else np.zeros(0)
    graph = sparse.csr_matrix((weights, (src, dst)), shape=(len(cells), len(cells)))
    return TravelGraph(truth=truth, coarsen=coarsen, cell_m=cell_m, node_of=node_of, cells=cells, graph=graph)


def segment_clear(truth: GroundTruth, a: np.ndarray, b: np.ndarray) -> bool:
    """Whether the straight segment a -> b (world metres) stays inside the feasible robot centres,
    sampled every half voxel."""
    length = float(np.linalg.norm(b - a))
    n = max(2, int(np.ceil(length / (0.5 * truth.resolution_m))) + 1)
    points = a + (b - a) * np.linspace(0.0, 1.0, n)[:, None]
    idx = np.floor((points - truth.origin) / truth.resolution_m).astype(np.int64)
    inside = np.all((idx >= 0) & (idx < np.array(truth.shape)), axis=1)
    if not inside.all():
        return False
    return bool(truth.feasible_centres[idx[:, 0], idx[:, 1], idx[:, 2]].all())


def shortcut_path(truth: GroundTruth, points: np.ndarray) -> np.ndarray:
    """(m, 3) the polyline `points` (k, 3) pulled straight: from each kept point, on to the last point
    that the straight segment reaches without leaving the feasible centres (at least the next one)."""
    pts = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    if len(pts) <= 2:
        return pts
    kept = [0]
    anchor = 0
    j = 1
    while j < len(pts) - 1:
        if segment_clear(truth, pts[anchor], pts[j + 1]):
            j += 1
            continue
        kept.append(j)
        anchor = j
        j += 1
    kept.append(len(pts) - 1)
    return pts[kept]


def polyline_length(points: np.ndarray) -> float:
    """Metres along the (k, 3) polyline."""
    pts = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    return float(np.linalg.norm(np.diff(pts, axis=0), axis=1).sum()) if len(pts) > 1 else 0.0
