"""Local search that makes the oracle's tour shorter while its viewpoints still see the coverage goal.

Why: the set cover counts viewpoints, not metres. In a dead end it may take the viewpoint in the middle
(it sees the most), where one nearer the entrance sees enough and saves metres there and back; and the
lattice of candidates places a viewpoint only to within a cell. With the tour's order fixed, each
viewpoint v between its neighbours p and q in turn is
- dropped, when the others still see the goal without it (saves d(p,v) + d(v,q) - d(p,q));
- else relocated: replaced by the lattice candidate w, inserted wherever in the tour it costs least,
  that saves most among those that keep the goal (tried in order of saving, at most `max_tries`);
  the same for two neighbours replaced by one candidate (a merge);
- else slid along the way that its paths to p and to q share (out of a dead end, towards a junction):
  to the farthest travel cell along it, found by bisection, from which the goal is still seen (what a
  slid viewpoint sees is cast anew there).
A change must save more than `min_gain_m`. Then the tour is solved again over the new viewpoints (the
new order kept only when shorter), for at most `rounds` rounds or until a round changes nothing. Every
accepted change shortens the tour, so the search ends.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from explorer.log import get_logger
from explorer.oracle.cover import CoverCounts
from explorer.oracle.tour import solve_tour, tour_cost
from explorer.oracle.travel import TravelGraph
from explorer.oracle.viewpoints import voxel_centres
from explorer.oracle.visibility import Visibility, VisibilitySets

log = get_logger(__name__)


@dataclass(frozen=True)
class RefineParams:
    """rounds: passes over the tour (each ends with a re-solved order); max_tries: lattice candidates
    tried per move, best saving first; min_gain_m: least saving of a change, metres."""

    rounds: int = 4
    max_tries: int = 128
    min_gain_m: float = 0.05


class TourSearch:
    """The viewpoints the search knows and the travel costs between them.

    Viewpoint ids: 0 = home, 1 .. n-1 the lattice candidates of `sets`, then the points slides added.
    points: (3,) world metres; nodes: travel-graph node of each; seen: (k,) int32 target ordinals;
    rows: distances (n_nodes,) float32 from the viewpoints searched from so far (filled on demand)."""

    def __init__(self, sets: VisibilitySets, vis: Visibility, graph: TravelGraph, points: np.ndarray,
                 voxels: np.ndarray) -> None:
        self.vis = vis
        self.graph = graph
        self.points = [np.asarray(p, dtype=np.float64) for p in points]
        self.seen = [sets.seen(v) for v in range(sets.n_viewpoints)]
        self.lattice_nodes = graph.node_at_voxels(voxels)
        self.nodes = [int(n) for n in self.lattice_nodes]
        self.rows: dict[int, np.ndarray] = {}
        self.n_targets = sets.n_targets
        self._seen_at_node: dict[int, np.ndarray] = {}

    def add_viewpoint(self, point: np.ndarray, node: int, seen: np.ndarray) -> int:
        self.points.append(np.asarray(point, dtype=np.float64))
        self.nodes.append(int(node))
        self.seen.append(seen)
        return len(self.points) - 1

    def fill(self, viewpoints: list[int]) -> None:
        """Search from every viewpoint of the list that has no row yet, in one call."""
        todo = sorted({int(v) for v in viewpoints} - set(self.rows))
        if todo:
            for v, r in zip(todo, self.graph.distances(np.array([self.nodes[v] for v in todo])), strict=True):
                self.rows[v] = r

    def between(self, a: int, b: int) -> float:
        self.fill([a])
        return float(self.rows[a][self.nodes[b]])

    def matrix(self, members: list[int]) -> np.ndarray:
        """(k, k) float64 metres between the members (symmetric, inf: no path)."""
        self.fill(members)
        idx = np.array([self.nodes[v] for v in members])
        m = np.stack([self.rows[v][idx] for v in members]).astype(np.float64)
        return np.minimum(m, m.T)

    def length(self, order: list[int]) -> float:
        return tour_cost(self.matrix(order), list(range(len(order))))

    def reorder(self, order: list[int], time_limit_s: float | None = None) -> list[int]:
        """`order` re-solved (quick, or guided local search for `time_limit_s`), kept if not shorter."""
        solved = solve_tour(self.matrix(order), time_limit_s or 1.0, quick=time_limit_s is None)
        new = [order[i] for i in solved]
        return new if self.length(new) < self.length(order) - 1e-6 else order

    def seen_in_cell(self, node: int) -> tuple[np.ndarray, np.ndarray]:
        """A viewpoint in travel cell `node`: the feasible centre nearest the cell's centre, and what it sees."""
        voxel = self.graph.voxel_in_cell(node)
        point = voxel_centres(self.graph.truth, voxel[None])[0]
        if node not in self._seen_at_node:
            self._seen_at_node[node] = self.vis.seen_from(point)
        return point, self._seen_at_node[node]


