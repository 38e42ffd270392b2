"""The way home when things go wrong: a battery that runs out in flight brings the drone down where it
is (the mission ends `battery_empty`), and the last ways home do not fly a wandering trajectory again."""

from __future__ import annotations

import dataclasses
from types import SimpleNamespace

import numpy as np

from explorer.mission import go_home
from explorer.mission.go_home import _retrace_points
from explorer.mission.policy import MissionPolicy
from explorer.planning import NavParams
from explorer.scene.model import RobotSpec
from explorer.sim.drone import Drone


def test_a_battery_that_runs_out_on_a_segment_stops_the_drone_where_it_ran_out():
    drone = Drone(np.zeros(3), RobotSpec(max_speed_mps=1.0, endurance_s=4.0))
    seconds = drone.move_to(np.array([10.0, 0.0, 0.0]))
    assert seconds == 4.0 and drone.battery_empty
    assert np.allclose(drone.position, [4.0, 0.0, 0.0]) and drone.path_length_m == 4.0


def test_a_drone_whose_battery_runs_out_in_flight_comes_down_and_the_mission_says_so(fly):
    """With CheckPower off (nothing guards the battery) and a short budget, the drone flies until the
    battery is empty: it stops there, does not fly on with an empty battery, and does not go home.
    `semantic`: `tour`'s orienteering keeps the battery in view by itself and would turn home."""
    navigation = dataclasses.replace(MissionPolicy().navigation, check_power=False)
    mission, events = fly("tjunction", strategy="semantic", budget_s=25.0, policy=MissionPolicy(navigation=navigation))
    m = mission.metrics()
    assert m.end_reason == "battery_empty_not_home" and not m.returned_home
    assert mission.robot.drone.battery_remaining_s == 0.0
    assert m.path_length_m <= 25.0 * mission.robot.drone.max_speed_mps + 1e-6
    assert not any(e.kind == "status" and e.phase == "returning" for e in events)
    assert events[-1].kind == "end" and events[-1].reason == "battery_empty_not_home"


def test_the_retraced_way_home_cuts_the_loops_of_the_flown_trajectory():
    """Out along x to 20 m, round a 40 m loop back to x = 20, then on to x = 30: the way back from
    x = 30 skips the loop (its points are all flown ones) and is about 30 m, not 70 m."""
    out = [(x, 0.0) for x in np.arange(0.0, 20.0, 1.0)]
    loop = [(20.0, y) for y in np.arange(0.0, 10.0, 1.0)] + [(20.0 + x, 10.0) for x in np.arange(0.0, 10.0, 1.0)]
    loop += [(30.0, 10.0 - y) for y in np.arange(0.0, 10.0, 1.0)] + [(30.0 - x, 0.0) for x in np.arange(0.0, 10.0, 1.0)]
    on = [(20.0 + x, -0.1) for x in np.arange(0.0, 10.5, 1.0)]
    trajectory = [(float(t), x, y, 1.0) for t, (x, y) in enumerate(out + loop + on)]
    robot = SimpleNamespace(trajectory=trajectory, params=NavParams(), home=np.array([0.0, 0.0, 1.0]))
    way = np.asarray(_retrace_points(robot))
    length = float(np.sum(np.linalg.norm(np.diff(way, axis=0), axis=1)))
    assert np.allclose(way[-1], robot.home) and 28.0 < length < 33.0
    assert np.all(way[:, 1] < 1.0), "no point of the loop's far side"


def test_a_fallback_route_home_keeps_only_the_waypoints_nearer_home_than_the_drone(monkeypatch):
    """phi4's route was found where GoHome began; a fallback after the straight attempt had flown most
    of the way must not send the drone back to the route's first waypoints (by the way-home field)."""

    class Field:  # stands in for the way-home field: the distance home is the straight one here
        def __init__(self, validity, source, coarsen=1):
            self.source = np.asarray(source, dtype=np.float64)

        def distance_at(self, points):
            return np.linalg.norm(np.asarray(points, dtype=np.float64) - self.source, axis=1)

    monkeypatch.setattr(go_home, "GeodesicField", Field)
    robot = SimpleNamespace(planner=SimpleNamespace(validity=None), home=np.zeros(3), params=NavParams(),
                            drone=SimpleNamespace(position=np.array([10.0, 0.0, 0.0])))
    route = [np.array([40.0, 0.0, 0.0]), np.array([25.0, 0.0, 0.0]), np.array([5.0, 0.0, 0.0])]
    assert [float(p[0]) for p in go_home._ahead(robot, route)] == [5.0]
    assert go_home._ahead(robot, []) == []


def _planner_gives_up(monkeypatch):
    """Every planned way home gives up, as a passage narrowed below the planner's clearance does."""
    from explorer.common.results import NavResult
    from explorer.planning import NavOutcome

    def gives_up(world, robot, goal, params=None):
        return NavOutcome(NavResult.PATH_NOT_FOUND, None, np.asarray(robot.drone.position).copy(), "gave up")
        yield

    monkeypatch.setattr(go_home, "navigate", gives_up)


def test_when_every_planned_way_home_gives_up_the_drone_flies_back_along_its_trajectory(fly, monkeypatch):
    """The last way home needs no planner: the flown configurations, loops cut out, each move checked
    against the drone's radius from the walls and the no-fly zones. The drone is home, and says how."""
    _planner_gives_up(monkeypatch)
    mission, events = fly("tjunction")
    m = mission.metrics()
    assert m.returned_home and m.end_reason == "explored"
    said = [e.message for e in events if e.kind == "status" and e.phase == "returning"]
    assert any("flown trajectory itself" in s for s in said)
    assert not m.entered_hazard


def test_the_flown_way_back_stops_short_of_a_no_fly_zone_sensed_on_it(fly, monkeypatch):
    """A hazard sensed next to the flown way since it was flown: the retrace stops before it (the
    drone is stranded, not in the hazard)."""
    from explorer.common.events import StatusEvent
    from explorer.common.results import Phase
    from explorer.common.scan import HazardObservation

    _planner_gives_up(monkeypatch)
    original = go_home.retrace_flown
    sensed = []

    def with_a_hazard_on_the_way(world, robot, params):
        way = go_home._flown_way(robot)
        sensed.append(np.asarray(way[len(way) // 2]))
        world.hazards.add([HazardObservation("gas", "flammable", sensed[0])])
        return (yield from original(world, robot, params))

    monkeypatch.setattr(go_home, "retrace_flown", with_a_hazard_on_the_way)
    mission, events = fly("tjunction")
    assert not mission.metrics().returned_home
    hazards = mission.world.hazards
    assert not hazards.too_close(mission.robot.drone.position[None], hazards.margin_m - 0.05)[0]
    assert any(isinstance(e, StatusEvent) and e.phase == Phase.STRANDED for e in events)
