"""region_to_explore: no region is explored twice, whatever the first Explore's result was."""

from collections import Counter
from types import SimpleNamespace

from explorer.mission.high_level import region_to_explore


def _ctx(explored=(), calls=(), regions=("rgn1", "rgn2", "rgn3"), current="rgn1"):
    return SimpleNamespace(regions=SimpleNamespace(regions={r: object() for r in regions}),
                           explored=set(explored), explore_calls=Counter(calls), current_region=current)


def test_a_new_target_is_explored():
    assert region_to_explore(_ctx(), "rgn2") == "rgn2"


def test_a_region_left_hazardous_or_unreachable_is_not_explored_again():
    assert region_to_explore(_ctx(calls={"rgn2": 1}), "rgn2") is None
    assert region_to_explore(_ctx(explored={"rgn2"}), "rgn2") is None


def test_a_merged_target_falls_back_to_where_the_drone_is():
    assert region_to_explore(_ctx(current="rgn3"), "rgn9") == "rgn3"
    assert region_to_explore(_ctx(current="rgn3", calls={"rgn3": 1}), "rgn9") is None
