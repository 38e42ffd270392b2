"""The partial set cover of the oracle: few viewpoints that together see a given share of the target.

Greedy (take the viewpoint that sees the most of what is still unseen, until the goal is met) with lazy
gains: a viewpoint's gain only shrinks as others are taken, so a stale gain from the heap is an upper
bound, and a viewpoint is taken once its fresh gain is still the largest. Greedy is within a factor
H(largest set) of the optimum in theory; `cover_lower_bound` measures how far it is in practice with
the linear-programming relaxation (the figures are in docs/oracle.md).

`CoverCounts` keeps, per target voxel, how many chosen viewpoints see it, so that the tour's local
search (`explorer.oracle.refine`) can ask cheaply whether a viewpoint can be dropped or moved.
"""

from __future__ import annotations

import heapq
import math

import numpy as np
from scipy import sparse
from scipy.optimize import linprog

from explorer.log import get_logger
from explorer.oracle.visibility import VisibilitySets

log = get_logger(__name__)


def goal_count(sets: VisibilitySets, coverage_goal: float) -> int:
    """How many target voxels the cover must see: `coverage_goal` (0..1] of the target, but no more than
    some viewpoint sees at all (what no candidate sees cannot be asked for)."""
    if not 0.0 < coverage_goal <= 1.0:
        raise ValueError(f"coverage goal must be in (0, 1], got {coverage_goal}")
    wanted = math.ceil(coverage_goal * sets.n_targets - 1e-9)
    return min(wanted, int(np.count_nonzero(sets.union())))


class CoverCounts:
    """How many chosen viewpoints see each target voxel: counts (n_targets,) int32; `covered` = how many
    voxels have a count above zero. Viewpoints are given by what they see: (k,) int32 target ordinals,
    each voxel once (as `VisibilitySets.seen` and `Visibility.seen_from` give them)."""

    def __init__(self, n_targets: int, chosen: list[np.ndarray] | tuple[np.ndarray, ...] = ()) -> None:
        self.counts = np.zeros(n_targets, dtype=np.int32)
        for seen in chosen:
            self.counts[seen] += 1
        self.covered = int(np.count_nonzero(self.counts))

    def add(self, seen: np.ndarray) -> None:
        self.covered += int(np.count_nonzero(self.counts[seen] == 0))
        self.counts[seen] += 1

    def remove(self, seen: np.ndarray) -> None:
        self.counts[seen] -= 1
        self.covered -= int(np.count_nonzero(self.counts[seen] == 0))

    def covered_without(self, seen: np.ndarray) -> int:
        """Voxels still seen if the viewpoint that sees `seen` were dropped."""
        return self.covered - int(np.count_nonzero(self.counts[seen] == 1))

    def gain(self, seen: np.ndarray) -> int:
        """Voxels a viewpoint that sees `seen` would add."""
        return int(np.count_nonzero(self.counts[seen] == 0))


def greedy_cover(sets: VisibilitySets, goal: int, already: tuple[int, ...] = ()) -> list[int]:
    """Viewpoints, in the order taken, that with `already` (seen for free: home) see at least `goal`
    target voxels (fewer when even all of them cannot). Deterministic: equal gains are taken in heap order."""
    seen_mask = CoverCounts(sets.n_targets, [sets.seen(v) for v in already]).counts > 0
    total = int(np.count_nonzero(seen_mask))
    heap = [(-int(size), v) for v, size in enumerate(sets.sizes()) if size > 0 and v not in already]
    heapq.heapify(heap)
    chosen: list[int] = []
    while total < goal and heap:
        _, v = heapq.heappop(heap)
        seen = sets.seen(v)
        fresh = int(np.count_nonzero(~seen_mask[seen]))
        if fresh == 0:
            continue
        if heap and fresh < -heap[0][0]:
            heapq.heappush(heap, (-fresh, v))
            continue
        chosen.append(v)
        seen_mask[seen] = True
        total += fresh
    log.debug("greedy cover: %d viewpoints see %d of %d wanted voxels", len(chosen), total, goal)
    return chosen


def cover_lower_bound(sets: VisibilitySets, goal: int, already: tuple[int, ...] = (),
                      time_limit_s: float = 120.0) -> float | None:
    """A lower bound on the number of viewpoints (besides `already`) of any cover of `goal` voxels: the
    optimum of the linear relaxation (x_v in [0, 1] per viewpoint, y_e in [0, 1] per voxel, y_e <= the
    sum of x_v over the viewpoints that see e, sum of y_e >= goal). Voxels seen by the same viewpoints
    are merged into one row with a weight first, which shrinks the problem many times over in tunnels.
    None when HiGHS does not finish within `time_limit_s`. For measuring the greedy cover, not used by
    the oracle itself (it costs seconds to minutes where the cover costs milliseconds)."""
    free = np.zeros(sets.n_targets, dtype=bool)
    for v in already:
        free[sets.seen(v)] = True
    rows = np.repeat(np.arange(sets.n_viewpoints), sets.sizes())
    keep = ~free[sets.indices] & ~np.isin(rows, already)
    incidence = sparse.csr_matrix((np.ones(int(keep.sum()), np.int8), (sets.indices[keep], rows[keep])),
                                  shape=(sets.n_targets, sets.n_viewpoints))
    seen = np.flatnonzero(incidence.getnnz(axis=1) > 0)
    need = goal - int(free.sum())
    if need <= 0:
        return 0.0
    incidence = incidence[seen]
    classes, weights = _merge_identical_rows(incidence)
    n_classes, n_views = classes.shape
    # variables: x (n_views), then y (n_classes); minimise sum x
    cost = np.r_[np.ones(n_views), np.zeros(n_classes)]
    cover_rows = sparse.hstack([-classes, sparse.identity(n_classes, format="csr")], format="csr")
    goal_row = sparse.csr_matrix(np.r_[np.zeros(n_views), -weights.astype(np.float64)][None, :])
    a_ub = sparse.vstack([cover_rows, goal_row], format="csr")
    b_ub = np.r_[np.zeros(n_classes), -float(need)]
    result = linprog(cost, A_ub=a_ub, b_ub=b_ub, bounds=(0.0, 1.0), method="highs",
                     options={"time_limit": float(time_limit_s), "presolve": True})
    if result.status != 0:
        log.info("cover lower bound: HiGHS stopped (%s)", result.message)
        return None
    return float(result.fun)


def _merge_identical_rows(matrix: sparse.csr_matrix) -> tuple[sparse.csr_matrix, np.ndarray]:
    """The distinct rows of a 0/1 CSR matrix and how many times each occurs."""
    matrix.sort_indices()
    keys = [matrix.indices[matrix.indptr[i]:matrix.indptr[i + 1]].tobytes() for i in range(matrix.shape[0])]
    first: dict[bytes, int] = {}
    weights: list[int] = []
    picked: list[int] = []
    for i, key in enumerate(keys):
        slot = first.get(key)
        if slot is None:
            first[key] = len(picked)
            picked.append(i)
            weights.append(1)
        else:
            weights[slot] += 1
    return matrix[picked], np.asarray(weights, dtype=np.int64)
