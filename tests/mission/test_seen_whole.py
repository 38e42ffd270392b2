"""A region the drone reaches only at its entrance, with nothing usable left to fly to in it, was seen
whole by the camera: Explore reports it explored, not "no frontier of it can be reached; given up"."""

from __future__ import annotations

from explorer.common.results import ExploreResult
from explorer.mission.explore import explore


def test_a_region_seen_whole_from_outside_is_explored_not_unreachable(fly):
    mission, _ = fly("tjunction")
    world, memory, robot = mission.world, mission.memory, mission.robot
    here = world.regions.region_at(robot.drone.position)
    others = [rid for rid, r in world.regions.regions.items() if r.known and rid != here]
    assert others, "the T has regions besides the one the drone landed in"
    rid = others[0]
    memory.explored.discard(rid)  # as if the camera had just seen it whole from its entrance
    calls = robot.planner.planner_calls
    results = []

    def explore_once():
        results.append((yield from explore(world, memory, robot, rid, mission.config.policy)))

    events = list(explore_once())
    result, = results
    assert result is ExploreResult.EXPLORED
    assert rid in memory.explored and rid not in memory.unreachable
    assert robot.planner.planner_calls == calls  # nothing to fly to
    assert not any(e.kind == "status" and "given up" in e.message for e in events)
