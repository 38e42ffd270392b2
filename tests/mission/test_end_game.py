"""What is left, in a sensible order: a frontier that no region ahead on the tour holds is flown to
first when it is nearer than the next region, and the region inspected for an unknown reading is the
nearest by path."""

from __future__ import annotations

import numpy as np

from explorer.common.results import NavResult
from explorer.mission import Mission, MissionConfig
from explorer.mission.completion import classify_frontier, drone_field, pick_up_on_the_way
from explorer.mission.high_level import initial_scans, nearest_anchor
from explorer.mission.network import region_anchor_points, update_regions
from explorer.scene import load_scene
from tests.drive import drive


def _started(scene_name: str = "tjunction") -> Mission:
    """A mission after its first scans at the start, with its regions."""
    mission = Mission(load_scene(scene_name), MissionConfig(strategy="tour", think_time_s=0.05))
    list(initial_scans(mission.world, mission.robot))
    update_regions(mission.world, mission.memory, mission.robot, mission.config.policy.knowledge)
    return mission


def test_no_pick_up_when_the_regions_ahead_hold_every_frontier():
    mission = _started()
    world = mission.world
    ahead = list(world.regions.regions)
    before = mission.robot.drone.position.copy()
    events, result = drive(pick_up_on_the_way(world, mission.memory, mission.robot, mission.config.policy,
                                             ahead, ahead[0]))
    assert result is None and not [e for e in events if e.kind == "decision"]
    assert np.array_equal(mission.robot.drone.position, before)


def test_a_frontier_no_region_ahead_holds_is_flown_to_first_when_nearer():
    mission = _started()
    world, policy = mission.world, mission.config.policy
    goals = classify_frontier(world, mission.memory, mission.robot, policy).goals
    assert goals
    nearest, _ = goals[0]
    # The next region is one that does not exist any more (as far as can be): every goal is nearer.
    events, result = drive(pick_up_on_the_way(world, mission.memory, mission.robot, policy, [], "rgn-gone"))
    decisions = [e for e in events if e.kind == "decision"]
    assert result is NavResult.EXECUTED
    assert decisions[0].formula == "sweep" and decisions[0].chosen == f"frontier {nearest.id}"
    assert decisions[0].explanation["sentence"].startswith("on the way to rgn-gone")
    assert mission.memory.sweeps == 1


def test_the_region_inspected_is_the_nearest_by_path():
    mission = _started()
    world = mission.world
    field = drone_field(mission.robot, mission.config.policy)
    ids = list(world.regions.regions)
    by_path = {rid: float(np.min(field.distance_at(region_anchor_points(world, world.regions.regions[rid]))))
               for rid in ids}
    rid, point = nearest_anchor(world, ids, field)
    assert by_path[rid] == min(by_path.values())
    assert float(field.distance_at(point[None])[0]) == by_path[rid]
