"""The entrances between regions (the constrictions the paper's fSize measures), rebuilt at every
tracker update from the new segmentation.

An entrance joins two regions whose labels touch (one per pair: the widest of their interfaces), two
regions the coarse grid left apart but the fine map joins (a bridge, bridges.py), or an unexplored
region and the region it was seen from. The width of an interface is measured on the fine map: twice
the clearance at the narrowest cross-section within `width_search_m` of it, on either side
(`grids.narrowest_width`), and reused from the previous update where the interface has not moved and
no fine voxel changed within reach (`EntranceWidths`).
"""

from __future__ import annotations

import numpy as np

from explorer.regions.bridges import find_bridges
from explorer.regions.changes import ChangeMap
from explorer.regions.graph import RegionGraph
from explorer.regions.grids import clearance_grid, narrowest_width, window_around
from explorer.regions.labels import upsample_labels
from explorer.regions.segment import Segmentation
from explorer.regions.types import Entrance


def fine_clearance(fine: np.ndarray, win: tuple, centre: np.ndarray, search_m: float,
                   resolution_m: float) -> np.ndarray:
    """Distance to the nearest occupied voxel (metres) over the window `win` of `fine`, from an EDT
    over a window large enough (the clearance cap beyond) not to see its own edges."""
    big = window_around(centre, search_m + 2.0, resolution_m, fine.shape)
    inner = tuple(slice(w.start - g.start, w.stop - g.start) for w, g in zip(win, big, strict=True))
    return clearance_grid(fine[big], resolution_m)[inner]


class EntranceWidths:
    """Entrance widths of one tracker update, each reused from the previous update when its interface
    has not moved and no fine voxel changed within its reach (`changes`, the tracker's ChangeMap,
    updated before; `reuse` False: always measured). `start` before an update, `finish` after."""

    def __init__(self, changes: ChangeMap, resolution_m: float, coarse_factor: int, search_m: float,
                 reuse: bool) -> None:
        self.changes = changes
        self.resolution_m = resolution_m
        self.coarse_factor = coarse_factor
        self.search_m = search_m
        self.reuse = reuse
        self._cache: dict[frozenset[str], tuple[np.ndarray, float]] = {}
        self._seen: dict[frozenset[str], tuple[np.ndarray, float]] = {}

    def start(self) -> None:
        self._seen = {}

    def finish(self) -> None:
        self._cache = self._seen

    def width(self, pair: frozenset[str], centre: np.ndarray, lo: np.ndarray, labels: np.ndarray, a: int, b: int,
              fine: np.ndarray) -> float:
        """Width (metres) of the interface of labels `a` and `b` (of the coarse `labels`) between the
        regions `pair`, at `centre` (fine-voxel coordinates of the box `fine`, whose [0, 0, 0] is map
        index `lo`). A pair's widest interface is what the next update may reuse."""
        search, res = self.search_m, self.resolution_m
        width = self._cached(pair, centre, search + 2.0)  # the width sees the map this far (its clearance window)
        if width is None:
            win = window_around(centre, search + 0.5, res, fine.shape)
            clear = fine_clearance(fine, win, centre, search, res)
            up = upsample_labels(labels, self.coarse_factor, win)
            sa, sb = up == a, up == b
            width = min(narrowest_width(clear, sa, sb, res, search),
                        narrowest_width(clear, sb, sa, res, search))
        seen = self._seen
        seen[pair] = (centre + lo, width) if pair not in seen or seen[pair][1] < width else seen[pair]
        return width

    def _cached(self, pair: frozenset[str], centre: np.ndarray, reach_m: float) -> float | None:
        """The width measured last time at this interface, when it has not moved and no map voxel
        changed within `reach_m` of it (the window its clearance is computed on)."""
        if not self.reuse or pair not in self._cache:
            return None
        where, width = self._cache[pair]
        moved = np.abs(where - (centre + self.changes.lo)).max() > self.coarse_factor
        if moved:
            return None
        win = window_around(centre, reach_m, self.resolution_m, self.changes.current.shape)
        return width if self.changes.unchanged(win) else None


def rebuild_entrances(graph: RegionGraph, seg: Segmentation, fine: np.ndarray, lo: np.ndarray,
                      origin: np.ndarray, widths: EntranceWidths) -> None:
    """The entrances and connections of `graph` from the segmentation `seg` of the fine states `fine`
    (whose [0, 0, 0] is map index `lo`; `origin` (3,) metres: the map's), its labels already given
    region ids; and each region's `entrance_ids` from them (appended: the caller cleared them)."""
    f = widths.coarse_factor
    res = widths.resolution_m
    keep: dict[str, Entrance] = {}
    graph.connections = set()
    widths.start()
    for e in seg.entrances:
        ra, rb = graph.label_ids[e.a], graph.label_ids[e.b]
        if ra == rb:
            continue
        pair = frozenset((ra, rb))
        centre = (e.index + 0.5) * f - 0.5  # fine-voxel coordinates of the interface centre
        width = widths.width(pair, centre, lo, seg.labels, e.a, e.b, fine)
        eid = graph.entrance_id_of(pair)
        if eid in keep and keep[eid].width_m >= width:
            continue
        keep[eid] = Entrance(eid, origin + (lo + centre + 0.5) * res, width, (ra, rb))
        graph.connections.add(pair)
    widths.finish()
    pairs = [(e.a, e.b) for e in seg.entrances]
    for br in find_bridges(seg.labels, pairs, fine, f, res):
        ra, rb = graph.label_ids[br.a], graph.label_ids[br.b]
        pair = frozenset((ra, rb))
        if ra == rb or pair in graph.connections:
            continue
        eid = graph.entrance_id_of(pair)
        keep[eid] = Entrance(eid, origin + (lo + br.index + 0.5) * res, br.width_m, (ra, rb))
        graph.connections.add(pair)
    for ph in graph.placeholders.values():
        keep[ph.entrance_id] = Entrance(ph.entrance_id, ph.opening.position, ph.opening.width_m,
                                        (ph.parent, ph.id))
        graph.connections.add(frozenset((ph.parent, ph.id)))
    graph.entrances = keep
    for ent in keep.values():
        for rid in ent.regions:
            if rid in graph.regions:
                graph.regions[rid].entrance_ids.append(ent.id)