def insertion_cover(search: TourSearch, goal: int, floor_m: float = 1.0) -> list[int]:
    """A tour order [0, ...] built by insertion until its viewpoints see `goal` target voxels: each
    step inserts the lattice candidate with the most unseen voxels per metre of detour (its cheapest
    insertion into the tour so far, plus `floor_m` so that candidates on the way rank by what they add).
    Gains only shrink as the tour grows, so a stale gain over a fresh detour bounds a candidate's ratio
    from above and is refreshed only when it comes first (lazy evaluation)."""
    n = len(search.lattice_nodes)
    counts = CoverCounts(search.n_targets, [search.seen[0]])
    stale = np.array([len(search.seen[w]) for w in range(n)], dtype=np.float64)
    stale[0] = 0.0
    order = [0]
    while counts.covered < goal:
        search.fill(order)
        rows = np.stack([search.rows[a][search.lattice_nodes] for a in order]).astype(np.float64)
        nxt = np.roll(np.arange(len(order)), -1)
        edge = np.array([search.between(order[j], order[nxt[j]]) for j in range(len(order))])
        insertion = rows + rows[nxt] - edge[:, None]
        where = np.argmin(insertion, axis=0)
        detour = np.maximum(insertion[where, np.arange(n)], 0.0) + floor_m
        while True:
            ratio = stale / detour
            w = int(np.argmax(ratio))
            if ratio[w] <= 0:
                return order  # nothing left that adds anything
            stale[w] = counts.gain(search.seen[w])
            ratio_w = stale[w] / detour[w]
            ratio[w] = -1.0
            if ratio_w >= ratio.max():
                break
        if stale[w] <= 0:
            continue
        counts.add(search.seen[w])
        stale[w] = 0.0
        j = int(where[w])
        order = order[:j + 1] + [w] + order[j + 1:]
    return order


def improve_tour(search: TourSearch, members: list[int], goal: int, params: RefineParams) -> list[int]:
    """A shorter tour order [0 (home), ...] over viewpoints that still see `goal` target voxels;
    `members`: [0] + the viewpoints of a cover, in any order (it is solved first)."""
    counts = CoverCounts(search.n_targets, [search.seen[v] for v in members])
    order = search.reorder(list(members), None)
    for _ in range(max(0, params.rounds)):
        before = search.length(order)
        changed = _moves_pass(search, counts, order, goal, params)
        changed = _slides_pass(search, counts, order, goal, params) or changed
        if not changed:
            break
        order = search.reorder(order)
        log.debug("tour local search: %.1f m -> %.1f m over %d viewpoints", before, search.length(order),
                  len(order) - 1)
    return order


def _moves_pass(search: TourSearch, counts: CoverCounts, order: list[int], goal: int, params: RefineParams) -> bool:
    """Drop, relocate or merge the viewpoints of `order` (in place; home at 0 stays); whether anything
    changed. Relocating takes one viewpoint out and puts a lattice candidate in wherever it is cheapest
    to insert; merging does so for two neighbours at once."""
    changed = False
    for v in list(order[1:]):
        if v not in order:
            continue
        changed = _drop_or_relocate(search, counts, order, [v], goal, params) or changed
    for v in list(order[1:]):
        i = order.index(v) if v in order else -1
        if i < 1 or i + 1 >= len(order):
            continue
        changed = _drop_or_relocate(search, counts, order, [v, order[i + 1]], goal, params) or changed
    return changed


