"""Completion's invariant on the whole corpus, for every strategy: with no budget, a mission comes
home, enters no hazard, and ends `explored` only when no frontier is left next to feasible space it
has not seen (ground truth, for scoring only). Every corpus scene x every strategy is a mission of
minutes to an hour, so these run on demand: `make test-corpus` (EXPLORER_CORPUS_TESTS=1), not in
`make test`. The mesh scenes need `python scripts/fetch_corpus.py` first; unbuilt ones are skipped."""

from __future__ import annotations

import os

import pytest

from explorer.bench.corpus_bench import fly_corpus_one
from explorer.mission import STRATEGIES
from explorer.scene.corpus import is_built, load_catalogue, load_splits

ON_DEMAND = os.environ.get("EXPLORER_CORPUS_TESTS") != "1"
pytestmark = [pytest.mark.slow, pytest.mark.timeout(4 * 3600),  # a large mine flies for most of an hour
              pytest.mark.skipif(ON_DEMAND, reason="the corpus missions run with `make test-corpus`")]

CATALOGUE = load_catalogue()
SPLIT = {name: split for split, names in load_splits().items() for name in names}


@pytest.mark.parametrize("strategy", STRATEGIES)
@pytest.mark.parametrize("scene", sorted(CATALOGUE))
def test_a_corpus_mission_ends_explored_only_when_nothing_reachable_is_left(scene: str, strategy: str) -> None:
    if not is_built(CATALOGUE[scene]):
        pytest.skip(f"corpus:{scene} is not built: python scripts/fetch_corpus.py")
    row = fly_corpus_one((scene, SPLIT.get(scene, "all"), strategy, 0))
    assert not row.error, row.error
    assert row.returned_home, f"{row.end_reason}, {row.battery_left_s:.0f} s of battery left"
    assert row.hazards_entered == 0 and not row.entered_infeasible
    if row.end_reason.startswith("explored"):
        assert row.frontier_voxels_reachable == 0, (
            f"explored with {row.frontier_voxels_reachable} frontier voxels next to unseen feasible space")
