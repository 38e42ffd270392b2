"""region_to_explore: no region is explored twice, whatever the first Explore's result was."""

from collections import Counter
from types import SimpleNamespace

from explorer.mission.high_level import region_to_explore
from explorer.mission.memory import ExplorationMemory


def _world_and_memory(explored=(), calls=(), regions=("rgn1", "rgn2", "rgn3"), current="rgn1"):
    world = SimpleNamespace(regions=SimpleNamespace(regions={r: object() for r in regions}),
                            graph=SimpleNamespace(robot_region=current))
    return world, ExplorationMemory(explored=set(explored), explore_calls=Counter(calls))


def test_a_new_target_is_explored():
    assert region_to_explore(*_world_and_memory(), "rgn2") == "rgn2"


def test_a_region_left_hazardous_or_unreachable_is_not_explored_again():
    assert region_to_explore(*_world_and_memory(calls={"rgn2": 1}), "rgn2") is None
    assert region_to_explore(*_world_and_memory(explored={"rgn2"}), "rgn2") is None


def test_a_merged_target_falls_back_to_where_the_drone_is():
    assert region_to_explore(*_world_and_memory(current="rgn3"), "rgn9") == "rgn3"
    assert region_to_explore(*_world_and_memory(current="rgn3", calls={"rgn3": 1}), "rgn9") is None
