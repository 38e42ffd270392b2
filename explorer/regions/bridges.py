"""Bridges: connections between regions that the coarse segmentation grid cannot see.

A squeeze narrower than a coarse voxel (0.4 m) may have no coarse voxel that is mostly free, so the
regions on either side come out disconnected although the fine map has free voxels all through it.
For each group of regions that is disconnected from the largest group, the fine free voxels under
no region (the gaps) are walked from the group for `reach_m`; where the walk meets another region,
the two are connected by an entrance whose width is twice the largest clearance at the narrower end
of the walk (a squeeze: of the order of the fine voxels that are free in it).
"""

from __future__ import annotations

from dataclasses import dataclass

import networkx as nx
import numpy as np
from scipy import ndimage

from explorer.mapping import FREE
from explorer.regions.grids import clearance_grid
from explorer.regions.labels import upsample_labels

_CONN26 = np.ones((3, 3, 3), bool)


@dataclass
class Bridge:
    """Labels `a` (the disconnected side) and `b` joined through fine free voxels; `index` (3,) fine
    voxel coordinates (of the fine box) of its mouth at `b`; `width_m` twice the clearance there."""

    a: int
    b: int
    index: np.ndarray
    width_m: float


def find_bridges(labels: np.ndarray, pairs: list[tuple[int, int]], fine: np.ndarray, factor: int,
                 resolution_m: float, reach_m: float = 1.2, max_groups: int = 8) -> list[Bridge]:
    """Bridges from the groups of labels (connected by `pairs`) other than the largest to the rest.

    labels: coarse (nx, ny, nz) int32; fine: the fine states of the same box (`factor` times finer,
    voxels of `resolution_m`)."""
    n = int(labels.max())
    if n < 2:
        return []
    graph = nx.Graph()
    graph.add_nodes_from(range(1, n + 1))
    graph.add_edges_from(pairs)
    sizes = np.bincount(labels.ravel(), minlength=n + 1)
    groups = sorted(nx.connected_components(graph), key=lambda g: -int(sizes[list(g)].sum()))
    if len(groups) < 2:
        return []
    objs = ndimage.find_objects(labels, max_label=n)
    steps = int(np.ceil(reach_m / resolution_m))
    out: list[Bridge] = []
    for group in groups[1:max_groups + 1]:
        sl = [objs[k - 1] for k in group if objs[k - 1] is not None]
        if not sl:
            continue
        lo = np.maximum(np.min([[s.start for s in x] for x in sl], axis=0) * factor - steps, 0)
        hi = np.minimum(np.max([[s.stop for s in x] for x in sl], axis=0) * factor + steps, fine.shape)
        win = tuple(slice(int(a), int(b)) for a, b in zip(lo, hi, strict=True))
        out += _bridges_of(group, upsample_labels(labels, factor, win), fine[win], lo, steps, resolution_m)
    return out


def _bridges_of(group, up, states, lo, steps, resolution_m) -> list[Bridge]:
    inside = np.isin(up, list(group))
    gap = (states == FREE) & (up == 0)
    reached = ndimage.binary_dilation(inside, structure=_CONN26, iterations=steps, mask=gap | inside) & ~inside
    if not reached.any():
        return []
    others = (up > 0) & ~inside
    touch = ndimage.binary_dilation(reached, structure=_CONN26) & others
    targets = [int(t) for t in np.unique(up[touch])]
    if not targets:
        return []
    clear = clearance_grid(states, resolution_m)
    pieces, _ = ndimage.label(reached, structure=_CONN26)
    next_to_inside = ndimage.binary_dilation(inside, structure=_CONN26)
    out = []
    for t in targets:
        mouth = reached & ndimage.binary_dilation(up == t, structure=_CONN26)
        path = np.isin(pieces, np.unique(pieces[mouth]))  # the gap pieces that reach this region
        start = path & next_to_inside
        if not mouth.any() or not start.any():
            continue
        near_a = ndimage.binary_dilation(path, structure=_CONN26) & inside
        a = int(np.bincount(up[near_a]).argmax())
        width = 2.0 * min(float(clear[mouth].max()), float(clear[start].max()))
        cells = np.argwhere(mouth)
        best = cells[np.argmax(clear[tuple(cells.T)])]
        out.append(Bridge(a, t, best + lo, width))
    return out