def _drop_or_relocate(search: TourSearch, counts: CoverCounts, order: list[int], out: list[int], goal: int,
                      params: RefineParams) -> bool:
    """Take the consecutive viewpoints `out` of `order` and put back at most one lattice candidate,
    when the goal stays seen and the tour gets shorter by more than `min_gain_m` (in place)."""
    i = order.index(out[0])
    p, q = order[i - 1], order[(i + len(out)) % len(order)]
    search.fill(order)
    chain = [p, *out, q]
    removal = sum(search.between(a, b) for a, b in zip(chain[:-1], chain[1:], strict=True)) - search.between(p, q)
    for v in out:
        counts.remove(search.seen[v])
    rest = order[:i] + order[i + len(out):]
    if len(out) == 1 and counts.covered >= goal and removal >= 0:
        order[:] = rest
        return True
    rows = np.stack([search.rows[a][search.lattice_nodes] for a in rest])  # (k, n_lattice)
    nxt = np.roll(np.arange(len(rest)), -1)
    edge = np.array([search.between(rest[j], rest[nxt[j]]) for j in range(len(rest))])
    insertion = rows + rows[nxt] - edge[:, None]  # (k edges, n_lattice): put w between rest[j] and rest[j+1]
    where = np.argmin(insertion, axis=0)
    saving = removal - insertion[where, np.arange(insertion.shape[1])].astype(np.float64)
    saving[[m for m in order if m < len(search.lattice_nodes)]] = -np.inf  # members stay where they are
    best = np.argsort(-saving, kind="stable")[:params.max_tries]
    best = best[saving[best] > params.min_gain_m]
    moved = next((int(w) for w in best if counts.covered + counts.gain(search.seen[int(w)]) >= goal), None)
    if moved is None:
        for v in out:
            counts.add(search.seen[v])
        return False
    counts.add(search.seen[moved])
    j = int(where[moved])
    order[:] = rest[:j + 1] + [moved] + rest[j + 1:]
    return True


def _slides_pass(search: TourSearch, counts: CoverCounts, order: list[int], goal: int, params: RefineParams) -> bool:
    """Slide each viewpoint of `order` along the way its paths to both neighbours share (in place)."""
    changed = False
    for i in range(1, len(order)):
        v, p, q = order[i], order[i - 1], order[(i + 1) % len(order)]
        to_p, to_q = search.graph.paths(search.nodes[v], np.array([search.nodes[p], search.nodes[q]]))
        shared = 0
        while shared + 1 < min(len(to_p), len(to_q)) and to_p[shared + 1] == to_q[shared + 1]:
            shared += 1
        if shared == 0:
            continue
        way = to_p[1:shared + 1]  # travel cells from next to v out to where the two paths part
        counts.remove(search.seen[v])
        lo, hi = -1, len(way) - 1
        while lo < hi:  # the farthest cell along the way that still sees the goal (bisection)
            mid = (lo + hi + 1) // 2
            _, seen = search.seen_in_cell(int(way[mid]))
            if counts.covered + counts.gain(seen) >= goal:
                lo = mid
            else:
                hi = mid - 1
        accepted = None
        if lo >= 0:
            search.fill([p, q])
            node = int(way[lo])
            saving = (search.between(p, v) + search.between(v, q)
                      - float(search.rows[p][node]) - float(search.rows[q][node]))
            if saving > params.min_gain_m:
                point, seen = search.seen_in_cell(node)
                accepted = search.add_viewpoint(point, node, seen)
        counts.add(search.seen[v if accepted is None else accepted])
        if accepted is not None:
            order[i] = accepted
            changed = True
    return changed
