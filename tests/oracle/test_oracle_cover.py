"""The oracle's partial set cover: greedy with lazy gains, its counts, and the LP bound it is measured by."""

from __future__ import annotations

import numpy as np
import pytest

from explorer.oracle.cover import CoverCounts, cover_lower_bound, goal_count, greedy_cover
from explorer.oracle.visibility import VisibilitySets


def sets_of(members: list[list[int]], n_targets: int) -> VisibilitySets:
    """A VisibilitySets from explicit lists (viewpoint v sees members[v])."""
    indptr = np.r_[0, np.cumsum([len(m) for m in members])].astype(np.int64)
    indices = np.concatenate([np.sort(np.asarray(m, dtype=np.int32)) for m in members])
    return VisibilitySets(indptr=indptr, indices=indices, n_targets=n_targets)


# Home (0) sees 0-1; a row of twelve voxels 0..11 otherwise: viewpoint 1 sees 0-5, 2 sees 6-11, the
# others smaller overlapping pieces. The best full cover besides home is {1, 2}.
ROW = sets_of([[0, 1], [0, 1, 2, 3, 4, 5], [6, 7, 8, 9, 10, 11], [2, 3, 4, 5, 6], [5, 6, 7], [8, 9]], 12)


def test_greedy_takes_the_largest_unseen_first_and_stops_at_the_goal() -> None:
    first, second = greedy_cover(ROW, 12, already=(0,))
    assert first == 2 and second in (1, 3)  # 6 new, then 4 new (1 and 3 both add 2-5)
    assert greedy_cover(ROW, 8, already=(0,)) == [2]  # home's 2 + 6 = 8: enough
    assert greedy_cover(ROW, 2, already=(0,)) == []  # home alone


def test_the_goal_is_a_share_of_the_target_capped_by_what_any_viewpoint_sees() -> None:
    assert goal_count(ROW, 0.99) == 12
    assert goal_count(ROW, 0.5) == 6
    partly_seen = sets_of([[0], [1, 2]], 10)
    assert goal_count(partly_seen, 0.99) == 3  # no viewpoint sees 3-9
    with pytest.raises(ValueError):
        goal_count(ROW, 0.0)


def test_cover_counts_say_what_a_drop_or_a_swap_would_leave() -> None:
    counts = CoverCounts(12, [ROW.seen(0), ROW.seen(1), ROW.seen(2)])
    assert counts.covered == 12
    assert counts.covered_without(ROW.seen(0)) == 12  # 0-1 are seen by 1 too
    assert counts.covered_without(ROW.seen(2)) == 6
    counts.remove(ROW.seen(2))
    assert counts.covered == 6 and counts.gain(ROW.seen(4)) == 2 and counts.gain(ROW.seen(5)) == 2
    counts.add(ROW.seen(4))
    assert counts.covered == 8
    assert np.array_equal(counts.counts[:3], [2, 2, 1])


def test_the_lp_bound_is_below_the_greedy_cover_and_tight_on_disjoint_sets() -> None:
    bound = cover_lower_bound(ROW, 12, already=(0,))
    assert bound is not None and bound <= len(greedy_cover(ROW, 12, already=(0,))) + 1e-9
    assert bound == pytest.approx(2.0, abs=1e-6)  # 6 and 11 are seen by no common viewpoint
    disjoint = sets_of([[], [0, 1], [2, 3], [4, 5]], 6)
    assert cover_lower_bound(disjoint, 6, already=(0,)) == pytest.approx(3.0, abs=1e-6)
    assert cover_lower_bound(disjoint, 4, already=(0,)) == pytest.approx(2.0, abs=1e-6)
