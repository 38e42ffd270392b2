"""End-to-end missions on small scenes: full exploration with return home, hazards and a too-narrow
passage discovered and never entered, a budget that forces an early return."""

import dataclasses
from pathlib import Path

import numpy as np

from explorer.common.events import DecisionEvent, EndEvent, MoveEvent
from explorer.mission.policy import MissionPolicy


def test_tjunction_is_fully_explored_and_the_drone_comes_home(tjunction_mission):
    mission, events = tjunction_mission
    end = events[-1]
    assert isinstance(end, EndEvent)
    assert end.reason == "explored"
    assert end.returned_home
    m = mission.metrics()
    assert m.coverage >= 0.8, m.coverage
    assert not m.entered_hazard
    assert m.regions_discovered >= 3
    assert m.regions_explored >= 3
    # every region the reasoner knows of is explored or explained
    assert all(node.explored or rid in mission.memory.unreachable for rid, node in mission.graph.regions.items()
               if node.vision.value == "clear" and node.gas.value == "notFlammable"
               and node.entrance_width_m > 0.6)
    assert np.linalg.norm(mission.robot.drone.position - mission.scene.start) < 0.5


def test_the_flight_is_continuous_and_the_clock_counts_thinking(tjunction_mission):
    mission, events = tjunction_mission
    times = [e.time_s for e in events]
    assert times == sorted(times)
    m = mission.metrics()
    assert m.exploration_time_s >= m.execution_time_s > 0
    moves = [e.position for e in events if isinstance(e, MoveEvent)]
    steps = np.linalg.norm(np.diff(np.array(moves), axis=0), axis=1)
    assert steps.max() < 1.0  # the drone flies, it does not jump
    assert m.battery_left_s == mission.robot.drone.battery_remaining_s > 0


def test_hazards_and_a_narrow_passage_are_reported_infeasible_and_never_entered(crossroads_mission):
    mission, events = crossroads_mission
    m = mission.metrics()
    assert events[-1].returned_home
    assert not m.entered_hazard
    assert m.regions_infeasible >= 2
    reasons = " ".join(r for d in events if isinstance(d, DecisionEvent)
                       for v in (d.explanation.get("regions") or {}).values() for r in v["reasons"])
    assert "gas(flammable)" in reasons
    assert "vision(fog)" in reasons
    assert "too_narrow" in reasons or "unreachable" in reasons
    graph = mission.graph
    assert any(n.gas.value == "flammable" and not n.explored for n in graph.regions.values())
    assert any(n.vision.value == "fog" and not n.explored for n in graph.regions.values())
    # the east arm, the only safe one, was explored
    east = mission.truth.is_feasible_at(np.array([[7.0, 0.0, 1.25]]))[0]
    assert east and mission.map.states_at(np.array([[7.0, 0.0, 1.25]]))[0] == 1


def test_a_budget_forces_an_early_safe_return(fly):
    mission, events = fly("corridor", budget_s=25.0)
    m = mission.metrics()
    assert m.returned_home
    assert m.exploration_time_s <= 25.0
    assert m.battery_left_s >= 0.0
    assert m.end_reason == "budget"  # what it left was out of the battery's reach, not explored
    # the reasoner was told which regions the battery cannot reach and back, and says so
    said = [r["sentence"] for e in events if e.kind == "decision" for r in e.explanation.get("regions", {}).values()
            if "beyond_battery" in str(r["reasons"])]
    assert said and all("out of the battery's reach" in s for s in said)
    full, _ = fly("corridor")
    assert m.volume_free_m3 < full.metrics().volume_free_m3


def test_at_the_end_of_a_budget_the_drone_flies_what_the_battery_still_affords_and_keeps_its_reserve(fly):
    # semantic: its reasoner asks for a region the battery no longer affords whole, and CheckPower flies
    # the part it affords (tour's orienteering drops such a region before it asks)
    navigation = dataclasses.replace(MissionPolicy().navigation, reserve_s=5.0)
    mission, events = fly("tjunction", strategy="semantic", budget_s=30.0, policy=MissionPolicy(navigation=navigation))
    m = mission.metrics()
    parts = [e for e in events if e.kind == "status" and e.message.startswith("battery left for")]
    assert len(parts) == 1  # the last goals were refused whole; part of one was flown, then home
    assert m.returned_home and m.end_reason == "budget"
    assert m.battery_left_s >= 5.0  # the reserve is still there when it lands


def test_the_same_seed_flies_the_same_mission_again_in_the_same_process(crossroads_mission, fly):
    """A server or a bench worker runs many missions in one process: the second run of a seed must
    not inherit random state from the first (OMPL's seed generator is process-wide)."""
    first, _ = crossroads_mission
    again, _ = fly(Path(__file__).parent / "scenes" / "crossroads")
    assert first.robot.planner.planner_calls == again.robot.planner.planner_calls
    assert np.array_equal(first.trajectory, again.trajectory)


def test_a_mission_that_ends_at_home_places_the_drone_in_the_home_region(tjunction_mission):
    """The console's status and the graph's current node follow the drone home: they named the region
    the flight home started from."""
    mission, events = tjunction_mission
    home_region = mission.world.regions.region_at(mission.scene.start)
    assert home_region is not None
    last_status = [e for e in events if e.kind == "status"][-1]
    assert last_status.phase == "home" and last_status.current_region == home_region
    assert mission.graph.robot_region == home_region
    assert mission.state.current_region == home_region


def test_the_tour_strategy_explores_and_comes_home_and_explains_its_tour(fly):
    mission, events = fly("tjunction", strategy="tour")
    m = mission.metrics()
    assert m.end_reason == "explored" and m.returned_home and not m.entered_hazard
    assert m.coverage > 0.95
    tours = [e for e in events if isinstance(e, DecisionEvent) and e.formula == "tour" and e.chosen]
    assert tours, "the tour reasoner chose at least once"
    first = tours[0]
    assert first.route[1] == first.chosen
    reasons = first.explanation["regions"][first.chosen]["reasons"]
    assert f"chosen({first.chosen},tour_position(1))" in reasons
